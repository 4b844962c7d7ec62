# Does the worst-case term pay where the box is harsher? The robustness box (robustness.yaml) no
# longer separates the MPC variants: all pass within one sample of 100 %. Here the same kinds of
# uncertainty go further: a current up to 0.6 m/s (three quarters of the 0.8 m/s cruise), every
# added-mass and damping derivative +-50 %, thrusters at 40-100 % of the bound the controller
# assumes, and 0-4 samples of odometry delay; the same criteria. The minimax and the nominal MPC
# (d_bar = 0), each with and without the disturbance observer, on the physical vehicle and DAQP
# (docs/robustness.md, "A harsher box").
# auv-sil campaign src/auv_sim/auv_sim/config/campaigns/robustness-harsh.yaml --out campaigns/robustness-harsh
preset: tuned
runs: 128
seed: 2027
sampling: sobol
t_max_s: 600
variants:
  minimax: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp}
  nominal: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp, mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
  minimax+observer: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp, controller.observer.enabled: true}
  nominal+observer: {vehicle.inertia_about: center_of_gravity, mpc.solver: daqp, controller.observer.enabled: true,
                     mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
vary:
  waves.seed: {integers: [1, 1000000]}
  plant.model_error.mass_scale: {uniform: [0.9, 1.1]}
  plant.model_error.inertia_scale: {uniform: [0.9, 1.1]}
  plant.model_error.added_mass_scale: {uniform: [0.5, 1.5]}
  plant.model_error.damping_scale: {uniform: [0.5, 1.5]}
  plant.current.speed_mps: {uniform: [0.0, 0.6]}
  plant.current.direction_deg: {uniform: [-180.0, 180.0]}
  sensors.odometry.position_noise_std_m: {uniform: [0.0, 0.3]}
  sensors.odometry.attitude_noise_std_deg: {uniform: [0.0, 1.0]}
  sensors.odometry.linear_velocity_noise_std_mps: {uniform: [0.01, 0.05]}
  sensors.odometry.angular_velocity_noise_std_degps: {uniform: [0.05, 0.5]}
  sensors.odometry.delay_samples: {integers: [0, 4]}
  sensors.odometry.seed: {integers: [1, 1000000]}
  plant.actuators.bound_scale: {uniform: [0.4, 1.0]}
  guidance.mission_seed: {choice: [0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}
criteria:
  roll_max_abs_deg: {max: 12.5}
  cross_track_rms_m: {max: 3.0}
