"""The paper's closed loop in a plain Python loop: plant + waves, LOS guidance, minimax MPC.

Step k, in the order the lockstep ROS graph uses: the plant's state at t_k goes to
guidance (reference at t_k) and with it to the MPC (tau at t_k); the plant then
integrates tau and the wave force held over [t_k, t_k+1). The run ends when the
mission is complete or at t_max. No ROS, no wall clock in the loop: the same
scenario gives the same trajectory, bit for bit, and the same as the lockstep graph
(the state and reference take the same trip through the message frames here).

`sil.velocity_feedback: commanded` reproduces the authors' simulation, not physics
(`MM_MPC_Conf.m` of ijimoh200/MPC-for-6DoF-AUVs, Chapter7: the statement
`x(:,k) = awgn([x(1:6,k); u_],100)` at the top of its loop, `u_` the commanded velocity
`ueta = Dueta + u_`, tau computed with `Ck*u_ + Dk*u_ + gk`): the MPC is given its own
commanded velocity nu_c (zero at the start, as the code's `u_`) in place of the measured
one, so its prediction and chi (eq. (20)'s C, D, g) are evaluated at nu_c, and after the
plant's sample its velocity is overwritten with nu_c + dnu_0, the next nu_c. The
positions and angles still come from the integration.

`navigation.enabled` puts the vehicle's navigation between the sensors and the controllers: the
navigation filter (auv_guidance.core.navigator), started at the launch, takes the IMU samples, DVL
velocities, pressures and position fixes each sample's integration produced, as they arrive, and
guidance and the controller fly on its estimate with its stamp (taken_at, which latency-aware
control predicts from); the log keeps the estimate's NEES against the true state. The sensors'
measurements go to the filter in the dynamics' frames (NED, FRD, the DVL's own).

`simulation.parameter_schedule` changes dynamic parameters during the run: each entry is taken at
the first sample with t_k >= t_s, by guidance before its update and by the controller before its
solve, through the same Tuning (auv_msgs_py.core.tuning) the nodes take a live or scheduled change
with. Without a schedule nothing of it runs.
"""

import time

import numpy as np

from auv_guidance.core.assembly import build_guidance
from auv_guidance.core.navigation_measurements import DepthPressure, DvlVelocity, ImuSample, PositionFix
from auv_guidance.core.navigator import Navigator, pose_and_velocity_nees
from auv_mpc.core.controller import build_controller, retuned
from auv_msgs_py.core.clock import sample_ns
from auv_msgs_py.core.frames import as_measured, reference_as_published
from auv_msgs_py.core.params import flatten
from auv_sim.sil.run_log import RunLog
from auv_sim.sil.scenario import Scenario
from auv_sim.simulator import navigation_sensors as sensed
from auv_sim.simulator.assembly import SimulatedPlant


def simulate(scenario: Scenario):
    """Run the scenario to mission complete, a plant fault or t_max."""
    world = SimulatedPlant(scenario.plant)
    plant = world.plant
    guidance = build_guidance(scenario.guidance_setup)
    # controller.oracle: the controller flies the plant's own model, and is handed the current.
    oracle = scenario.controller.oracle
    estimating = scenario.controller.observer.enabled
    latent = scenario.controller.latency.enabled    # controller.latency: plan from the state predicted to now
    reported = scenario.controller.thruster_telemetry   # controller.thruster_telemetry: which thrusters stopped
    controller = build_controller(scenario.control, world.vehicle if oracle else None)
    log = RunLog(waypoints_ned=guidance.waypoints, input_bound=scenario.input_bound,
                 sample_time=scenario.sample_time)
    if world.thrusters is not None:
        log.thrust_limits = (world.thrusters.layout.reverse_limits, world.thrusters.layout.forward_limits)
    if reported:
        log.thrusters_planned_without = []
    steps = int(round(scenario.t_max / scenario.sample_time))
    # The authors' loop: the commanded velocity, given to the MPC and written into the plant.
    commanded = np.zeros(6) if scenario.velocity_feedback == "commanded" else None
    tunings = _scheduled_tunings(scenario)
    # navigation.enabled: the controllers fly on the navigation filter's estimate, started at the launch.
    navigator = (Navigator(scenario.navigation, scenario.sample_time, *as_measured(plant.eta, plant.nu))
                 if scenario.navigation is not None and scenario.navigation.enabled else None)
    started = time.perf_counter()
    for k in range(steps + 1):
        if tunings:
            controller = _take_changes(tunings, sample_ns(k, scenario.sample_time), guidance, controller, log)
        # The true state as the nodes see it after its trip through messages (what the log keeps),
        # and what the controllers get of it (navigation errors, if any).
        eta, nu = as_measured(plant.eta, plant.nu)
        if navigator is None:
            measured_eta, measured_nu = world.measure(eta, nu)
            if world.sensor is not None:        # as the nodes get it: a trip through odometry's frames
                measured_eta, measured_nu = as_measured(measured_eta, measured_nu)
            taken_at = k if world.sensor is None else world.sensor.taken_at     # the measurement's own sample
        else:
            estimate, taken_at = navigator.estimate()
            measured_eta, measured_nu = as_measured(estimate.eta, estimate.nu)
            truth = (eta, nu) if taken_at == k else (log.eta[taken_at], log.nu[taken_at])
            log.navigation.append((taken_at, *pose_and_velocity_nees(estimate, *truth)))
        if latent:      # guidance and the controller plan from the state predicted to the present sample
            measured_eta, measured_nu = controller.present(
                measured_eta, measured_nu, taken_at, k, **({"current_ned": world.coming_current()} if oracle else {}))
        reached_before = len(guidance.reached)
        # With navigation the graph's guidance reads the state the MPC node plans from off /auv/control/odom:
        # one more trip through odometry's frames (exact for the position, which is all LOS takes but for a
        # vertical leg's heading).
        guided_eta = measured_eta if navigator is None else as_measured(measured_eta, measured_nu)[0]
        y_ref = reference_as_published(guidance.update(guided_eta))
        if len(guidance.reached) > reached_before:
            log.reached.extend((index, plant.time) for index in guidance.reached[reached_before:])
        start, end = guidance.active_leg()
        log.time.append(plant.time)
        log.eta.append(eta)
        log.nu.append(nu)
        log.reference.append(y_ref)
        log.active.append(guidance.active)
        log.leg_start.append(start)
        log.leg_end.append(end)
        if guidance.complete or k == steps:
            break
        result = controller.solve(measured_eta, measured_nu if commanded is None else commanded, y_ref,
                                  **({"current_ned": world.coming_current()} if oracle else {}))
        if result.fallback:
            log.faults.add("solver_fallbacks", plant.time)
        if result.restarted:
            log.faults.add("solver_restarts", plant.time)
        # The MPC in thruster space gives each thruster's thrust; the PID's tau the plant allocates.
        sample = world.step(result.tau, getattr(result, "thrust", None))
        if sample.diverged:
            # Stamped, as the plant node stamps it, with the last state that was sound.
            log.fault = f"plant diverged at t = {log.time[-1] + scenario.sample_time:.2f} s: {sample.diverged}"
            log.faults.add("plant_diverged", log.time[-1],
                           detail={"node": "plant", "time_s": log.time[-1], "reason": log.fault})
            break
        if navigator is not None:
            navigator.take(_filter_inputs(sample.measurements))
        if commanded is not None:
            commanded = commanded + result.dnu[0]
            plant.overwrite_velocity(commanded)
        log.tau.append(sample.applied)
        if sample.thrust is not None:
            log.thrust.append(sample.thrust)
            log.allocation_clipped += int(sample.allocation_clipped)
            if reported:        # the thrusters' report of the sample: one that stopped is planned without
                newly = controller.take_thruster_report(result.thrust, sample.thrust)
                log.thrusters_planned_without.extend(
                    (index, sample_ns(k + 1, scenario.sample_time) * 1e-9) for index in sorted(newly))
        log.disturbance.append(sample.disturbance)
        if estimating:
            log.disturbance_estimate.append(controller.estimate.copy())
        log.solve_time.append(result.solve_time)
        log.iterations.append(result.iterations)
        log.status.append(result.status)
    log.complete = guidance.complete
    if navigator is not None:
        log.navigation_refused, log.navigation_refusal = navigator.refused, navigator.refusal
    log.wall_time = time.perf_counter() - started
    return log


def _filter_inputs(measurements):
    """The navigation filter's inputs of the sensors' measurements, in their order of arrival: each
    with its stamp, its covariance the diagonal of the variances the sensor reports."""
    inputs = []
    for measurement in measurements:
        if isinstance(measurement, sensed.ImuMeasurement):
            inputs.append(ImuSample(measurement.stamp_ns, measurement.specific_force, measurement.angular_rate))
        elif isinstance(measurement, sensed.DvlMeasurement):
            inputs.append(DvlVelocity(measurement.stamp_ns, measurement.velocity, np.diag(measurement.variance)))
        elif isinstance(measurement, sensed.PressureMeasurement):
            inputs.append(DepthPressure(measurement.stamp_ns, measurement.pressure, measurement.variance))
        else:
            inputs.append(PositionFix(measurement.stamp_ns, measurement.position, np.diag(measurement.variance)))
    return inputs


def _scheduled_tunings(scenario):
    """(guidance's, the controller's) Tunings of the scenario's parameter schedule; None without one."""
    if not scenario.parameter_schedule:
        return None
    parameters = flatten(scenario.parameters)
    return (scenario.guidance_setup.tuning(parameters, scenario.parameter_schedule),
            scenario.control.tuning(parameters, scenario.parameter_schedule))


def _take_changes(tunings, stamp_ns, guidance, controller, log):
    """The schedule's changes due at this sample, taken as the nodes take them; the controller to fly on."""
    los_tuning, mpc_tuning = tunings
    los, changes = los_tuning.take(stamp_ns)
    if los is not None:
        guidance.retune(los)
    parsed, controller_changes = mpc_tuning.take(stamp_ns)
    if parsed is not None:
        controller = retuned(controller, parsed, controller_changes)
    log.parameter_changes.extend(changes + controller_changes)
    return controller
