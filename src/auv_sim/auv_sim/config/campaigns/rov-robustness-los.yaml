# The ROV box as first flown (2026-12-24, docs/rov-robustness-los): rov-robustness.yaml's box on the
# bluerov2 preset as it was then, the paper's LOS law (guidance.law: los) and the paper's envelope for the
# random missions (80 x 80 m down to 20 m, legs >= 20 m), before the preset's guidance became ALOS and its
# random missions the ROV's (auv_sim config/bluerov2.yaml, docs/vehicles.md), and before its observer's
# bandwidth was set from the odometry's latency (10 rad/s then) and it was flown level (guidance.pitch_reference:
# leg then). Each variant names those values, so its rows keep their ids. It passes 26 of its first 184
# samples: the paper's law bends each leg into a pursuit curve in a current, an offset that grows with the
# leg, and the paper box's missions (121-240 m) outlast 300 s at an ROV's speed.
# auv-sil campaign src/auv_sim/auv_sim/config/campaigns/rov-robustness-los.yaml --out campaigns/rov-robustness-los
preset: bluerov2
runs: 512
seed: 2029
sampling: sobol
t_max_s: 300
variants:
  minimax+observer+latency: {mpc.solver: daqp, controller.observer.enabled: true, controller.latency.enabled: true,
                             guidance.law: los, guidance.alos.max_estimate_deg: 30.0,
                             guidance.random_mission.box_min_m: [0.0, 0.0, -20.0],
                             guidance.random_mission.box_max_m: [80.0, 80.0, -2.0],
                             guidance.random_mission.min_leg_m: 20.0,
                             controller.observer.bandwidth_radps: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0],
                             guidance.pitch_reference: leg}
  nominal+observer+latency: {mpc.solver: daqp, controller.observer.enabled: true, controller.latency.enabled: true,
                             mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                             guidance.law: los, guidance.alos.max_estimate_deg: 30.0,
                             guidance.random_mission.box_min_m: [0.0, 0.0, -20.0],
                             guidance.random_mission.box_max_m: [80.0, 80.0, -2.0],
                             guidance.random_mission.min_leg_m: 20.0,
                             controller.observer.bandwidth_radps: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0],
                             guidance.pitch_reference: leg}
  minimax: {mpc.solver: daqp,
            guidance.law: los, guidance.alos.max_estimate_deg: 30.0,
            guidance.random_mission.box_min_m: [0.0, 0.0, -20.0],
            guidance.random_mission.box_max_m: [80.0, 80.0, -2.0],
            guidance.random_mission.min_leg_m: 20.0,
            controller.observer.bandwidth_radps: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0],
            guidance.pitch_reference: leg}
  nominal+observer: {mpc.solver: daqp, controller.observer.enabled: true, mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                     guidance.law: los, guidance.alos.max_estimate_deg: 30.0,
                     guidance.random_mission.box_min_m: [0.0, 0.0, -20.0],
                     guidance.random_mission.box_max_m: [80.0, 80.0, -2.0],
                     guidance.random_mission.min_leg_m: 20.0,
                     controller.observer.bandwidth_radps: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0],
                     guidance.pitch_reference: leg}
  pid+observer: {controller.type: pid, controller.observer.enabled: true,
                 guidance.law: los, guidance.alos.max_estimate_deg: 30.0,
                 guidance.random_mission.box_min_m: [0.0, 0.0, -20.0],
                 guidance.random_mission.box_max_m: [80.0, 80.0, -2.0],
                 guidance.random_mission.min_leg_m: 20.0,
                 controller.observer.bandwidth_radps: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0],
                 guidance.pitch_reference: leg}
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
