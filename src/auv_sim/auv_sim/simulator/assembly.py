"""The simulated vehicle in its water, read and built once for the plain loop and the plant node.

`read_plant_config` reads what the plant needs of a run's parameters (the nominal vehicle, the
timing and bound it shares with the controller, `plant.*`, `waves.*`, `sensors.*`);
`SimulatedPlant` is that vehicle's Plant with its actuators, the waves, the ocean current, the
odometry sensor and the navigation sensors at their own rates, stepped one sample at a time by one
method, so that the plain loop (auv_sim.sil.simulation) and the plant node (auv_sim.plant_node)
integrate the same sample the same way and differ only in how the state travels (a list in the
loop, messages in the graph).

A vehicle with thrusters (`vehicle.actuators.kind: thrusters`) takes a thrust per thruster: the
controller's own (the MPC in thruster space), or, from a controller that commands a generalised
force (the PID, or a node handed a wrench), the allocation u = B^+ tau clipped to each thruster's
limits (ThrusterLayout.allocate), counted where the clipping changed the force. Its thrusters
saturate and lag each thrust (simulator.actuators.Thrusters) and the plant integrates tau = B u,
with no box on tau: the thrusters' limits are its bound.
"""

from dataclasses import dataclass

import numpy as np

from auv_msgs_py.core.bounds import state_out_of_bounds
from auv_msgs_py.core.params import ConfigError, Section, read_timing
from auv_msgs_py.core.vehicle import Vehicle, VehicleParameters
from auv_sim.simulator.actuators import Actuators, Thrusters
from auv_sim.simulator.current import OceanCurrent
from auv_sim.simulator.navigation_sensors import NavigationSensorConfig, NavigationSensors, read_navigation_sensors
from auv_sim.simulator.plant import Plant, PlantDiverged, PlantSetup, read_plant
from auv_sim.simulator.sensors import OdometryErrors, OdometrySensor
from auv_sim.simulator.waves import WaveDisturbance, WaveParameters


@dataclass(frozen=True)
class PlantConfig:
    """What the simulated vehicle is built from, read once by `read_plant_config`.

    Attributes
    ----------
    vehicle : VehicleParameters
        The nominal vehicle (the controller's model); the plant's is it with `setup.model_error` applied.
    sample_time : float
        Ts [s].
    input_bound : ndarray, shape (6,)
        The actuators' bound, FRD [N, N m].
    setup : PlantSetup
        `plant.*`: integration step, start, model error, actuators, current.
    waves : WaveParameters
        `waves.*`.
    odometry : OdometryErrors
        `sensors.odometry.*`: what the controllers receive of the true state.
    navigation : NavigationSensorConfig
        `sensors.imu.*`, `sensors.dvl.*`, `sensors.depth.*`, `sensors.usbl.*`: the sensors at their own
        rates (all off by default).
    """

    vehicle: VehicleParameters
    sample_time: float
    input_bound: np.ndarray
    setup: PlantSetup
    waves: WaveParameters
    odometry: OdometryErrors
    navigation: NavigationSensorConfig = NavigationSensorConfig()

    @property
    def plant_vehicle(self):
        """The plant's VehicleParameters: the nominal ones with the model error applied."""
        return self.setup.model_error.apply(self.vehicle)


def read_plant_config(root: Section):
    """Read and check `vehicle.*`, `sample_time_s`, `input_bound`, `plant.*`, `waves.*` and `sensors.*`.

    Both vehicles are checked physical (M = M_RB + M_A positive definite): the nominal one and the
    plant's, model error applied.

    Parameters
    ----------
    root : Section
        The run's parameters, at the top.

    Returns
    -------
    PlantConfig

    Raises
    ------
    ConfigError
        Naming the first parameter that is missing, unknown, out of its range, or breaks a rule across
        fields (the integration step dividing Ts, M not positive definite, a sensor's period not a whole
        number of integration steps, per-axis actuator faults on a vehicle with thrusters, ...).
    """
    vehicle = VehicleParameters.from_section(root.section("vehicle"))
    Vehicle(vehicle)
    sample_time, input_bound = read_timing(root)
    setup = read_plant(root.section("plant"), sample_time)
    if vehicle.actuators is not None and not setup.actuators.axes_neutral:
        raise ConfigError("plant.actuators: a weaker bound, a lag or a failure per axis X..N acts on a generalised "
                          "force; this vehicle's thrusters (vehicle.actuators.kind: thrusters) each have their own "
                          "limits and time constant: leave bound_scale, time_constant_s and failed_axis at their "
                          "neutral values (thruster_loss_max and failed_thruster are its faults)")
    if vehicle.actuators is None and not setup.actuators.thrusters_neutral:
        raise ConfigError("plant.actuators.thruster_loss_max, failed_thruster: faults per thruster, and this vehicle "
                          "has a generalised-force box (vehicle.actuators.kind: box), no thrusters: use bound_scale "
                          "and failed_axis")
    count = 0 if vehicle.actuators is None else len(vehicle.actuators.thrusters)
    if setup.actuators.failed_thruster >= count > 0:
        raise ConfigError(f"plant.actuators.failed_thruster: {setup.actuators.failed_thruster}, and the vehicle has "
                          f"{count} thrusters (0 to {count - 1})")
    if not setup.model_error.neutral:
        Vehicle(setup.model_error.apply(vehicle))
    waves = WaveParameters.from_section(root.section("waves"))
    sensors = root.section("sensors")
    odometry = OdometryErrors.from_section(sensors.section("odometry"))
    navigation = read_navigation_sensors(sensors, setup.integration_step)
    sensors.finish()
    return PlantConfig(vehicle, sample_time, np.array(input_bound), setup, waves, odometry, navigation)


# Not frozen, unlike the parameters' records: one is made every sample, and a frozen dataclass sets each
# field through object.__setattr__ (some 3 us a record of this size, against 1 us); none is written to.
@dataclass
class PlantStep:
    """What acted over one sample [t_k, t_k+1).

    Attributes
    ----------
    applied : ndarray, shape (6,) or None
        The input the actuators delivered, saturated, FRD [N, N m] (with thrusters, B u of the thrusts
        delivered); None if the plant diverged.
    disturbance : ndarray, shape (6,)
        The wave force, FRD [N, N m].
    current : ndarray, shape (3,) or None
        The current's velocity over the sample, NED [m/s]; None in still water.
    diverged : str or None
        Why the state is not sound after the sample (non-finite, or out of auv_msgs_py.core.bounds), if
        it is not.
    measurements : list
        The navigation sensors' measurements that have arrived by the sample's end t_k+1, in order of
        arrival, each stamped with the time it was taken (NavigationSensors.sample); empty with every
        sensor off, or when the plant diverged.
    thrust : ndarray, shape (n,) or None
        With thrusters, the thrusts delivered over the sample, each within its limits [N]; else None.
    allocation_clipped : bool
        With thrusters, True when the sample's command was a generalised force whose allocation B^+ tau
        was clipped (so that B u differs from what was asked); False otherwise.
    """

    applied: np.ndarray
    disturbance: np.ndarray
    current: np.ndarray
    diverged: str
    measurements: list = ()
    thrust: np.ndarray = None
    allocation_clipped: bool = False


class SimulatedPlant:
    """The plant's vehicle integrated under its actuators, the waves and the current, and its odometry.

    Parameters
    ----------
    config : PlantConfig
        What to build.

    Attributes
    ----------
    vehicle : Vehicle
        The plant's vehicle (model error applied): the oracle's controller flies it too.
    plant : Plant
        The state and its integration.
    sensor : OdometrySensor or None
        The navigation errors; None when the odometry is the true state (`sensors.odometry` ideal).
    navigation : NavigationSensors or None
        The sensors at their own rates; None when every one is off (then the plant keeps no sub-steps).
    thrusters : Thrusters or None
        A thruster vehicle's thrusters (module docstring); None for the generalised-force box.

    Examples
    --------
    The paper's vehicle in its waves (auv_msgs_py's vehicle and defaults), one sample with no command:

    >>> from auv_msgs_py.core.params import deep_merge, load_parameter_file, package_config
    >>> shipped = package_config("auv_msgs_py")
    >>> files = [load_parameter_file(shipped / name) for name in ("vehicle.yaml", "defaults.yaml")]
    >>> world = SimulatedPlant(read_plant_config(Section(deep_merge(*files))))
    >>> sample = world.step(np.zeros(6))
    >>> world.plant.time, bool(np.all(sample.applied == 0)), sample.diverged is None
    (0.1, True, True)
    >>> sample.current is None                                                # still water
    True
    """

    def __init__(self, config: PlantConfig):
        self.config = config
        self.vehicle = Vehicle(config.plant_vehicle)
        setup = config.setup
        measuring = bool(config.navigation.enabled())
        layout = config.vehicle.actuators
        self.thrusters = None if layout is None else Thrusters(layout, config.sample_time, setup.actuators)
        # With thrusters the force is B u of thrusts within their limits: no box on tau besides.
        bound = config.input_bound if layout is None else np.full(6, np.inf)
        self.plant = Plant(self.vehicle, config.sample_time, setup.integration_step, bound,
                           eta0=setup.initial_eta, record_substeps=measuring)
        self.actuators = Actuators(setup.actuators, config.input_bound, config.sample_time)
        self.waves = WaveDisturbance(config.waves, config.sample_time)
        self.current = None if setup.current.still else OceanCurrent(setup.current, config.sample_time)
        self.sensor = None if config.odometry.ideal else OdometrySensor(config.odometry, config.sample_time)
        self.navigation = NavigationSensors(config.navigation, config.sample_time, setup.integration_step,
                                            self.vehicle.params.gravity) if measuring else None
        self._coming_current = None
        self._samples = 0               # samples integrated: the navigation sensors' clock

    def coming_current(self):
        """The current's velocity over the coming sample, NED [m/s] (3,), None in still water: drawn
        once per sample, so the oracle may read it before the sample is integrated."""
        if self.current is not None and self._coming_current is None:
            self._coming_current = self.current.step()
        return self._coming_current

    def measure(self, eta, nu):
        """What the odometry hands over at this sample of the state (eta, nu) (NED/FRD), advancing the
        sensor one sample; the state itself when the odometry is ideal."""
        return (eta, nu) if self.sensor is None else self.sensor.measure(eta, nu)

    def step(self, tau, thrust=None):
        """Integrate the command as the actuators deliver it, with the wave force and the current, over one
        sample, and read the navigation sensors that are on at its integration steps.

        Parameters
        ----------
        tau : array_like, shape (6,)
            The commanded generalised force, FRD [N, N m]; with thrusters and no `thrust`, allocated to
            them (module docstring).
        thrust : array_like, shape (n,), optional
            With thrusters, the commanded thrust of each [N] (the MPC in thruster space's); `tau` is then
            not read.

        Returns
        -------
        PlantStep
        """
        current = self.coming_current()
        self._coming_current = None
        disturbance = self.waves.step()
        delivered, clipped = None, False
        try:
            if self.thrusters is None:
                command = self.actuators.deliver(tau, self.plant.time)
            else:
                if thrust is None:
                    thrust, clipped = self.thrusters.layout.allocate(tau)
                delivered = self.thrusters.deliver(thrust, self.plant.time)
                command = self.thrusters.force(delivered)
            applied = self.plant.step(command, disturbance, current)
            diverged = state_out_of_bounds(self.plant.eta, self.plant.nu)
        except PlantDiverged as error:
            applied, diverged = None, str(error)
        measurements = []
        if self.navigation is not None and not diverged:
            measurements = self.navigation.sample(self._samples, self.plant.substep_states)
        self._samples += 1
        return PlantStep(applied, disturbance, current, diverged or None, measurements, delivered, clipped)
