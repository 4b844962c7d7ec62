<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of the SIL graph's processes (auv_msgs_py.ros.dds applies it
  unless FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE names another).

  Why: a participant re-announces itself (SPDP DATA(p)) every 3 s by default. Over shared memory,
  a participant created before the others (the launcher, or the nodes when one is respawned) was
  often first heard by a newer one only at that periodic announcement, so the plant held t_0 for
  about 3 s waiting for its listeners (in 5 of 6 runs of the graph as processes on this project's
  development machine). Announcing every 0.25 s bounds that wait at a quarter of a second; the
  cost is a few hundred bytes per participant and period over shared memory. Nothing else
  differs from Fast DDS's defaults: transports still come from FASTDDS_BUILTIN_TRANSPORTS.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="auv_sil_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>250000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
