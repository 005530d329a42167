# frames_kin frame tree: every frame but the root names its parent.
#
# Per frame:
#   name:        the frame id (as in ROS header.frame_id)
#   parent:      its parent frame
#   translation: [x, y, z] m, the frame's origin in parent coordinates (default 0)
#   rotation:    orientation of the frame in its parent (rotates frame coordinates into the
#                parent), exactly one of
#                  quaternion: [w, x, y, z]            (within 1e-3 of unit norm)
#                  euler_deg: [a1, a2, a3]              degrees, with
#                  sequence: ZYX                        any of the 12 axis sequences
#                  extrinsic: false                     false = Euler (moving axes), true = fixed angles
#   angular_velocity: [p, q, r] rad/s of the frame relative to its parent, in frame
#                coordinates; with it (or velocity) the edge turns/moves with time.
#   velocity:    [vx, vy, vz] m/s of the origin, seen from and in the parent.
#   dynamic:     true for the edge attitude_node writes (frd in ned, from the integrator).
#   doc:         free text.
# The tree has exactly one root (here ned; eci with the Earth frames below). A parent that is
# not defined as a frame would start a second tree: it is refused unless listed under
#   roots: [ned, other_root]
frames:
  - name: frd
    parent: ned
    dynamic: true
    doc: body Front-Right-Down; attitude_node writes q_frd_ned here for every accepted sample
  - name: flu
    parent: frd
    rotation: {quaternion: [0.0, 1.0, 0.0, 0.0]}
    doc: body Front-Left-Up (ROS REP-103 base_link axes); 180 deg about x from frd
  - name: enu
    parent: ned
    rotation: {quaternion: [0.0, 0.7071067811865476, 0.7071067811865476, 0.0]}
    doc: world East-North-Up (ROS REP-103); 180 deg about (x + y)/sqrt(2) from ned
  - name: base_link
    parent: flu
    doc: >-
      the robot body frame of REP-105 (FLU axes), the frame_id many drivers stamp IMU
      messages with; the same axes as flu. On a robot stack TF may define it too (same edge).
  - name: imu_link
    parent: frd
    translation: [0.0, 0.0, 0.0]
    rotation: {quaternion: [0.0, 1.0, 0.0, 0.0]}
    doc: >-
      the IMU's own axes (header.frame_id of its messages). Default: mounted at the body
      origin with FLU axes, as REP-145 drivers publish; change for your mounting.
  - name: imu_frd
    parent: frd
    doc: an IMU that publishes in FRD axes (PX4-style), aligned with the body
# Optional Earth frames (ecef, eci): uncomment to express vectors in ECEF/ECI.
# earth:
#   latitude_deg: 52.5
#   longitude_deg: 13.4
#   altitude_m: 34.0
#   world_frame: ned     # the local-level frame whose origin sits at that point
#   eci: true            # add eci with ecef turning at 7.2921150e-5 rad/s about z
