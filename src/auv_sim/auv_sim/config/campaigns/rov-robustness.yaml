# The robustness box scaled for an ROV (issue 29): the BlueROV2 Heavy (the `bluerov2` preset: von Benzon
# et al. 2022's model, 8 T200 thrusters, the MPC in thruster space) flown through what such a vehicle
# meets: waves, a plant that differs from the controller's model (the same kinds of error as
# robustness.yaml), an ocean current up to 0.5 m/s (half its top speed), noisy and late odometry, and
# thrusters that lose 0-30 % of their thrust each (per thruster, not per axis:
# plant.actuators.thruster_loss_max and _seed), one of them failing mid-mission in a third of the
# samples (plant.actuators.failed_thruster at failure_time_s), on the preset's mission and on random
# ROV missions. The controller knows none of it. The preset guides by ALOS, flown level (the reference's
# pitch 0, climbing by heave), its random missions the paper box's scaled to its mission (auv_sim
# config/bluerov2.yaml says how); the box as first flown, on the paper's LOS and the paper box's
# missions, is rov-robustness-los.yaml (its rows keep their ids). Flown on the leg's pitch reference
# (before 51c151d) its best variant passed 486 of 512 (docs/vehicles.md).
# auv-sil campaign src/auv_sim/auv_sim/config/campaigns/rov-robustness.yaml --out campaigns/rov-robustness
# 512 samples per variant (Sobol'), 3072 runs; the variants fly in order: the best first, then the three
# the issue names (minimax, nominal + observer, PID + observer), then the best's parts. The best plans
# from the state predicted to the present (latency-aware control): the odometry 0.1-0.2 s late capsizes
# the ROV's MPC without it (its roll has 1 cm of BG to right it), as the harsher box's delay does the
# Naminow-D's (docs/robustness.md). It also reads the thrusters' report (controller.thruster_telemetry: a
# stopped thruster planned without from the next sample), without which a vertical thruster's failure
# rolls the ROV past 12.5 deg before the late odometry shows it (docs/vehicles.md); minimax + observer +
# latency is the same without it. The PID is the untuned baseline.
# Criteria scaled to the vehicle: a cross-track RMS within rho_c = 1.0 m (about two lengths of its
# 0.457 m; the Naminow-D's box allows 3.0 m, about one of its lengths), roll within 12.5 deg as there.
# The missions' turns leave room in it: a waypoint taken rho_s = 1 m before a turn of theta puts the
# vehicle rho_s sin(theta) <= 1 m off the next leg, which ALOS closes within about Delta = 3 m, so
# the turns alone add y0^2 Delta / 2 per turn to the integral of y^2 along the path: about 0.3 m of RMS
# over the preset's mission (turns of 27, 90, 90 and 90 deg over 64 m) and the random ones (three of 10-99 deg
# over 36-72 m); even the paper's LOS, closing it linearly over the whole next leg, keeps
# rho_s sin(theta) / sqrt(3) <= 0.58 m (docs/vehicles.md).
preset: bluerov2
runs: 512
seed: 2029
sampling: sobol
t_max_s: 300
variants:
  minimax+observer+latency+telemetry: {mpc.solver: daqp, controller.observer.enabled: true,
                                       controller.latency.enabled: true, controller.thruster_telemetry: true}
  minimax: {mpc.solver: daqp}
  nominal+observer: {mpc.solver: daqp, controller.observer.enabled: true, mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
  pid+observer: {controller.type: pid, controller.observer.enabled: true}
  minimax+observer+latency: {mpc.solver: daqp, controller.observer.enabled: true, controller.latency.enabled: true}
  nominal+observer+latency: {mpc.solver: daqp, controller.observer.enabled: true, controller.latency.enabled: true,
                             mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
vary:
  waves.seed: {integers: [1, 1000000]}
  plant.model_error.mass_scale: {uniform: [0.9, 1.1]}
  plant.model_error.inertia_scale: {uniform: [0.9, 1.1]}
  plant.model_error.added_mass_scale: {uniform: [0.7, 1.3]}
  plant.model_error.damping_scale: {uniform: [0.7, 1.3]}
  plant.current.speed_mps: {uniform: [0.0, 0.5]}
  plant.current.direction_deg: {uniform: [-180.0, 180.0]}
  sensors.odometry.position_noise_std_m: {uniform: [0.0, 0.1]}
  sensors.odometry.attitude_noise_std_deg: {uniform: [0.0, 1.0]}
  sensors.odometry.linear_velocity_noise_std_mps: {uniform: [0.005, 0.02]}
  sensors.odometry.angular_velocity_noise_std_degps: {uniform: [0.05, 0.5]}
  sensors.odometry.delay_samples: {integers: [0, 2]}
  sensors.odometry.seed: {integers: [1, 1000000]}
  plant.actuators.thruster_loss_max: {uniform: [0.0, 0.3]}
  plant.actuators.thruster_loss_seed: {integers: [1, 1000000]}
  plant.actuators.failed_thruster: {choice: [-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,
                                            0, 1, 2, 3, 4, 5, 6, 7]}
  plant.actuators.failure_time_s: {uniform: [20.0, 80.0]}
  guidance.mission_seed: {choice: [0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}
criteria:
  roll_max_abs_deg: {max: 12.5}
  cross_track_rms_m: {max: 1.0}
