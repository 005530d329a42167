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
    # since the previous sample: delta-angle IMUs such as ADIS, VectorNav, Xsens); auto =
    # instantaneous with correction none, average with correction on (docs/aiding.md).
    rate_model: auto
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
    moving_start: retry                       # retry the rest period, or raise (tools exit 2); read-only
    earth_rate: false                         # integrate w_frd_ned = w_frd_i - R_frd_ned w_ned_i
    latitude_deg: 0.0                         # deg, for earth_rate
    constant_dt: 0.0                          # s per sample; 0 = dt from header stamps
    max_dt: 0.5                               # s; a longer gap is not integrated across (restart)
    time_jump_threshold: 1.0                  # s backwards (bag loop) -> reset to the initial attitude
    max_rate: 35.0                            # rad/s; any axis beyond = saturated, rejected
    dcm_orthonormalize_every: 10              # steps between Gram-Schmidt for integrator dcm
    # Aiding (docs/aiding.md): none = pure propagation (the default), gravity = roll/pitch from
    # the specific force and an online gyro bias, gravity_mag = also heading from imu/mag.
    # With correction on and no initial attitude set here, the data gives it (levelled,
    # north from the magnetometer). Defaults serve every recording; rates in rad/s.
    correction: none                          # aiding: none | gravity | gravity_mag (none = pure propagation); read-only
    magnetic_declination_deg: 0.0             # deg, magnetic north east of true north
    accel_time_constant: 3.0                  # s, inclination correction (gravity)
    mag_time_constant: 9.0                    # s, heading correction (gravity_mag)
    accel_rejection_deg: 0.0                  # deg off the estimate that starts an acceleration excursion (held back, dropped when lasting); 0 = off
    accel_rejection_time: 2.0                 # s an excursion may last before it is dropped
    accel_release_velocity: 0.2               # m/s: an excursion back within it is used after all
    online_bias: true                         # estimate the gyro bias at rest and in motion (with correction)
    bias_sigma_init: 0.008726646259971648     # rad/s, prior 1-sigma of the bias
    bias_forgetting_time: 100.0               # s for the bias to be allowed to drift by 0.1 deg/s
    bias_clip: 0.03490658503988659            # rad/s, the largest bias and innovation taken
    bias_sigma_motion: 0.0008726646259971648  # rad/s (0.05 deg/s), steady-state 1-sigma of the bias in motion (docs/aiding.md)
    bias_vertical_factor: 0.0001              # weight of the vertical bias axis in motion
    bias_sigma_rest: 0.0005235987755982988    # rad/s, steady-state 1-sigma of the bias at rest
    rest_time_constant: 0.5                   # s, low-pass of the rest detector
    rest_gyro_threshold: 0.03490658503988659  # rad/s from the low-passed rate for rest
    rest_accel_threshold: 0.5                 # m/s^2 from the low-passed specific force for rest
    rest_min_duration: 1.5                    # s steady before rest counts
    mag_rejection: true                       # reject magnetic disturbances (field norm and dip)
    mag_norm_threshold: 0.1                   # relative field-norm deviation that is a disturbance
    mag_dip_threshold_deg: 10.0               # deg of dip deviation that is a disturbance
    mag_max_rejection_time: 60.0              # s of rejection before correcting slowly again
    mag_new_min_rate: 0.3490658503988659     # rad/s of turning over which a steady new field becomes the reference (0: also without turning, for slow vehicles)
    mag_max_age: 0.5                          # s: a magnetometer sample older than the IMU sample is dropped
    accel_stddev_floor_deg: 0.5               # deg, the inclination 1-sigma the specific force supports at best (covariance)
    mag_stddev_floor_deg: 2.0                 # deg, the heading 1-sigma the magnetometer supports at best (covariance)
    # TF (read-only): the robot's frames in from /tf_static and /tf; the attitude out on /tf
    tf_listen: false                          # take /tf_static and /tf into the frame tree (tf2 rules)
    publish_tf: false                         # publish tf_child_frame in tf_parent_frame on /tf per published sample
    tf_parent_frame: enu                      # e.g. odom: a frame of the frames file, or of TF with tf_listen
    tf_child_frame: flu                       # e.g. base_link (FLU of the body in the frames file)
    publish_tf_static: false                  # the frames file's static edges once on /tf_static (transient local)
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
    output_decimation: 1                      # publish every N-th accepted sample (every one is integrated)
