# The paper's scenario (Jimoh & Yue, Sec. 4; DESIGN sections 5-8), exactly as published
# where the paper gives a value; where it does not, the choice is marked "not in the paper".
# A ROS 2 parameter file: `--ros-args --params-file config/vehicle.yaml --params-file config/paper.yaml`.
/**:
  ros__parameters:
    sample_time_s: 0.1                 # not in the paper; the authors' code
    input_bound: [2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0]   # |tau_i| <= 2000 (N, N m)
    plant:
      integration_step_s: 0.0125       # RK4 step, from the convergence check (docs/replication.md)
      initial_position_m: [0.0, 0.0, 0.0]   # ENU map
      initial_yaw_deg: 0.0             # ENU map: facing +x
      model_error:                     # not in the paper: the plant's vehicle differs from the controller's
        mass_scale: 1.0                # neutral values: the plant is the nominal vehicle
        inertia_scale: [1.0, 1.0, 1.0]
        added_mass_scale: 1.0
        damping_scale: 1.0
        center_of_gravity_offset_m: [0.0, 0.0, 0.0]
        center_of_buoyancy_offset_m: [0.0, 0.0, 0.0]
        buoyancy_offset_n: 0.0
      current:                         # not in the paper: an ocean current in the map frame (Fossen's model)
        speed_mps: 0.0                 # 0: none
        direction_deg: 0.0             # flows towards this ENU heading (0: +x east)
        speed_std_mps: 0.0             # Gauss-Markov variation about the mean (0: constant)
        direction_std_deg: 0.0
        time_constant_s: 600.0
        seed: 1
      actuators:                       # not in the paper: weaker, slower or failing actuators
        bound_scale: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
        time_constant_s: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        failed_axis: -1                # -1: none; 0..5: X Y Z K M N
        failure_time_s: 0.0
        thruster_loss_max: 0.0           # thrusters: each delivers 1 - l_i, l_i in [0, this] (0: none)
        thruster_loss_seed: 1
        failed_thruster: -1             # thrusters: the one that fails at failure_time_s; -1 none
    waves:
      enabled: true
      seed: 1
      shared_axes: true                # tau_w_X = tau_w_Y = tau_w_Z, as in the paper
      damping_ratio: 0.2573
      peak_frequency_radps: 0.8
      gain: 1.5
      noise_std: 0.15
      bias_limit_n: 100.0
      bias_rate_std_n_per_sqrt_s: 3.0  # not in the paper: Wiener increment intensity
    guidance:
      mission_file: missions/paper.yaml    # a mission auv_guidance ships (or an absolute path)
      mission_seed: 0                  # 0: the mission file; n > 0: the random mission of seed n
      progress_file: ''                # for a respawned guidance (`auv-sil run --processes` names one)
      random_mission:                  # not in the paper: missions for robustness campaigns
        waypoints: 4
        box_min_m: [0.0, 0.0, -20.0]   # ENU map, like the paper's mission envelope
        box_max_m: [80.0, 80.0, -2.0]
        min_leg_m: 20.0                # the paper's legs are 36-47 m
        max_turn_deg: 100.0            # the paper's turns are 90-97 deg
        max_climb_deg: 30.0
      circle_of_acceptance_m: 0.5      # rho_c = L/6
      sphere_of_acceptance_m: 3.0      # rho_s = L
      max_pitch_reference_deg: 60.0    # not in the paper: bounds theta_p on steep legs
      law: los                         # los: the paper's; ilos, alos: current-aware (not in the paper)
      pitch_reference: leg             # leg: the leg's theta_p, eq. (13); level: 0 (not in the paper)
      lookahead_horizontal_m: 3.0      # ilos, alos: Delta_h = L
      lookahead_vertical_m: 3.0        # ilos, alos: Delta_v = L
      ilos:
        kappa: 1.0                     # integral gain
      alos:
        gamma_horizontal_radpms: 0.11  # kappa / Delta_h^2: the small-error integral gain of ilos
        gamma_vertical_radpms: 0.11    # kappa / Delta_v^2
        max_estimate_deg: 30.0         # projection bound on the crab-angle estimates
    controller:
      type: mpc                        # mpc: the paper's minimax MPC; pid: the baseline autopilot
      pid:                             # not in the paper: the baseline (auv_mpc/core/pid.py says how it was tuned)
        natural_frequency_radps: [3.2, 1.5, 1.5, 1.5, 1.5, 1.5]
        damping_ratio: [1.0, 0.9, 0.9, 0.9, 0.9, 0.9]
        integral_time_s: [0.0, 10.0, 10.0, 10.0, 10.0, 10.0]
      observer:                        # not in the paper: a disturbance observer (auv_mpc/core/observer.py), MPC or PID
        enabled: false
        bandwidth_radps: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]   # 1/omega = Ts: docs/robustness.md
        delay_samples: -1                # the odometry's latency: -1, sensors.odometry.delay_samples
      latency:                         # not in the paper: plan from the state predicted to now (auv_mpc.core.latency)
        enabled: false
        max_age_samples: 10            # the oldest measurement predicted over: 1 s
        integration_step_s: 0.0125     # RK4 step of the prediction: the plant's
      oracle: false                    # true: the controller knows the plant's model error and the current
      thruster_telemetry: false        # true: the MPC plans without a thruster that reports it stopped
    mpc:
      horizon: 10
      control_horizon: 2
      q: [5.0, 5.0, 5.0, 0.1, 0.1, 0.1]
      r: [18.0, 18.0, 18.0, 18.0, 18.0, 18.0]
      d_bar: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
      eps_abs: 5.0e-4                  # OSQP tolerances: not in the paper (docs/benchmarks.md)
      eps_rel: 5.0e-4
      max_iter: 4000
      polishing: true
      disturbance: worst_case          # joint_min: the authors' code (min over D too), not the paper's minimax
      solver: osqp                     # QP backend: osqp (ADMM, to eps_*) or daqp (dual active set, exact)
      formulation: epigraph            # the QP in [U; t]; condensed: in U alone, DAQP only (auv_mpc/core/condensed.py)
      daqp:
        primal_tolerance: 1.0e-9       # DAQP feasibility tolerances (its default 1e-6 leaves 5e-6 in U)
        dual_tolerance: 1.0e-12
    sensors:                           # not in the paper: navigation errors on the odometry the controllers get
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
      # Sensors at their own rates, each off by default (auv_sim/simulator/navigation_sensors.py says where
      # each value comes from): published by the plant node, stamped when taken, arriving late.
      imu:                             # AHRS attitude, gyro rates, specific force; at the body origin
        enabled: false
        rate_hz: 80.0                  # the integration's 80 Hz: a period must be whole integration steps
        delay_s: 0.0
        dropout_probability: 0.0
        attitude_noise_std_deg: [0.5, 0.5, 1.0]    # an MTi-30 AHRS: roll/pitch 0.5 deg, heading 1.0 deg RMS
        gyro_noise_density_degps_per_sqrt_hz: 0.007   # an MTi-1: 0.007 deg/s/sqrt(Hz), 10 deg/h
        gyro_bias_std_degph: 10.0
        accelerometer_noise_density_ug_per_sqrt_hz: 120.0   # an MTi-1: 120 ug/sqrt(Hz), 0.03 mg
        accelerometer_bias_std_ug: 30.0
        bias_time_constant_s: 300.0
        output: mean                   # the means over each period (an integrating IMU); point: the value at the stamp
        seed: 1
      dvl:                             # bottom-track velocity in dvl_link: a Water Linked A50
        enabled: false
        rate_hz: 5.0                   # its ping rate at 1.5-14 m altitude
        delay_s: 0.1
        dropout_probability: 0.0
        noise_std_mps: [0.01, 0.01, 0.01]
        bias_std_mps: [0.001, 0.001, 0.001]   # its long-term accuracy, +-0.1 cm/s
        bias_time_constant_s: 300.0
        mounting_position_m: [-1.378, 0.0, -0.15]   # base_link FLU: under the hull at the CG
        mounting_rpy_deg: [0.0, 0.0, 0.0]
        seed: 1
      depth:                           # absolute pressure p = p_atm + rho g z: a TE MS5837-30BA
        enabled: false
        rate_hz: 20.0
        delay_s: 0.04                  # a pressure and a temperature conversion at OSR 8192
        dropout_probability: 0.0
        noise_std_pa: 20.0             # its resolution, 0.2 mbar
        bias_std_pa: 0.0               # zeroed at the surface
        bias_time_constant_s: 300.0
        water_density_kgpm3: 1025.0    # seawater
        atmospheric_pressure_pa: 101325.0
        seed: 1
      usbl:                            # position fixes in map, std sigma_0 + k slant range
        enabled: false
        rate_hz: 0.5
        delay_s: 0.5                   # processing and the acoustic telemetry back, after range / c
        dropout_probability: 0.0
        noise_std_m: 0.1
        noise_std_per_range: 0.01
        bias_std_m: [0.0, 0.0, 0.0]
        bias_time_constant_s: 300.0
        transceiver_position_m: [0.0, 0.0, 0.0]   # map ENU: at the surface above the origin
        sound_speed_mps: 1500.0
        max_range_m: 1000.0
        seed: 1
    navigation:                        # not in the paper: a navigation filter between the sensors and the controllers
      enabled: false                   # true: fly on the filter's estimate (auv_guidance/core/navigator.py), not sensors.odometry
      imu_rate_hz: 80.0                # what the filter assumes of the sensors above (their datasheets)
      imu_sample: mean              # mean: over the period ending at its stamp; point: held until the next sample
      dvl_bias_std_mps: 0.001       # sensors.dvl's bias, in the filter's state; 0: the DVL's errors taken as white
      dvl_bias_time_constant_s: 300.0
      gyro_noise_density_degps_per_sqrt_hz: 0.007
      # The datasheet's 120 (sensors.imu's), consistent on the means; point samples need ~2000, since they
      # leave out the thrust's steps at the sample boundaries (docs/robustness.md, "The navigation box").
      accelerometer_noise_density_ug_per_sqrt_hz: 120.0
      gyro_bias_random_walk_degph_per_sqrt_h: 49.0      # 10 deg/h x sqrt(2 / 300 s): the Gauss-Markov bias's walk
      accelerometer_bias_random_walk_ug_per_sqrt_s: 2.45   # 30 ug x sqrt(2 / 300 s)
      dvl_mounting_position_m: [-1.378, 0.0, -0.15]     # base_link FLU, as sensors.dvl is mounted
      dvl_mounting_rpy_deg: [0.0, 0.0, 0.0]
      depth_sensor_position_m: [0.0, 0.0, 0.0]
      fix_position_m: [0.0, 0.0, 0.0]
      water_density_kgpm3: 1025.0
      atmospheric_pressure_pa: 101325.0
      buffer_duration_s: 3.0           # a fix up to 3 s late is fused where it belongs
      initial_position_std_m: 0.5      # the launch: a surface GNSS fix before the dive
      initial_velocity_std_mps: 0.05
      initial_attitude_std_deg: [0.5, 0.5, 1.0]        # the AHRS's
      initial_accelerometer_bias_std_ug: 30.0
      initial_gyro_bias_std_degph: 10.0
      seed: 1
      checkpoint_file: ''          # for a respawned lockstep navigation node (`auv-sil run --processes` names one)
    simulation:
      t_max_s: 600.0
      parameter_schedule: ''           # changes while it flies, as a list or its JSON text (a node's): docs/tuning.md
    sil:                               # the ROS graph (DESIGN section 3)
      velocity_feedback: measured      # commanded: the authors' code overwrites the velocity (plain loop only)
      lockstep: true                   # the plant waits for each wrench; false: free-running
      real_time_factor: 1.0            # free-running only
      command_timeout_s: 0.5           # wall time the MPC must be gone before the zero-wrench fallback
      resend_period_s: 0.1             # wall time before the plant re-sends its state
      max_reference_age_s: 0.25        # free-running only: older references are refused
      min_subscribers: 0               # the plant holds t_0 until this many subscribe to odometry
      expected_readers: ''             # the readers a node's streams wait for (`auv-sil run` counts them)
      tuning_file: ''                  # for a respawned MPC or guidance (`auv-sil run --processes` names one)
      exit_at_end: false               # the plant node idles at the run's end (true: its process ends; sil.launch.py)
      shared_clock: false              # the plant owns /clock (true: several vehicles on one, auv-sil run --vehicles)
