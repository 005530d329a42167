# attitude_node parameters; frames-kin-replay reads this same file.
# Units: SI and radians, degrees only where the name ends in _deg.
# "/**" applies to the node under any namespace or name (rcl's wildcard); a section
# "/robot1/attitude_node:" would apply to that node only. Integers are fine where a float is meant.
/**:
  ros__parameters:
    # Propagation method: magnus6 (default, 6th-order, coning-aware), magnus4, exp (exact for
    # a rate held constant over dt), rk4, euler, dcm, euler_angles (the deck's trade-offs).
    integrator: magnus6
    # What a gyro sample is: instantaneous (the rate at its stamp) or average (the mean rate
    # since the previous sample: delta-angle IMUs such as ADIS, VectorNav, Xsens).
    rate_model: instantaneous
    gyro_time_offset: 0.0                     # s added to every stamp; < 0 when samples lag (see replay --estimate-time-offset)
    # Initial attitude: auto (initial_quaternion if set, else initial_euler_deg), euler,
    # quaternion or accelerometer (roll/pitch levelled over leveling_duration, yaw from
    # initial_euler_deg). A source that would ignore a value set here is refused.
    initial_attitude_source: auto
    initial_euler_deg: [0.0, 0.0, 0.0]        # [roll, pitch, yaw] deg, frd in ned, 3-2-1
    initial_quaternion: [1.0, 0.0, 0.0, 0.0]  # [w, x, y, z] q_frd_ned
    leveling_duration: 0.5                    # s
    gyro_bias: [0.0, 0.0, 0.0]                # rad/s in frd, subtracted from every rate
    bias_estimation_duration: 0.0             # s at rest to average the bias (not with gyro_bias); 0 = off
    stationarity_max_std: 0.02                # rad/s per axis; more over the rest period = moving start
    moving_start: retry                       # retry the rest period, or raise (tools exit 2)
    earth_rate: false                         # integrate w_frd_ned = w_frd_i - R_frd_ned w_ned_i
    latitude_deg: 0.0                         # deg, for earth_rate
    constant_dt: 0.0                          # s per sample; 0 = dt from header stamps
    max_dt: 0.5                               # s; a longer gap is not integrated across (restart)
    time_jump_threshold: 1.0                  # s backwards (bag loop) -> reset to the initial attitude
    max_rate: 35.0                            # rad/s; any axis beyond = saturated, rejected
    dcm_orthonormalize_every: 10              # steps between Gram-Schmidt for integrator dcm
    world_frame: ned                          # frame id of attitude/pose (read-only)
    body_frame: frd                           # frame id of attitude/euler (read-only)
    frames_file: ''                           # frames YAML; '' = the installed config/frames.yaml (read-only)
    history_s: 10.0                           # s of attitude history for stamped lookups (read-only)
    imu_frame: ''                             # assume this frame for IMU rates; '' = header.frame_id
    imu_data_world_frame: enu                 # imu/data orientation is the IMU frame in this frame (REP-145)
    publish_enu: true                         # also publish attitude/pose_enu (flu in enu)
    orientation_stddev: 0.01                  # rad, 1-sigma in the published orientation covariances
    diagnostics_period: 1.0                   # s of wall time between /diagnostics messages (read-only)
    no_data_timeout: 1.0                      # s without samples before diagnostics WARN
