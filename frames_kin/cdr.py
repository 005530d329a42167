# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The package's one message codec: CDR bytes read and written without message classes, for
attitude_node (serialized in and out over rclpy) and the bag tools (rosbag2 stores CDR) alike.

A fixed-layout message is a header (stamp, frame id) and then only float64 fields, so ``struct``
reads and writes it in a microsecond where a message class costs tens. Layout (XCDR1 little
endian, as rmw_fastrtps and rosbags write it): a 4-byte encapsulation header ``00 01 00 00``;
``int32 sec, uint32 nanosec``; ``uint32 length`` and the frame id with its NUL; padding to 8
bytes (counted from after the encapsulation header); then the doubles. Padding bytes are not
read (Fast CDR leaves them uninitialised).
"""
import struct

__all__ = ['IMU_DOUBLES', 'MAG_DOUBLES', 'ImuView', 'StampedEncoder', 'TfEncoder', 'data_offset', 'decode_imu',
           'decode_stamped', 'decode_tf', 'encode_tf', 'header_block', 'imu_in_frame', 'imu_with_orientation']

#: Doubles of sensor_msgs/Imu after the header: orientation (4, x y z w), its covariance (9),
#: angular_velocity (3), its covariance (9), linear_acceleration (3), its covariance (9).
IMU_DOUBLES = 37
#: Doubles of sensor_msgs/MagneticField after the header: magnetic_field (3), its covariance (9).
MAG_DOUBLES = 12
_HEAD = struct.Struct('<iII')        # sec, nanosec, frame id length (with its NUL)
_ENCAPSULATION = b'\x00\x01\x00\x00'


def _string(s):
    b = s.encode('utf-8') + b'\x00'
    return struct.pack('<I', len(b)) + b


def header_block(frame_id):
    """The bytes of a header after its stamp: the frame id, padded so that the doubles after
    it start 8-aligned (alignment counts from after the encapsulation header)."""
    s = _string(frame_id)
    return s + b'\x00' * ((-(8 + len(s))) % 8)


def data_offset(n):
    """Byte offset of the first double after a header whose frame id is ``n`` bytes with its NUL."""
    return 4 + ((12 + n + 7) // 8) * 8


class ImuView:
    """The fields of one serialized Imu the node needs (no copy of the doubles)."""

    __slots__ = ('raw', 'stamp_ns', 'frame_id', 'offset')

    def __init__(self, raw, stamp_ns, frame_id, offset):
        """``offset``: byte offset of the first double in ``raw``."""
        self.raw, self.stamp_ns, self.frame_id, self.offset = raw, stamp_ns, frame_id, offset

    def doubles(self, first, count):
        """``count`` doubles from double index ``first`` (0 = orientation.x)."""
        return struct.unpack_from(f'<{count}d', self.raw, self.offset + 8 * first)


_IMU_FIELDS = struct.Struct('<3d9d3d')   # angular_velocity, its covariance, linear_acceleration


def _header(raw, n_doubles):
    # (stamp ns, frame id, offset of the doubles) of a header + n doubles message, or None
    if len(raw) < 16 or raw[0] != 0 or raw[1] != 1:
        return None
    sec, nsec, n = _HEAD.unpack_from(raw, 4)
    off = data_offset(n)
    if n < 1 or off + 8 * n_doubles != len(raw):
        return None
    return sec * 1_000_000_000 + nsec, raw[16:16 + n - 1].decode('utf-8', 'replace'), off


def decode_imu(raw):
    """``(view, (wx, wy, wz), cov0, (ax, ay, az))`` of serialized Imu bytes, or None when the
    bytes are not little-endian CDR of that type (the caller then uses rclpy's deserializer)."""
    h = _header(raw, IMU_DOUBLES)
    if h is None:
        return None
    f = _IMU_FIELDS.unpack_from(raw, h[2] + 8 * 13)
    view = ImuView(raw, *h)
    return view, (f[0], f[1], f[2]), f[3], (f[12], f[13], f[14])


class StampedEncoder:
    """Serializes ``header + k doubles`` messages (PoseStamped: 7, Vector3Stamped: 3, Imu: 37)
    for one frame id; the header bytes after the stamp are built once."""

    __slots__ = ('frame_id', '_tail', '_fmt')

    def __init__(self, frame_id, n_doubles):
        """``frame_id`` of every message; ``n_doubles`` after the header."""
        self.frame_id = frame_id
        self._tail = header_block(frame_id)
        self._fmt = struct.Struct(f'<4siI{len(self._tail)}s{n_doubles}d')

    def encode(self, stamp_ns, values):
        """The message bytes for a stamp (int ns) and the doubles."""
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        return self._fmt.pack(_ENCAPSULATION, sec, nsec, self._tail, *values)


class TfEncoder:
    """Serializes a ``tf2_msgs/TFMessage`` of one transform, ``child`` in ``parent``: the
    sequence length, the header, both frame ids and the padding are built once; a message is
    then the stamp and 7 doubles (translation x y z, rotation x y z w)."""

    __slots__ = ('_mid', '_fmt')

    def __init__(self, parent, child):
        """The two frame ids of every message."""
        mid = _string(parent)                  # offsets from the data start: 12 on
        mid += b'\x00' * ((-(12 + len(mid))) % 4) + _string(child)
        mid += b'\x00' * ((-(12 + len(mid))) % 8)
        self._mid = mid
        self._fmt = struct.Struct(f'<4sIiI{len(mid)}s7d')

    def encode(self, stamp_ns, p, q_wxyz):
        """The message bytes for a stamp (int ns), a translation and a (w, x, y, z) rotation."""
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        return self._fmt.pack(_ENCAPSULATION, 1, sec, nsec, self._mid, p[0], p[1], p[2],
                              q_wxyz[1], q_wxyz[2], q_wxyz[3], q_wxyz[0])


def encode_tf(transforms):
    """A ``tf2_msgs/TFMessage`` of any number of (stamp ns, parent, child, (x, y, z) m,
    (w, x, y, z)) transforms (``TfEncoder`` is this for one, with its layout built once)."""
    out = bytearray(_ENCAPSULATION)

    def align(k):
        out.extend(b'\x00' * ((-(len(out) - 4)) % k))
    out += struct.pack('<I', len(transforms))
    for stamp, parent, child, p, q in transforms:
        align(4)
        out += struct.pack('<iI', *divmod(int(stamp), 1_000_000_000))
        out += _string(parent)
        align(4)
        out += _string(child)
        align(8)
        out += struct.pack('<7d', p[0], p[1], p[2], q[1], q[2], q[3], q[0])
    return bytes(out)


def decode_tf(raw):
    """The (stamp ns, parent, child, (x, y, z) m, (w, x, y, z)) transforms of a serialized
    ``tf2_msgs/TFMessage`` (``encode_tf``'s inverse), or None when the bytes are not one."""
    try:
        if raw[0] != 0 or raw[1] != 1:
            return None
        (n,), off, out = struct.unpack_from('<I', raw, 4), 8, []
        for _ in range(n):
            off += (-(off - 4)) % 4
            sec, nsec, k = _HEAD.unpack_from(raw, off)
            parent = raw[off + 12:off + 12 + k - 1].decode('utf-8', 'replace')
            off += 12 + k
            off += (-(off - 4)) % 4
            (k,) = struct.unpack_from('<I', raw, off)
            child = raw[off + 4:off + 4 + k - 1].decode('utf-8', 'replace')
            off += 4 + k
            off += (-(off - 4)) % 8
            x, y, z, qx, qy, qz, qw = struct.unpack_from('<7d', raw, off)
            off += 56
            out.append((sec * 1_000_000_000 + nsec, parent, child, (x, y, z), (qw, qx, qy, qz)))
        return out if off == len(raw) else None
    except (struct.error, IndexError):
        return None


def imu_with_orientation(view, q_xyzw, cov9):
    """The input Imu's bytes with its orientation and orientation covariance replaced."""
    out = bytearray(view.raw)
    struct.pack_into('<13d', out, view.offset, *q_xyzw, *cov9)
    return bytes(out)


def imu_in_frame(view, encoder, q_xyzw, cov9):
    """The input Imu's values with its orientation and covariance replaced, under the frame id
    of ``encoder`` (a ``StampedEncoder`` of 37 doubles): the frame ``imu_frame`` names."""
    d = list(view.doubles(0, IMU_DOUBLES))
    d[0:4] = q_xyzw
    d[4:13] = cov9
    return encoder.encode(view.stamp_ns, d)


def decode_stamped(raw, n_doubles):
    """``(stamp_ns, frame_id, doubles)`` of a ``header + n doubles`` message (PoseStamped 7,
    TwistStamped 6, Vector3Stamped 3, MagneticField 12), or None when the bytes are not that layout."""
    h = _header(raw, n_doubles)
    if h is None:
        return None
    return h[0], h[1], struct.unpack_from(f'<{n_doubles}d', raw, h[2])
