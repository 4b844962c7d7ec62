# The `bluerov2` preset: the BlueROV2 Heavy (auv_msgs_py config/vehicles/bluerov2_heavy.yaml: von
# Benzon et al. 2022's model, 8 T200 thrusters) flying an ROV's mission (auv_guidance
# missions/bluerov2.yaml) with the minimax MPC in thruster space (auv_mpc/core/minimax.py): each
# thruster's limits are the QP's input bounds. The numbers below are chosen by design, not by a search:
#   * guidance: rho_c = 1.0 m (about 2 L, L = 0.457 m), rho_s = 1.0 m: the LOS point a little over two
#     lengths ahead, a waypoint taken within two lengths of it (the paper's rho_s = L of a 3 m hull
#     would be 0.46 m here, tighter than the ROV's own turning). The MPC chases a point rho_c ahead
#     over a 1 s horizon, so it cruises below the surge speed its thrusters can hold (about 0.95 m/s
#     where 127.6 N meets 13.7 u + 141 u^2): 0.5-1 m/s.
#   * guidance.law: alos (Fossen 2023; Fossen & Aguiar 2024), not the paper's LOS: the paper's law steers
#     at the waypoint from wherever the vehicle is, so any steady angle delta between the ground course
#     and the bearing (a current: the MPC, chasing a point that moves with it and flying at its thrusters'
#     limits, drifts with the flow, its observer's force estimate notwithstanding) bends the leg into a
#     pursuit curve r sin(tan(delta) ln(l / r)), a cross-track offset that grows with the leg length l
#     (l tan(delta) / e at its peak: 6.4 m on a 40 m leg in a 0.3 m/s cross current, delta 25 deg,
#     docs/vehicles.md). ALOS steers at the line and estimates that angle:
#       - lookahead Delta_h = Delta_v = 3 m = 3 rho_c (6.6 L): the guidance loop's time constant Delta / U
#         at least three times the MPC's, the loop it commands through; the MPC closes on a point rho_c
#         ahead within its horizon T = N Ts = 1 s (which is why it cruises near rho_c / T), so
#         Delta / U >= 3 T gives Delta >= 3 U T = 3 rho_c;
#       - gamma_h = gamma_v = kappa / Delta^2 = 0.11 rad/(m s), kappa = 1: the small-error integral gain of
#         ILOS at that lookahead, as in the Naminow-D's presets (damping of the linearised cross-track and
#         estimate loop sqrt(U / gamma) / (2 Delta) = 0.43 at U = 0.75 m/s: the estimate rises within a leg);
#       - max_estimate 42 deg = asin(0.5 / 0.75): the crab angle of the box's largest current (0.5 m/s)
#         across a leg flown at the ROV's median cruise (0.75 m/s), which the projection must not cut.
#   * guidance.pitch_reference: level, the reference's pitch 0 on every leg, not the leg's theta_p (eq. (13)):
#     the Heavy climbs by its four vertical thrusters, as an ROV does, and holds its pitch with them (1.3 N m/rad
#     of restoring, below). The paper's theta_p steps at each waypoint by the change of climb (up to 60 deg
#     between the random missions' +-30 deg legs) while the yaw steps by the turn: the MPC answers both at
#     once with its thrusters at their limits, and the coupled roll kicks past 12.5 deg with the odometry
#     0.2 s late (docs/vehicles.md). The LOS point, and so the path, is the same.
#   * guidance.random_mission: the paper's envelope (robustness.yaml's random missions, for the Naminow-D's
#     36-47 m legs) scaled by 0.3, the ratio of this mission's legs (10.4-15 m) to the paper mission's: a
#     box of 24 x 24 m down to 6 m and legs >= 6 m; turns and climbs, angles, as they were. Uniform draws
#     scale with the box, so each seed draws the paper box's mission shrunk by 0.3 (the same turns), 36-72 m
#     long: flown in 50-100 s at 0.75 m/s, within t_max in the box's currents, where the paper box's
#     121-240 m missions outlast 300 s at an ROV's speed.
#   * mpc.q by Bryson's rule, q_i = 1 / e_max,i^2 for the largest error allowed on each output: rho_c
#     (1 m) on x y z, the error the LOS point always carries; 5 deg on roll and pitch (0.0873 rad: the
#     Heavy's 1 cm of r_b - r_g gives 1.3 N m/rad of restoring, so the MPC, not the hull, holds them
#     level); 10 deg on yaw (0.1745 rad).
#   * mpc.r by Bryson's rule on the inputs, r_i = 1 / dnu_max,i^2, dnu_max,i = Ts a_max,i the largest
#     velocity increment a sample can make on axis i: a_max,i = tau_max,i / M_ii, tau_max,i the
#     thrusters' reach on that axis (the smaller of its two directions: 127.59 N X, 127.59 N Y,
#     160.84 N Z (down; 200.04 N up), 50.18 N m K, 32.50 N m M, 34.07 N m N) and M_ii of M = M_RB + M_A
#     (19.86, 20.62, 32.18 kg, 0.449, 0.365, 0.592 kg m^2): dnu_max = 0.642, 0.619, 0.500 m/s and
#     11.2, 8.90, 5.75 rad/s.
#   * mpc.d_bar: the displacement a 0.1 m/s unmodelled drift adds over the 1 s horizon, 0.1 m, on
#     x y z; 1 deg (0.0175 rad) on the angles.
#   * input_bound: the thrusters' reach per axis (the larger of its two directions), the 6-D box
#     around their limits. The MPC in thruster space does not use it; the PID clips its tau to it
#     before the plant allocates it to the thrusters, and the plots draw it.
#   * waves: the paper's wave force scaled by the mass ratio 13.5 kg / 198 kg = 0.068 (gain, bias
#     limit and bias rate), so that it accelerates the ROV as the paper's accelerates the Naminow-D.
#   * controller.observer.bandwidth_radps: 2.5 rad/s on every axis, from the odometry's latency: the
#     estimate, fed back through the MPC's feedforward, closes a loop around the measurement's delay tau
#     (0.2 s at the ROV box's 2 samples), and omega tau <= 0.5 rad keeps the phase that delay adds at
#     the observer's bandwidth within 30 deg. The Naminow-D presets' 1 / Ts = 10 rad/s gives 115 deg
#     there: with a plant 30 % less damped and 25 % heavier in added mass than the model, the ROV's pitch
#     (1.3 N m/rad of restoring) then limit-cycles at +-40 deg, 2 samples late (docs/vehicles.md).
#   * controller.pid: the paper preset's gains, not designed for this vehicle: the MPC is this preset's
#     controller (the PID's tau, allocated as B^+ tau clipped, is beyond the thrusters in most samples).
#     Flown level, its heave integral also sees the LOS point's climb (rho_c tan gamma_d) on a climbing leg
#     as a constant error, which it integrates up to its clamp (docs/vehicles.md).
# The rest is paper.yaml.
/**:
  ros__parameters:
    vehicle_file: bluerov2_heavy       # auv_msgs_py config/vehicles/bluerov2_heavy.yaml
    sample_time_s: 0.1                 # not in the paper; the authors' code
    input_bound: [127.59, 127.59, 200.04, 50.181, 32.498, 34.067]   # the thrusters' reach (N, N m)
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
      gain: 0.102                      # 1.5 x 0.068
      noise_std: 0.15
      bias_limit_n: 6.8                # 100 N x 0.068
      bias_rate_std_n_per_sqrt_s: 0.204   # 3.0 x 0.068
    guidance:
      mission_file: missions/bluerov2.yaml    # a mission auv_guidance ships (or an absolute path)
      mission_seed: 0                  # 0: the mission file; n > 0: the random mission of seed n
      progress_file: ''                # for a respawned guidance (`auv-sil run --processes` names one)
      random_mission:                  # not in the paper: missions for robustness campaigns
        waypoints: 4
        box_min_m: [0.0, 0.0, -6.0]    # ENU map: the paper's envelope x 0.3 (header)
        box_max_m: [24.0, 24.0, -0.6]
        min_leg_m: 6.0                 # the paper's 20 m x 0.3; this mission's legs are 10.4-15 m
        max_turn_deg: 100.0            # this mission's turns are 90 deg
        max_climb_deg: 30.0
      circle_of_acceptance_m: 1.0      # rho_c, about 2 L (header)
      sphere_of_acceptance_m: 1.0      # rho_s, about 2 L
      max_pitch_reference_deg: 60.0    # not in the paper: bounds theta_p on steep legs
      law: alos                        # current-aware (header); los: the paper's
      pitch_reference: level           # flown level, climbing by heave (header); leg: the paper's theta_p
      lookahead_horizontal_m: 3.0      # ilos, alos: Delta_h = 3 rho_c (header)
      lookahead_vertical_m: 3.0        # ilos, alos: Delta_v = 3 rho_c
      ilos:
        kappa: 1.0                     # integral gain
      alos:
        gamma_horizontal_radpms: 0.11  # kappa / Delta_h^2: the small-error integral gain of ilos
        gamma_vertical_radpms: 0.11    # kappa / Delta_v^2
        max_estimate_deg: 42.0         # projection bound on the crab-angle estimates: asin(0.5 / 0.75)
    controller:
      type: mpc                        # mpc: the paper's minimax MPC; pid: the baseline autopilot
      pid:                             # not in the paper: the baseline (auv_mpc/core/pid.py says how it was tuned)
        natural_frequency_radps: [3.2, 1.5, 1.5, 1.5, 1.5, 1.5]
        damping_ratio: [1.0, 0.9, 0.9, 0.9, 0.9, 0.9]
        integral_time_s: [0.0, 10.0, 10.0, 10.0, 10.0, 10.0]
      observer:                        # not in the paper: a disturbance observer (auv_mpc/core/observer.py), MPC or PID
        enabled: false
        bandwidth_radps: [2.5, 2.5, 2.5, 2.5, 2.5, 2.5]   # omega tau_max = 0.5 rad at 0.2 s late (header)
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
      q: [1.0, 1.0, 1.0, 131.3, 131.3, 32.83]     # Bryson: 1 / (1 m, 1 m, 1 m, 5 deg, 5 deg, 10 deg)^2
      r: [2.423, 2.612, 4.003, 0.008006, 0.01261, 0.03020]   # Bryson: 1 / dnu_max^2 (header)
      d_bar: [0.1, 0.1, 0.1, 0.0175, 0.0175, 0.0175]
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
      t_max_s: 300.0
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
