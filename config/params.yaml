# attitude_node parameters; frames-kin-replay reads this same file. Generated from
# frames_kin/core/config/schema.py: edit there, then run `python -m frames_kin.core.config.render --write`.
# A comment gives the doc [unit; range, inclusive, or choices; read-only]. Units: SI and
# radians, degrees only where the name ends in _deg; integers are fine where a float is meant.
# "/**" applies to the node under any namespace or name (rcl's wildcard); a section
# "/robot1/attitude_node:" would apply to that node only. The table: docs/parameters.md.
/**:
  ros__parameters:
    # Propagation. The methods and their accuracy: docs/accuracy.md.
    # attitude propagation method: magnus6 and magnus4 are coning-aware (6th and 4th order), exp is
    # exact for a rate held over dt [magnus6 | magnus4 | exp | rk4 | euler | dcm | euler_angles]
    integrator: magnus6
    # what a gyro sample is: the rate at its stamp (instantaneous) or the mean since the previous
    # sample (average: delta-angle IMUs such as ADIS, VectorNav, Xsens); auto = instantaneous with
    # correction none, average with correction on (docs/aiding.md) [auto | instantaneous | average]
    rate_model: auto
    # added to every gyro stamp (< 0 when samples lag); frames-kin-replay --estimate-time-offset
    # measures it [s; -1 to 1]
    gyro_time_offset: 0.0
    # auto (initial_quaternion if set, else initial_euler_deg), euler, quaternion, or accelerometer
    # (roll/pitch levelled, yaw from initial_euler_deg); a source that would ignore a value set is
    # refused [auto | euler | quaternion | accelerometer]
    initial_attitude_source: auto
    initial_euler_deg: [0.0, 0.0, 0.0]        # [roll, pitch, yaw] of frd in ned, 3-2-1 [deg]
    initial_quaternion: [1.0, 0.0, 0.0, 0.0]  # [w, x, y, z] q_frd_ned
    leveling_duration: 0.5                    # accelerometer averaging for levelling (source accelerometer) [s; 0 to 60]
    gyro_bias: [0.0, 0.0, 0.0]                # [x, y, z] in frd, subtracted from every rate [rad/s]
    bias_estimation_duration: 0.0             # rest at start to average the gyro bias (not with gyro_bias); 0 = off [s; 0 to 600]
    stationarity_max_std: 0.02                # largest gyro std per axis over the rest period; more = moving start [rad/s; 1e-6 to 10]
    # when the rest period was not at rest: retry it, or raise (the tools exit 2) [retry | raise;
    # read-only]
    moving_start: retry
    earth_rate: false                         # subtract the Earth rate: integrate w_frd_ned = w_frd_i - R_frd_ned w_ned_i
    latitude_deg: 0.0                         # geodetic latitude for earth_rate [deg; -90 to 90]
    constant_dt: 0.0                          # step per sample; 0 = dt from the header stamps [s; 0 to 10]
    max_dt: 0.5                               # a longer gap is not integrated across (integration restarts) [s; 1e-6 to 3600]
    # a jump back beyond it (bag loop, driver restart) resets to the initial attitude [s; 1e-6 to
    # 1e6]
    time_jump_threshold: 1.0
    max_rate: 35.0                            # a sample beyond it on any axis is rejected as saturated [rad/s; 0.001 to 10000]
    dcm_orthonormalize_every: 10              # steps between Gram-Schmidt for integrator dcm [steps; 1 to 100000]

    # Aiding. With correction on and no initial attitude set, the data gives it (levelled, north
    # from the magnetometer); the defaults serve every recording (docs/aiding.md).
    # aiding: none (pure propagation), gravity (roll/pitch and an online gyro bias), gravity_mag
    # (also heading from imu/mag) [none | gravity | gravity_mag; read-only]
    correction: none
    magnetic_declination_deg: 0.0             # magnetic north east of true north [deg; -180 to 180]
    accel_time_constant: 3.0                  # of the inclination correction (gravity) [s; 0.001 to 10000]
    mag_time_constant: 9.0                    # of the heading correction (gravity_mag) [s; 0.001 to 10000]
    # of the vertical gyro bias learned from the heading corrections (gravity_mag, online_bias): the
    # heading loop's integral term; 0 = off [s; 0 to 100000]
    mag_bias_time_constant: 9.0
    # off the estimate that starts an acceleration excursion (held back, dropped when lasting); 0 =
    # off [deg; 0 to 89]
    accel_rejection_deg: 0.0
    accel_rejection_time: 2.0                 # an excursion may last before it is dropped [s; 0 to 600]
    accel_release_velocity: 0.2               # an excursion back within it is used after all [m/s; 0 to 100]
    online_bias: true                         # estimate the gyro bias at rest and in motion (with correction)
    bias_sigma_init: 0.008726646259971648     # prior 1-sigma of the bias [rad/s; 1e-9 to 1]
    bias_forgetting_time: 100.0               # for the bias to be allowed to drift by 0.1 deg/s [s; 0.001 to 1e6]
    bias_clip: 0.03490658503988659            # the largest bias and innovation taken [rad/s; 0 to 1]
    bias_sigma_motion: 0.0008726646259971648  # steady-state 1-sigma of the bias in motion (half VQF's: docs/aiding.md) [rad/s; 1e-9 to 1]
    bias_vertical_factor: 0.0001              # weight of the vertical bias axis in motion [0 to 1]
    bias_sigma_rest: 0.0005235987755982988    # steady-state 1-sigma of the bias at rest [rad/s; 1e-9 to 1]
    rest_time_constant: 0.5                   # low-pass of the rest detector [s; 0.001 to 100]
    rest_gyro_threshold: 0.03490658503988659  # largest distance from the low-passed rate at rest [rad/s; 0 to 10]
    rest_accel_threshold: 0.5                 # largest distance from the low-passed specific force at rest [m/s^2; 0 to 100]
    rest_min_duration: 1.5                    # steady before rest counts [s; 0 to 600]
    mag_rejection: true                       # reject magnetic disturbances (field norm and dip)
    mag_norm_threshold: 0.1                   # relative field-norm deviation that is a disturbance [0 to 10]
    mag_dip_threshold_deg: 10.0               # dip deviation that is a disturbance [deg; 0 to 180]
    mag_max_rejection_time: 60.0              # of rejection before correcting slowly again [s; 0 to 100000]
    # turning over which a steady new field replaces the reference, and a first one learned without
    # turns is confirmed (the first is learned at any rate) [rad/s; 0 to 10]
    mag_new_min_rate: 0.3490658503988659
    # a magnetometer sample older than the IMU sample is dropped; a late one is applied at its
    # stamp; the output waits this long at the start for a first field [s; 0.001 to 60]
    mag_max_age: 0.5
    accel_stddev_floor_deg: 0.5               # the inclination 1-sigma the specific force supports at best (covariance) [deg; 0 to 90]
    mag_stddev_floor_deg: 2.0                 # the heading 1-sigma the magnetometer supports at best (covariance) [deg; 0 to 180]

    # TF. The robot's frames in from /tf_static and /tf, the attitude out on /tf.
    tf_listen: false                          # take /tf_static and /tf into the frame tree (tf2 rules) [read-only]
    publish_tf: false                         # publish tf_child_frame in tf_parent_frame on /tf per published sample [read-only]
    # parent frame of the /tf transform (e.g. odom: of the frames file, or of TF with tf_listen)
    # [read-only]
    tf_parent_frame: enu
    tf_child_frame: flu                       # child frame of the /tf transform (e.g. base_link) [read-only]
    # publish the frames file's static edges once on /tf_static (transient local), less those
    # another node publishes [read-only]
    publish_tf_static: false
    # with tf_listen, a TF edge for a frame of the frames file replaces the file's edge (the URDF is
    # the truth); false: the file wins and such edges are refused [read-only]
    tf_overrides_file: true
    # with tf_listen, how long (IMU stamps) samples of a frame not yet joined to body_frame count as
    # frame_waiting before they count as unknown_frame [s; 0 to 3600; read-only]
    tf_frame_wait: 5.0
    # with tf_listen: /tf of tf_child_frame held this long at start, and after the last edge another
    # node published for it (wall time) [s; 0 to 3600; read-only]
    tf_yield_timeout: 5.0

    # Frames, topics and diagnostics. The topics and their frame ids: docs/node.md.
    world_frame: ned                          # frame id of attitude/pose (the integrator world) [read-only]
    body_frame: frd                           # frame id of the body (the dynamic edge written) [read-only]
    frames_file: ''                           # frames YAML; '' = the installed config/frames.yaml [read-only]
    history_s: 10.0                           # of attitude history kept for stamped lookups [s; 0.01 to 3600; read-only]
    # frame assumed for the IMU messages (and for imu/mag unless mag_frame is set); '' =
    # header.frame_id
    imu_frame: ''
    # frame assumed for the imu/mag messages; '' = imu_frame (one chip), or header.frame_id when
    # that is empty too
    mag_frame: ''
    # hard-iron offset h of m_cal = S (m - h), taken off every imu/mag field before the aiding, in
    # the messages' own frame (before their mounting); frames-kin-calibrate-mag fits it [T]
    mag_hard_iron: [0.0, 0.0, 0.0]
    # soft-iron matrix S of m_cal = S (m - h), row-major, in the messages' own frame; identity =
    # none; frames-kin-calibrate-mag fits it (symmetric); its determinant must be > 0
    mag_soft_iron: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    imu_data_world_frame: enu                 # world frame of the imu/data orientation (REP-145)
    publish_enu: true                         # also publish attitude/pose_enu (flu in enu)
    orientation_stddev: 0.01                  # 1-sigma put into the orientation covariances (correction none) [rad; 0 to 10]
    diagnostics_period: 1.0                   # between /diagnostics messages (wall time) [s; 0.05 to 60; read-only]
    # diagnostic_updater's name for diagnostics_period (set one of them) [s; 0.05 to 60; read-only]
    diagnostic_updater.period: 1.0
    # IMU rate the frequency status checks (diagnostic_updater FrequencyStatus); 0 = no target, only
    # the actual rate [Hz; 0 to 100000]
    expected_rate: 0.0
    rate_tolerance: 0.1                       # relative tolerance around expected_rate (FrequencyStatus tolerance) [0 to 1]
    # attitude_lifecycle_node: configure and activate at start (nav2 lifecycle_manager autostart)
    # [read-only]
    autostart: false
    no_data_timeout: 1.0                      # without samples before diagnostics WARN [s; 0.01 to 3600]
    output_decimation: 1                      # publish every N-th accepted sample (every one is integrated) [samples; 1 to 100000]
