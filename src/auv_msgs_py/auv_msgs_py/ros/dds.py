"""The DDS environment of every process the project starts: one place for it.

Two settings, each made only where the user has made none (theirs always wins):
- FASTDDS_BUILTIN_TRANSPORTS=SHM: shared memory only, so no DDS packet leaves the machine
  (and this process tree's graph is not joined by a robot on the network);
- the Fast DDS profiles file, under both its names (FASTRTPS_DEFAULT_PROFILES_FILE, which Fast
  DDS 2 as in Jazzy reads, and FASTDDS_DEFAULT_PROFILES_FILE, Fast DDS 3's; a user's file under
  either name is given the other too), pointing at config/fastdds.xml:
  a participant announces itself every 0.1 s for the first 5 s of its life (Fast DDS: 5 times,
  then every 3 s), so the node processes the launcher starts discover it within a fraction of a
  second instead of up to 3 s (see the file for the measurement). Other RMWs ignore both.

Fast DDS reads them when a process creates its first participant, so apply them to
`os.environ` before the first `rclpy.init` of a process, and pass `dds_environment()` to the
processes it starts. A colcon install from before the profile existed has none: then no
profile is named (Fast DDS would log a parser error for a missing file).

DISCOVERY_TIMEOUT_S, how long a tool that joins a running graph waits for a node, and MAX_DOMAIN_ID,
the largest domain a tool accepts, are here too: this module imports no rclpy, so the command line
shows and checks them without starting ROS.
"""

import os

from auv_msgs_py.core.params import package_config

TRANSPORTS_VARIABLE = "FASTDDS_BUILTIN_TRANSPORTS"
PROFILES_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
MAX_DOMAIN_ID = 232         # the largest ROS_DOMAIN_ID Fast DDS maps to ports
# Seconds a tool (`auv-sil param`) waits to discover a node and its services on the domain, then for each answer.
DISCOVERY_TIMEOUT_S = 10.0


def profile_file():
    """The installed Fast DDS profile of the SIL graph (config/fastdds.xml of auv_msgs_py)."""
    return package_config("auv_msgs_py") / "fastdds.xml"


def dds_environment(environ=None):
    """A copy of `environ` (default: this process's) with the SIL graph's DDS variables added
    where the user has set none: the environment for a process the project starts."""
    env = dict(os.environ if environ is None else environ)
    env.setdefault(TRANSPORTS_VARIABLE, "SHM")
    profile = next((env[name] for name in PROFILES_VARIABLES if env.get(name)), None)     # the user's
    if profile is None and profile_file().is_file():
        profile = str(profile_file())
    if profile is not None:
        for name in PROFILES_VARIABLES:
            env[name] = env.get(name) or profile
    return env


def use_sil_dds():
    """Apply dds_environment() to this process (before its first rclpy.init, to take effect)."""
    os.environ.update(dds_environment())


def domain_id_argument(text):
    """A ROS_DOMAIN_ID given on a command line (an argparse type): 0..MAX_DOMAIN_ID, refused at once otherwise."""
    import argparse
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not 0 <= value <= MAX_DOMAIN_ID:
        raise argparse.ArgumentTypeError(f"expected 0..{MAX_DOMAIN_ID} (ROS_DOMAIN_ID), got {text!r}")
    return value
