<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of the SIL graph's processes (auv_msgs_py.ros.dds applies it
  unless FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE names another).

  Why: a new participant announces itself (SPDP DATA(p)) 5 times at 0.1 s, then every 3 s. Over
  shared memory, the node processes the launcher starts (a second after its own participant)
  often first heard the launcher only at its next periodic announcement, so the plant held t_0
  for about 3 s waiting for its listeners (in 5 of 6 runs of the graph as processes on this
  project's development machine). Announcing 50 times at 0.1 s, the first 5 s of a participant's
  life, covers the node processes' start-up: the hold is 0.1-0.5 s. The periodic announcement
  stays Fast DDS's (every 3 s): a shorter one fixes the same wait, but sends twelve times the
  discovery traffic through the domain's shared discovery port all run long, and Fast DDS 2.14's
  shared-memory ports can be left unusable by a process killed while it writes to them (a domain
  of this machine's test runs was found so after the chaos tests ran with a 0.25 s period; that
  the period made it likelier is not shown, and not worth the risk).
  Nothing else differs from Fast DDS's defaults: transports still come from FASTDDS_BUILTIN_TRANSPORTS.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="auv_sil_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>50</count>
            <period>
              <sec>0</sec>
              <nanosec>100000000</nanosec>
            </period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
