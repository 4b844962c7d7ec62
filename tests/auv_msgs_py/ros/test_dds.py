"""The DDS environment of the project's processes (auv_msgs_py.ros.dds): its defaults, the user's
settings kept, and a profile Fast DDS itself loads."""

import os
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import pytest

from auv_msgs_py.ros import dds
from auv_msgs_py.ros.dds import PROFILES_VARIABLES, TRANSPORTS_VARIABLE, dds_environment, profile_file

FAST_DDS_XML = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"
FAST_DDS_ANNOUNCEMENT_PERIOD_S = 3.0        # Fast DDS's leaseDuration_announcementperiod
NODE_START_UP_S = 1.5                       # the node processes' imports and first participant, as measured
# A participant that creates a node and leaves: Fast DDS parses the profiles file at the first one.
PARTICIPANT = ("import rclpy; rclpy.init(); node = rclpy.create_node('dds_profile_check'); "
               "node.destroy_node(); rclpy.shutdown(); print('participant ok')")


def without_profiles(**extra):
    env = {k: v for k, v in os.environ.items() if k not in PROFILES_VARIABLES}
    return {**env, **extra}


def test_defaults_are_shared_memory_and_the_installed_profile():
    env = dds_environment({"PATH": "/bin"})
    assert env[TRANSPORTS_VARIABLE] == "SHM"
    assert all(env[name] == str(profile_file()) for name in PROFILES_VARIABLES)
    assert profile_file().is_file()
    assert env["PATH"] == "/bin"


@pytest.mark.parametrize("name", PROFILES_VARIABLES)
def test_the_users_settings_win(name):
    """Theirs, under whichever name they set it: Fast DDS 2 (Jazzy) reads one, Fast DDS 3 the other."""
    env = dds_environment({TRANSPORTS_VARIABLE: "UDPv4", name: "/home/user/my_profile.xml"})
    assert env[TRANSPORTS_VARIABLE] == "UDPv4"
    assert all(env[other] == "/home/user/my_profile.xml" for other in PROFILES_VARIABLES)


def test_an_install_without_the_profile_names_none(monkeypatch, tmp_path):
    """A colcon install from before the profile: no variable naming a missing file (a parser error)."""
    monkeypatch.setattr(dds, "profile_file", lambda: tmp_path / "share" / "config" / "fastdds.xml")
    env = dds_environment({"PATH": "/bin"})
    assert env[TRANSPORTS_VARIABLE] == "SHM" and not any(name in env for name in PROFILES_VARIABLES)


def test_the_profile_announces_through_the_node_processes_start_up():
    """The point of the profile: the launcher's participant, a second older than the node processes,
    is still announcing itself often when they join, well past their start-up, and the periodic
    announcement is left as it is (the default participant profile, nothing else set)."""
    root = ElementTree.parse(profile_file()).getroot()
    (participant,) = root.findall(f"{FAST_DDS_XML}participant")
    assert participant.get("is_default_profile") == "true"
    discovery = participant.find(f"{FAST_DDS_XML}rtps/{FAST_DDS_XML}builtin/{FAST_DDS_XML}discovery_config")
    assert [child.tag for child in discovery] == [f"{FAST_DDS_XML}initialAnnouncements"]
    announcements = discovery.find(f"{FAST_DDS_XML}initialAnnouncements")
    period = announcements.find(f"{FAST_DDS_XML}period")
    period_s = int(period.find(f"{FAST_DDS_XML}sec").text) + int(period.find(f"{FAST_DDS_XML}nanosec").text) * 1e-9
    window_s = int(announcements.find(f"{FAST_DDS_XML}count").text) * period_s
    assert period_s <= FAST_DDS_ANNOUNCEMENT_PERIOD_S / 10
    assert window_s >= 2 * NODE_START_UP_S


def participant_output(env, domain_id):
    done = subprocess.run([sys.executable, "-c", PARTICIPANT], env={**env, "ROS_DOMAIN_ID": str(domain_id)},
                          capture_output=True, text=True, timeout=60)
    return done.returncode, done.stdout + done.stderr


def test_fast_dds_loads_the_profile_without_a_parser_error(domain_id):
    returncode, output = participant_output(dds_environment(without_profiles()), domain_id)
    assert returncode == 0 and "participant ok" in output, output
    assert "XMLPARSER" not in output and "Error" not in output, output


def test_the_check_sees_a_profile_fast_dds_cannot_parse(tmp_path, domain_id):
    broken = tmp_path / "broken.xml"
    broken.write_text(profile_file().read_text().replace("</profiles>", ""))
    env = dds_environment(without_profiles(**{name: str(broken) for name in PROFILES_VARIABLES}))
    _, output = participant_output(env, domain_id)
    assert "XMLPARSER" in output and "Error" in output, output
