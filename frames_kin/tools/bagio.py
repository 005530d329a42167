# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Reading and writing the bags of the tools with rosbags (no ROS install needed).

``sensor_msgs/Imu`` is decoded in bulk when every message has the same CDR layout (one
frame id): the 37 doubles after the header sit at a fixed offset, so one numpy view reads
them all; otherwise each message goes through rosbags' deserializer.
"""
import contextlib
import os
import pathlib
import shutil
import struct
import tempfile

import numpy as np

from .errors import ToolError
from .. import cdr

IMU = 'sensor_msgs/msg/Imu'
POSE = 'geometry_msgs/msg/PoseStamped'
QSTAMPED = 'geometry_msgs/msg/QuaternionStamped'
V3STAMPED = 'geometry_msgs/msg/Vector3Stamped'
TWIST = 'geometry_msgs/msg/TwistStamped'
ACCEL = 'geometry_msgs/msg/AccelStamped'
MAG = 'sensor_msgs/msg/MagneticField'
TF = 'tf2_msgs/msg/TFMessage'


class ImuArrays:
    """Columns of an Imu topic: stamps (ns), rates, accel, covariance flags, frame ids, and the
    bag's record times (ns, the order a node receives the messages in; None when not known)."""

    def __init__(self, stamps, rates, accel, rates_valid, frame_ids, raw_doubles=None, record_ns=None):
        """All arrays row-aligned; ``raw_doubles`` (N, 37) keeps every double for re-writing."""
        self.stamps, self.rates, self.accel = stamps, rates, accel
        self.rates_valid, self.frame_ids, self.raw_doubles = rates_valid, frame_ids, raw_doubles
        self.record_ns = record_ns

    def tail(self, k):
        """A new ImuArrays of the messages from index k on (this one is left as it is)."""
        def cut(a):
            return None if a is None else a[k:]
        return ImuArrays(self.stamps[k:], self.rates[k:], self.accel[k:], self.rates_valid[k:],
                         self.frame_ids[k:], cut(self.raw_doubles), cut(self.record_ns))


def typestore():
    """The ROS 2 Jazzy typestore."""
    from rosbags.typesys import get_typestore, Stores
    return get_typestore(Stores.ROS2_JAZZY)


@contextlib.contextmanager
def open_reader(path):
    """AnyReader on a bag path (rosbag2 sqlite3/MCAP or ROS 1), with errors as ToolError."""
    from rosbags.highlevel import AnyReader
    p = pathlib.Path(path)
    if not p.exists():
        raise ToolError(f'input bag {p} does not exist')
    try:
        reader = AnyReader([p], default_typestore=typestore())
        if p.is_dir() and not reader.is2:
            # rosbags takes any name ending .bag for ROS 1; a folder is a rosbag2 bag
            from rosbags.rosbag2 import Reader
            reader.is2, reader.readers = True, [Reader(p)]
        reader.open()
    except Exception as exc:        # rosbags raises several unrelated types for bad bags
        raise ToolError(f'cannot read bag {p}: {type(exc).__name__}: {exc}') from None
    try:
        yield reader
    finally:
        reader.close()


def connection(reader, topic, types):
    """The connections of ``topic``; ToolError listing the topics that exist, or a type clash."""
    cons = [c for c in reader.connections if c.topic == topic]
    if not cons:
        have = ', '.join(f'{c.topic} ({c.msgtype})' for c in reader.connections) or 'none'
        raise ToolError(f'topic {topic} is not in the bag; topics: {have}')
    bad = [c.msgtype for c in cons if c.msgtype not in types]
    if bad:
        raise ToolError(f'topic {topic} has type {bad[0]}; expected {" or ".join(types)}')
    return cons


def iter_messages(reader, cons, what):
    """The reader's (connection, timestamp, raw) of cons; a corrupt bag as a ToolError naming what."""
    try:
        yield from reader.messages(connections=cons)
    except Exception as exc:
        raise ToolError(f'bag is corrupt or truncated while reading {what}: '
                        f'{type(exc).__name__}: {exc}') from None


class RawTopics(dict):
    """``{topic: (msgtype, messages)}`` in record order, and ``record_ns[topic]``: (N,) int64
    record times."""

    def __init__(self, items, record_ns):
        """The mapping and the record times."""
        super().__init__(items)
        self.record_ns = record_ns


def read_raw(reader, wanted, progress=None):
    """One pass over the bag: a ``RawTopics`` ``{topic: (msgtype, [raw CDR bytes])}`` for
    ``{topic: types}``."""
    cons = []
    for topic, types in wanted.items():
        cons += connection(reader, topic, types)
    out = {t: (next(c.msgtype for c in cons if c.topic == t), []) for t in wanted}
    fast = _read_raw_mcap(reader, out)
    if fast is not None:
        return fast
    k = 0
    times = {t: [] for t in wanted}
    for con, ts, raw in iter_messages(reader, cons, ', '.join(wanted)):
        out[con.topic][1].append(bytes(raw))
        times[con.topic].append(ts)
        k += 1
        if progress is not None:
            progress(k)
    for t, (_, raws) in out.items():
        if not raws:
            raise ToolError(f'topic {t} has no messages')
    return RawTopics(out, {t: np.array(v, dtype=np.int64) for t, v in times.items()})


def _read_raw_mcap(reader, out):
    """The same as read_raw through fastmcap for a one-file rosbag2 MCAP bag, else None. A
    topic whose messages are all as long comes as one (N, L) uint8 array instead of a list."""
    from .fastmcap import McapFormatError, read_topics
    paths = getattr(reader, 'paths', None)
    if not paths or len(paths) != 1:
        return None
    files = sorted(pathlib.Path(paths[0]).glob('*.mcap')) if pathlib.Path(paths[0]).is_dir() else []
    if len(files) != 1:
        return None
    try:
        got = read_topics(files[0], set(out))
    except (McapFormatError, OSError, struct.error, ValueError):
        return None
    res, times = {}, {}
    for t, (msgtype, _) in out.items():
        lt, msgs = got[t]
        if not len(msgs):
            return None
        lt = np.asarray(lt, dtype=np.int64)
        if (np.diff(lt) < 0).any():
            order = np.argsort(lt, kind='stable')
            msgs = msgs[order] if isinstance(msgs, np.ndarray) else [msgs[i] for i in order]
            lt = lt[order]
        res[t], times[t] = (msgtype, msgs), lt
    return RawTopics(res, times)


def read_imu(reader, topic, progress=None, raws=None, record_ns=None):
    """All messages of an Imu topic as ``ImuArrays`` (bulk decode where the layout is fixed);
    ``raws`` and ``record_ns`` from ``read_raw``, else read here."""
    if raws is None:
        got = read_raw(reader, {topic: (IMU,)}, progress)
        raws, record_ns = got[topic][1], got.record_ns[topic]
    fixed = _fixed_layout(raws, 37)
    if fixed is not None:
        stamps, dbl, frame = fixed
        out = ImuArrays(stamps, dbl[:, 13:16].copy(), dbl[:, 25:28].copy(), dbl[:, 16] != -1.0,
                        np.full(len(raws), frame, dtype=object), dbl)
    else:
        out = _read_imu_slow(reader, IMU, _messages(raws))
    out.record_ns = record_ns
    return out


def _read_imu_slow(reader, msgtype, raws):
    n = len(raws)
    stamps = np.empty(n, dtype=np.int64)
    dbl = np.empty((n, 37))
    frames = np.empty(n, dtype=object)
    for k, raw in enumerate(raws):
        try:
            m = reader.deserialize(raw, msgtype)
        except Exception as exc:
            raise ToolError(f'message {k} of the IMU topic cannot be decoded: {exc}') from None
        stamps[k] = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        frames[k] = m.header.frame_id
        o = m.orientation
        dbl[k, :4] = (o.x, o.y, o.z, o.w)
        dbl[k, 4:13] = m.orientation_covariance
        dbl[k, 13:16] = (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z)
        dbl[k, 16:25] = m.angular_velocity_covariance
        dbl[k, 25:28] = (m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z)
        dbl[k, 28:37] = m.linear_acceleration_covariance
    return ImuArrays(stamps, dbl[:, 13:16].copy(), dbl[:, 25:28].copy(), dbl[:, 16] != -1.0, frames, dbl)


def _fixed_layout(raws, n_doubles):
    """(stamps, doubles (N, n_doubles), frame_id) when every message has one CDR layout, else None.
    ``raws``: a list of bytes or an (N, L) uint8 array (fastmcap's block of equal lengths)."""
    if isinstance(raws, np.ndarray):
        buf = raws
    else:
        if len({len(r) for r in raws}) != 1:
            return None
        buf = np.frombuffer(b''.join(raws), dtype=np.uint8).reshape(len(raws), len(raws[0]))
    first = buf[0].tobytes()
    if len(first) < 16 or first[:4] != b'\x00\x01\x00\x00':
        return None
    n = struct.unpack_from('<I', first, 12)[0]
    off = cdr.data_offset(n)
    if off + n_doubles * 8 != len(first) or not (buf[:, 12:16 + n] == buf[0, 12:16 + n]).all():
        return None
    head = buf[:, 4:12].copy().view('<i4').reshape(-1, 2)
    dbl = buf[:, off:off + 8 * n_doubles].copy().view('<f8').reshape(-1, n_doubles)
    stamps = head[:, 0].astype(np.int64) * 1_000_000_000 + head[:, 1].view('<u4').astype(np.int64)
    return stamps, dbl, first[16:16 + n - 1].decode()


def _messages(raws):
    """Each message as bytes (the deserializer's input) from a list or a uint8 block."""
    return [r.tobytes() for r in raws] if isinstance(raws, np.ndarray) else raws


class MagArrays:
    """Columns of a MagneticField topic: stamps (ns), field (tesla, message frame), frame ids,
    record times (ns, or None)."""

    def __init__(self, stamps, fields, frame_ids, record_ns=None):
        """All arrays row-aligned."""
        self.stamps, self.fields, self.frame_ids, self.record_ns = stamps, fields, frame_ids, record_ns


def read_mag(reader, topic, raws=None, record_ns=None):
    """All messages of a MagneticField topic as ``MagArrays`` (bulk decode where the layout is
    fixed); ``raws`` and ``record_ns`` from ``read_raw``, else read here."""
    if raws is None:
        got = read_raw(reader, {topic: (MAG,)})
        raws, record_ns = got[topic][1], got.record_ns[topic]
    fixed = _fixed_layout(raws, 12)
    if fixed is not None:
        stamps, dbl, frame = fixed
        return MagArrays(stamps, dbl[:, 0:3].copy(), np.full(len(raws), frame, dtype=object), record_ns)
    n = len(raws)
    stamps, fields, frames = np.empty(n, dtype=np.int64), np.empty((n, 3)), np.empty(n, dtype=object)
    for k, raw in enumerate(_messages(raws)):
        try:
            m = reader.deserialize(raw, MAG)
        except Exception as exc:
            raise ToolError(f'message {k} of the magnetometer topic cannot be decoded: {exc}') from None
        stamps[k] = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        f = m.magnetic_field
        fields[k] = (f.x, f.y, f.z)
        frames[k] = m.header.frame_id
    return MagArrays(stamps, fields, frames, record_ns)


def read_orientations(reader, topic, raws=None, msgtype=None):
    """Stamps (ns) and (w, x, y, z) of a PoseStamped or QuaternionStamped topic, and its frame."""
    if raws is None:
        msgtype, raws = read_raw(reader, {topic: (POSE, QSTAMPED)})[topic]
    fixed = _fixed_layout(raws, 7 if msgtype == POSE else 4)
    if fixed is not None:
        stamps, dbl, frame = fixed
        xyzw = dbl[:, -4:]
        return stamps, np.ascontiguousarray(xyzw[:, [3, 0, 1, 2]]), frame
    stamps, qs, frame = [], [], ''
    for raw in _messages(raws):
        try:
            m = reader.deserialize(raw, msgtype)
        except Exception as exc:
            raise ToolError(f'a message of {topic} cannot be decoded: {exc}') from None
        o = m.pose.orientation if msgtype == POSE else m.quaternion
        stamps.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)
        qs.append((o.w, o.x, o.y, o.z))
        frame = m.header.frame_id
    if not stamps:
        raise ToolError(f'topic {topic} has no messages')
    return np.array(stamps, dtype=np.int64), np.array(qs, dtype=float), frame


# --- writing -------------------------------------------------------------------------------

def encode_stamped(stamps, frame_id, doubles):
    """CDR messages ``header + doubles`` (PoseStamped, Vector3Stamped, Imu) in bulk.

    ``doubles`` (N, k): every double of the message body in field order.
    """
    n, k = doubles.shape
    tail = cdr.header_block(frame_id)
    rec = np.zeros(n, dtype=np.dtype([('enc', 'u1', 4), ('sec', '<i4'), ('nsec', '<u4'),
                                      ('hdr', 'u1', len(tail)), ('d', '<f8', k)], align=False))
    rec['enc'] = (0, 1, 0, 0)
    rec['sec'] = stamps // 1_000_000_000
    rec['nsec'] = stamps % 1_000_000_000
    rec['hdr'] = np.frombuffer(tail, dtype=np.uint8)
    rec['d'] = doubles
    raw = rec.tobytes()
    size = rec.dtype.itemsize
    return [raw[i * size:(i + 1) * size] for i in range(n)]


def encode_tf(stamps, parent, child, q, p):
    """One TFMessage per stamp: ``child`` in ``parent`` with (N, 4) wxyz ``q`` and (N, 3) ``p``
    (the node's encoder, ``cdr.TfEncoder``)."""
    enc = cdr.TfEncoder(parent, child)
    return [enc.encode(s, pp, qq) for s, qq, pp in zip(stamps.tolist(), q.tolist(), p.tolist())]


def encode_tf_many(stamp, edges):
    """One TFMessage holding every (parent, child, q, p) edge at ``stamp``."""
    return cdr.encode_tf([(stamp, a, b, p, q) for a, b, q, p in edges])


def read_tf_static(reader):
    """(parent, child, p, q) of every transform on the bag's /tf_static (none without it)."""
    cons = [c for c in reader.connections if c.topic == '/tf_static' and c.msgtype == TF]
    out = []
    for con, _, raw in iter_messages(reader, cons, '/tf_static'):
        for t in reader.deserialize(raw, con.msgtype).transforms:
            tr, r = t.transform.translation, t.transform.rotation
            out.append((t.header.frame_id, t.child_frame_id, (tr.x, tr.y, tr.z), (r.w, r.x, r.y, r.z)))
    return out


def check_writable_folder(folder, what):
    """ToolError unless ``folder`` exists and is writable, or can be made (its nearest existing
    ancestor is a writable folder)."""
    p = pathlib.Path(folder)
    while not p.exists() and p != p.parent:
        p = p.parent
    if not p.is_dir() or not os.access(p, os.W_OK):
        raise ToolError(f'{what} {folder} does not exist or is not writable')


class AtomicBag:
    """A rosbag2 writer into a temporary folder, renamed onto ``path`` only on success."""

    def __init__(self, path, overwrite=False, storage='mcap'):
        """Refuses an existing ``path`` unless ``overwrite``; checks the parent is writable
        (missing parent folders are made when the output is written)."""
        self.path = pathlib.Path(path)
        if self.path.exists() and not overwrite:
            raise ToolError(f'output {self.path} exists; pass --overwrite to replace it')
        parent = self.path.resolve().parent
        check_writable_folder(parent, 'output folder')
        self.storage = storage
        self._parent = parent
        self.writer = None
        self.cons = {}

    def __enter__(self):
        """Create the temporary folder and open the writer."""
        from rosbags.rosbag2 import StoragePlugin, Writer
        self._parent.mkdir(parents=True, exist_ok=True)
        self._tmp = pathlib.Path(tempfile.mkdtemp(prefix='.' + self.path.name + '.', dir=self._parent))
        self.bag_dir = self._tmp / 'bag'
        plugin = StoragePlugin.MCAP if self.storage == 'mcap' else StoragePlugin.SQLITE3
        try:
            self.writer = Writer(self.bag_dir, version=9, storage_plugin=plugin)
            self.writer.open()
        except Exception as exc:
            shutil.rmtree(self._tmp, ignore_errors=True)
            raise ToolError(f'cannot write {self.path}: {exc}') from None
        return self

    def add(self, topic, msgtype):
        """Add a topic (once)."""
        self.cons[topic] = self.writer.add_connection(topic, msgtype, typestore=typestore())

    def write(self, topic, stamp_ns, data):
        """Write one serialized message with its record time."""
        self.writer.write(self.cons[topic], int(stamp_ns), data)

    def __exit__(self, exc_type, exc, tb):
        """Close; on success move into place, on failure remove everything."""
        try:
            self.writer.close()
        except Exception:
            if exc_type is None:
                shutil.rmtree(self._tmp, ignore_errors=True)
                raise
        if exc_type is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            return False
        if self.path.exists():
            shutil.rmtree(self.path) if self.path.is_dir() else self.path.unlink()
        os.replace(self.bag_dir, self.path)
        shutil.rmtree(self._tmp, ignore_errors=True)
        return False
