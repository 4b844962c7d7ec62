"""The DDS environment of every process the project starts: one place for it.

Two variables, each set only where the user has not set it (theirs always wins):
- FASTDDS_BUILTIN_TRANSPORTS=SHM: shared memory only, so no DDS packet leaves the machine
  (and this process tree's graph is not joined by a robot on the network);
- the Fast DDS profiles file (FASTRTPS_DEFAULT_PROFILES_FILE, Fast DDS 2.x as in Jazzy, and
  FASTDDS_DEFAULT_PROFILES_FILE, its name from Fast DDS 3 on) pointing at config/fastdds.xml:
  a participant announces itself every 0.1 s for the first 5 s of its life (Fast DDS: 5 times,
  then every 3 s), so the node processes the launcher starts discover it within a fraction of a
  second instead of up to 3 s (see the file for the measurement). Other RMWs ignore both.

Fast DDS reads both when a process creates its first participant, so apply them to
`os.environ` before the first `rclpy.init` of a process, and pass `dds_environment()` to the
processes it starts.
"""

import os

from auv_msgs_py.core.params import package_config

TRANSPORTS_VARIABLE = "FASTDDS_BUILTIN_TRANSPORTS"
PROFILES_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def profile_file():
    """The installed Fast DDS profile of the SIL graph (config/fastdds.xml of auv_msgs_py)."""
    return package_config("auv_msgs_py") / "fastdds.xml"


def dds_environment(environ=None):
    """A copy of `environ` (default: this process's) with the SIL graph's DDS variables added
    where the user has set none: the environment for a process the project starts."""
    env = dict(os.environ if environ is None else environ)
    env.setdefault(TRANSPORTS_VARIABLE, "SHM")
    if not any(env.get(name) for name in PROFILES_VARIABLES):
        for name in PROFILES_VARIABLES:
            env[name] = str(profile_file())
    return env


def use_sil_dds():
    """Apply dds_environment() to this process (before its first rclpy.init, to take effect)."""
    os.environ.update(dds_environment())
