# Does minimax pay, once the controller has an observer? The tuned MPC and the PID baseline, with
# and without the disturbance observer (controller.observer), minimax and nominal (d_bar = 0),
# with current-aware guidance (guidance.law: alos), and the oracle: the minimax MPC given the true
# plant and current (controller.oracle), which tells "no controller on this model could" from
# "this controller did not". Each flies the same samples (common random numbers) of what a vehicle
# meets: waves, a plant that differs from the controller's model, an ocean current, noisy and
# late navigation, weaker thrusters, and other missions (docs/robustness.md).
# auv-sil campaign src/auv_sim/auv_sim/config/campaigns/robustness.yaml --out campaigns/robustness
# 512 samples per variant (Sobol' keeps its first samples as `runs` grows, and a power of two
# keeps it balanced), 3584 runs.
#
# Every variant flies the physical vehicle (inertias about the CG, vehicle.inertia_about): the
# model-error scales then act on I_c and a PD added mass, so no draw of the box gives an M that is
# not positive definite or nearly singular (docs/robustness.md). The MPCs solve on DAQP (exact,
# and faster than OSQP here).
preset: tuned
runs: 512
seed: 2026
sampling: sobol
t_max_s: 600
variants:
  minimax: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp}
  minimax+observer: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp, controller.observer.enabled: true}
  nominal+observer: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp, controller.observer.enabled: true,
                     mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
  pid: {vehicle.inertia_about: center_of_gravity, controller.type: pid}
  pid+observer: {vehicle.inertia_about: center_of_gravity, controller.type: pid, controller.observer.enabled: true}
  minimax+observer+alos: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp,
                          controller.observer.enabled: true, guidance.law: alos}
  oracle: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp, controller.oracle: true}
vary:
  waves.seed: {integers: [1, 1000000]}
  plant.model_error.mass_scale: {uniform: [0.9, 1.1]}
  plant.model_error.inertia_scale: {uniform: [0.9, 1.1]}
  plant.model_error.added_mass_scale: {uniform: [0.7, 1.3]}
  plant.model_error.damping_scale: {uniform: [0.7, 1.3]}
  plant.current.speed_mps: {uniform: [0.0, 0.3]}
  plant.current.direction_deg: {uniform: [-180.0, 180.0]}
  sensors.odometry.position_noise_std_m: {uniform: [0.0, 0.3]}
  sensors.odometry.attitude_noise_std_deg: {uniform: [0.0, 1.0]}
  sensors.odometry.linear_velocity_noise_std_mps: {uniform: [0.01, 0.05]}
  sensors.odometry.angular_velocity_noise_std_degps: {uniform: [0.05, 0.5]}
  sensors.odometry.delay_samples: {integers: [0, 2]}
  sensors.odometry.seed: {integers: [1, 1000000]}
  plant.actuators.bound_scale: {uniform: [0.6, 1.0]}
  guidance.mission_seed: {choice: [0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}
criteria:
  roll_max_abs_deg: {max: 12.5}
  cross_track_rms_m: {max: 3.0}
