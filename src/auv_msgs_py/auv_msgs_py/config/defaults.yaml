# The value each node declares its parameters with (auv_msgs_py.ros.parameters), so that a bare
# `ros2 run` of any node flies the paper's scenario: every parameter but the vehicle's (config/vehicle.yaml),
# as auv_sim's `paper` preset sets it (that file says where each value comes from; the test
# tests/auv_msgs_py/ros/test_parameters.py holds the two equal). A ROS 2 parameter file.
/**:
  ros__parameters:
    sample_time_s: 0.1
    input_bound: [2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0]
    plant:
      integration_step_s: 0.0125
      initial_position_m: [0.0, 0.0, 0.0]
      initial_yaw_deg: 0.0
      model_error:
        mass_scale: 1.0
        inertia_scale: [1.0, 1.0, 1.0]
        added_mass_scale: 1.0
        damping_scale: 1.0
        center_of_gravity_offset_m: [0.0, 0.0, 0.0]
        center_of_buoyancy_offset_m: [0.0, 0.0, 0.0]
        buoyancy_offset_n: 0.0
      current:
        speed_mps: 0.0
        direction_deg: 0.0
        speed_std_mps: 0.0
        direction_std_deg: 0.0
        time_constant_s: 600.0
        seed: 1
      actuators:
        bound_scale: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
        time_constant_s: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        failed_axis: -1
        failure_time_s: 0.0
        thruster_loss_max: 0.0
        thruster_loss_seed: 1
        failed_thruster: -1
    waves:
      enabled: true
      seed: 1
      shared_axes: true
      damping_ratio: 0.2573
      peak_frequency_radps: 0.8
      gain: 1.5
      noise_std: 0.15
      bias_limit_n: 100.0
      bias_rate_std_n_per_sqrt_s: 3.0
    guidance:
      mission_file: missions/paper.yaml
      mission_seed: 0
      progress_file: ''
      random_mission:
        waypoints: 4
        box_min_m: [0.0, 0.0, -20.0]
        box_max_m: [80.0, 80.0, -2.0]
        min_leg_m: 20.0
        max_turn_deg: 100.0
        max_climb_deg: 30.0
      circle_of_acceptance_m: 0.5
      sphere_of_acceptance_m: 3.0
      max_pitch_reference_deg: 60.0
      law: los
      pitch_reference: leg
      lookahead_horizontal_m: 3.0
      lookahead_vertical_m: 3.0
      ilos:
        kappa: 1.0
      alos:
        gamma_horizontal_radpms: 0.11
        gamma_vertical_radpms: 0.11
        max_estimate_deg: 30.0
    controller:
      type: mpc
      pid:
        natural_frequency_radps: [3.2, 1.5, 1.5, 1.5, 1.5, 1.5]
        damping_ratio: [1.0, 0.9, 0.9, 0.9, 0.9, 0.9]
        integral_time_s: [0.0, 10.0, 10.0, 10.0, 10.0, 10.0]
      observer:
        enabled: false
        bandwidth_radps: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
        delay_samples: -1
      latency:
        enabled: false
        max_age_samples: 10
        integration_step_s: 0.0125
      oracle: false
      thruster_telemetry: false
    mpc:
      horizon: 10
      control_horizon: 2
      q: [5.0, 5.0, 5.0, 0.1, 0.1, 0.1]
      r: [18.0, 18.0, 18.0, 18.0, 18.0, 18.0]
      d_bar: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
      eps_abs: 0.0005
      eps_rel: 0.0005
      max_iter: 4000
      polishing: true
      disturbance: worst_case
      solver: osqp
      formulation: epigraph
      daqp:
        primal_tolerance: 1.0e-09
        dual_tolerance: 1.0e-12
    sensors:
      odometry:
        position_noise_std_m: [0.0, 0.0, 0.0]
        attitude_noise_std_deg: [0.0, 0.0, 0.0]
        linear_velocity_noise_std_mps: [0.0, 0.0, 0.0]
        angular_velocity_noise_std_degps: [0.0, 0.0, 0.0]
        position_bias_std_m: [0.0, 0.0, 0.0]
        attitude_bias_std_deg: [0.0, 0.0, 0.0]
        bias_time_constant_s: 300.0
        delay_samples: 0
        seed: 1
      imu:
        enabled: false
        rate_hz: 80.0
        delay_s: 0.0
        dropout_probability: 0.0
        attitude_noise_std_deg: [0.5, 0.5, 1.0]
        gyro_noise_density_degps_per_sqrt_hz: 0.007
        gyro_bias_std_degph: 10.0
        accelerometer_noise_density_ug_per_sqrt_hz: 120.0
        accelerometer_bias_std_ug: 30.0
        bias_time_constant_s: 300.0
        output: mean
        seed: 1
      dvl:
        enabled: false
        rate_hz: 5.0
        delay_s: 0.1
        dropout_probability: 0.0
        noise_std_mps: [0.01, 0.01, 0.01]
        bias_std_mps: [0.001, 0.001, 0.001]
        bias_time_constant_s: 300.0
        mounting_position_m: [-1.378, 0.0, -0.15]
        mounting_rpy_deg: [0.0, 0.0, 0.0]
        seed: 1
      depth:
        enabled: false
        rate_hz: 20.0
        delay_s: 0.04
        dropout_probability: 0.0
        noise_std_pa: 20.0
        bias_std_pa: 0.0
        bias_time_constant_s: 300.0
        water_density_kgpm3: 1025.0
        atmospheric_pressure_pa: 101325.0
        seed: 1
      usbl:
        enabled: false
        rate_hz: 0.5
        delay_s: 0.5
        dropout_probability: 0.0
        noise_std_m: 0.1
        noise_std_per_range: 0.01
        bias_std_m: [0.0, 0.0, 0.0]
        bias_time_constant_s: 300.0
        transceiver_position_m: [0.0, 0.0, 0.0]
        sound_speed_mps: 1500.0
        max_range_m: 1000.0
        seed: 1
    navigation:
      enabled: false
      imu_rate_hz: 80.0
      imu_sample: mean
      dvl_bias_std_mps: 0.001
      dvl_bias_time_constant_s: 300.0
      gyro_noise_density_degps_per_sqrt_hz: 0.007
      accelerometer_noise_density_ug_per_sqrt_hz: 120.0
      gyro_bias_random_walk_degph_per_sqrt_h: 49.0
      accelerometer_bias_random_walk_ug_per_sqrt_s: 2.45
      dvl_mounting_position_m: [-1.378, 0.0, -0.15]
      dvl_mounting_rpy_deg: [0.0, 0.0, 0.0]
      depth_sensor_position_m: [0.0, 0.0, 0.0]
      fix_position_m: [0.0, 0.0, 0.0]
      water_density_kgpm3: 1025.0
      atmospheric_pressure_pa: 101325.0
      buffer_duration_s: 3.0
      initial_position_std_m: 0.5
      initial_velocity_std_mps: 0.05
      initial_attitude_std_deg: [0.5, 0.5, 1.0]
      initial_accelerometer_bias_std_ug: 30.0
      initial_gyro_bias_std_degph: 10.0
      seed: 1
      checkpoint_file: ''
    simulation:
      t_max_s: 600.0
      parameter_schedule: ''
    sil:
      velocity_feedback: measured
      lockstep: true
      real_time_factor: 1.0
      command_timeout_s: 0.5
      resend_period_s: 0.1
      max_reference_age_s: 0.25
      min_subscribers: 0
      expected_readers: ''
      tuning_file: ''
      exit_at_end: false
      shared_clock: false
