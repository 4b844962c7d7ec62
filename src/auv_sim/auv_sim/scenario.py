"""A scenario: the vehicle, a preset and its mission, read and checked in one go.

A preset is a ROS 2 parameter file in `config/` (`paper`, later `tuned`) or a path to
one; it is merged over `config/vehicle.yaml`, then the caller's overrides (command-line
options) are merged over both before anything is validated, so that a bad override
is reported exactly like a bad file entry. The section readers below are the ones the
nodes use on their ROS parameters: the plain loop and the graph share every check.
"""

import copy
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auv_guidance.los import LosParameters
from auv_guidance.mission import Mission, load_mission
from auv_mpc.minimax import MpcParameters
from auv_msgs_py.frames import pose_enu_to_eta, quaternion_from_euler
from auv_msgs_py.params import (ConfigError, Section, SilParameters, deep_merge, find_config_dir,
                                load_parameter_file, read_timing)
from auv_msgs_py.vehicle import VehicleParameters
from auv_sim.waves import WaveParameters


@dataclass(frozen=True)
class Scenario:
    name: str
    parameters: dict            # the merged parameters, mission_file made absolute
    vehicle: VehicleParameters
    sample_time: float
    input_bound: np.ndarray
    integration_step: float
    initial_eta: np.ndarray     # NED/FRD
    waves: WaveParameters
    guidance: LosParameters
    mission: Mission
    mpc: MpcParameters
    t_max: float


def read_plant(section: Section, sample_time):
    """(integration step, initial eta NED) from `plant.*`."""
    integration_step = section.number("integration_step_s", positive=True)
    substeps = sample_time / integration_step
    if abs(substeps - round(substeps)) > 1e-9:
        raise ConfigError(f"plant.integration_step_s: {integration_step} must divide "
                          f"sample_time_s = {sample_time} into a whole number of steps")
    position = section.vector("initial_position_m", 3)
    yaw_enu = np.radians(section.number("initial_yaw_deg"))
    section.finish()
    return integration_step, pose_enu_to_eta(position, quaternion_from_euler(0.0, 0.0, yaw_enu))


def mission_path(section: Section, base_dir):
    """`guidance.mission_file`, relative paths resolved against `base_dir`."""
    path = Path(section.text("mission_file"))
    return path if path.is_absolute() else Path(base_dir) / path


def read_guidance(section: Section, base_dir):
    """(LOS parameters, mission) from `guidance.*`."""
    mission = load_mission(mission_path(section, base_dir))
    return LosParameters.from_section(section), mission


def preset_path(preset):
    """The parameter file of a preset name (`paper`) or a path to a YAML file."""
    candidate = Path(preset)
    if candidate.suffix in (".yaml", ".yml"):
        if not candidate.is_file():
            raise ConfigError(f"--preset: no such file {preset}")
        return candidate
    config_dir = find_config_dir()
    path = config_dir / f"{preset}.yaml"
    if not path.is_file() or preset == "vehicle":
        known = sorted(p.stem for p in config_dir.glob("*.yaml") if p.stem != "vehicle")
        raise ConfigError(f"--preset: unknown preset {preset!r} (known: {', '.join(known)})")
    return path


def load_scenario(preset, overrides=None):
    """Read, merge and validate a preset; `overrides` is a nested dict of parameters."""
    path = preset_path(preset)
    vehicle_file = path.parent / "vehicle.yaml"
    if not vehicle_file.is_file():
        vehicle_file = find_config_dir() / "vehicle.yaml"
    data = load_parameter_file(vehicle_file)
    deep_merge(data, load_parameter_file(path))
    deep_merge(data, copy.deepcopy(overrides or {}))
    parameters = copy.deepcopy(data)
    root = Section(data, path.stem)

    vehicle = VehicleParameters.from_section(root.section("vehicle"))
    sample_time, input_bound = read_timing(root)
    integration_step, initial_eta = read_plant(root.section("plant"), sample_time)
    guidance_section = root.section("guidance")
    parameters["guidance"]["mission_file"] = str(mission_path(guidance_section, path.parent).resolve())
    guidance, mission = read_guidance(guidance_section, path.parent)
    waves = WaveParameters.from_section(root.section("waves"))
    mpc = MpcParameters.from_section(root.section("mpc"), sample_time, input_bound)
    simulation = root.section("simulation")
    t_max = simulation.number("t_max_s", positive=True)
    simulation.finish()
    SilParameters.from_section(root.section("sil"))   # the graph's settings, used by the nodes
    root.finish()
    return Scenario(name=path.stem, parameters=parameters, vehicle=vehicle, sample_time=sample_time,
                    input_bound=np.array(input_bound), integration_step=integration_step,
                    initial_eta=initial_eta,
                    waves=waves, guidance=guidance, mission=mission, mpc=mpc, t_max=t_max)
