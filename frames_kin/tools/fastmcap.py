# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A lean reader of MCAP message payloads for a few topics (the bulk path of the tools).

rosbags parses every record into objects; for replay we only need the raw CDR bytes of one or
two topics, so this walks the records with ``struct`` and slices payloads out of the
(decompressed) chunks. Anything unexpected raises ``McapFormatError`` and the caller falls
back to rosbags.
"""
import struct

from ..core.errors import FramesKinError

_MAGIC = b'\x89MCAP0\r\n'
_U16 = struct.Struct('<H').unpack_from
_U32 = struct.Struct('<I').unpack_from
_U64 = struct.Struct('<Q').unpack_from
_REC = struct.Struct('<BQ').unpack_from


class McapFormatError(FramesKinError):
    """The file is not a plain MCAP this reader handles (the caller falls back to rosbags)."""


def _decompress(kind, data, size):
    if kind == '':
        return data
    if kind == 'zstd':
        try:
            from compression import zstd
        except ImportError:
            from backports import zstd
        return zstd.decompress(data)
    if kind == 'lz4':
        from lz4.frame import decompress
        return decompress(data)
    raise McapFormatError(f'unknown chunk compression {kind!r}')


def _string(buf, off):
    n = _U32(buf, off)[0]
    return bytes(buf[off + 4:off + 4 + n]).decode(), off + 4 + n


def read_payloads(path, topics):
    """``{topic: [(log_time_ns, bytes), ...]}`` for the wanted topics, in file order."""
    with open(path, 'rb') as f:
        data = f.read()
    if data[:8] != _MAGIC or data[-8:] != _MAGIC:
        raise McapFormatError('missing MCAP magic')
    want = {}                       # channel id -> topic
    out = {t: [] for t in topics}
    _walk(memoryview(data), 8, len(data) - 8, topics, want, out, top=True)
    return out


def _walk(buf, off, end, topics, want, out, top):
    while off < end:
        if end - off < 9:
            raise McapFormatError('truncated record header')
        op, ln = _REC(buf, off)
        body = off + 9
        nxt = body + ln
        if nxt > end:
            raise McapFormatError('record runs past the end (truncated file?)')
        if op == 0x05:
            cid = _U16(buf, body)[0]
            t = want.get(cid)
            if t is not None:
                out[t].append((_U64(buf, body + 6)[0], bytes(buf[body + 22:nxt])))
        elif op == 0x04:
            cid = _U16(buf, body)[0]
            topic, _ = _string(buf, body + 4)
            if topic in topics:
                want[cid] = topic
        elif op == 0x06 and top:
            cbuf = memoryview(_chunk_body(buf, body, nxt))
            _walk(cbuf, 0, len(cbuf), topics, want, out, top=False)
        elif op == 0x0F and top:      # DataEnd: the summary section follows
            return
        off = nxt


def read_topics(path, topics):
    """``{topic: (log_times, payloads)}`` for the wanted topics, in file order: ``log_times`` an
    (N,) int64 array (ns) and ``payloads`` an (N, L) uint8 array where every message of the
    topic has L bytes, else a list of bytes.

    The summary's chunk indexes lead to each chunk's message indexes, so only the wanted
    messages are touched; a file without them is walked record by record instead.
    """
    import numpy as np
    with open(path, 'rb') as f:
        data = f.read()
    if len(data) < 8 + 29 + 8 or data[:8] != _MAGIC or data[-8:] != _MAGIC:
        raise McapFormatError('missing MCAP magic')
    buf = memoryview(data)
    index = _summary(buf)
    if index is None:                              # no summary: the record walk
        out = {t: [] for t in topics}
        _walk(buf, 8, len(data) - 8, topics, {}, out, top=True)
        return {t: _as_block(np, [m[0] for m in v], [m[1] for m in v]) for t, v in out.items()}
    channels, chunks = index
    want = {cid: t for cid, t in channels.items() if t in topics}
    times = {t: [] for t in topics}
    spans = {t: [] for t in topics}               # (chunk bytes, starts, ends) per chunk
    for start, mi_offsets in chunks:
        mine = [(cid, off) for cid, off in mi_offsets if cid in want]
        if not mine:
            continue
        records = _chunk_records(buf, start)
        u8 = np.frombuffer(records, dtype=np.uint8)
        per_topic = {}
        for cid, off in mine:
            lt, at = _message_index(buf, off, cid)
            if len(at) == 0:
                continue
            if int(at.max()) + 31 > len(u8):
                raise McapFormatError('message index points past its chunk')
            head = u8[at[:, None] + np.arange(11)]           # op, record length, channel id
            if (head[:, 0] != 0x05).any() or (head[:, 9:11].copy().view('<u2')[:, 0] != cid).any():
                raise McapFormatError('message index does not point at messages of its channel')
            rlen = head[:, 1:9].copy().view('<u8')[:, 0].astype(np.int64)
            if (rlen < 22).any() or int((at + 9 + rlen).max()) > len(u8):
                raise McapFormatError('message record runs past its chunk')
            per_topic.setdefault(want[cid], []).append((lt, at, rlen))
        for t, parts in per_topic.items():
            lt = np.concatenate([p[0] for p in parts])
            at = np.concatenate([p[1] for p in parts])
            rlen = np.concatenate([p[2] for p in parts])
            order = np.argsort(at, kind='stable')          # file order within the chunk
            times[t].append(lt[order])
            spans[t].append((records, at[order] + 31, at[order] + 9 + rlen[order]))
    out = {}
    for t in topics:
        lt = np.concatenate(times[t]) if times[t] else np.empty(0, dtype=np.int64)
        out[t] = _gather(np, lt, spans[t])
    return out


def _gather(np, lt, spans):
    # the payloads as one (N, L) block where they are all as long, else a list of bytes
    lens = np.concatenate([e - s for _, s, e in spans]) if spans else np.empty(0, dtype=np.int64)
    if not (len(lens) and (lens == lens[0]).all()):
        return lt, [bytes(rec[s:e]) for rec, st, en in spans for s, e in zip(st.tolist(), en.tolist())]
    L = int(lens[0])
    blocks = []
    for rec, st, _ in spans:
        u8 = np.frombuffer(rec, dtype=np.uint8)
        step = np.diff(st)
        if len(st) > 1 and (step == step[0]).all() and step[0] >= L:
            # evenly interleaved (the usual case): a strided view of the chunk, no per-message work
            blocks.append(np.lib.stride_tricks.as_strided(u8[int(st[0]):], (len(st), L), (int(step[0]), 1)))
        else:
            blocks.append(np.frombuffer(b''.join(rec[s:s + L] for s in st.tolist()),
                                        dtype=np.uint8).reshape(len(st), L))
    return lt, np.concatenate(blocks)


def _as_block(np, times, payloads):
    lt = np.array(times, dtype=np.int64)
    if payloads and len({len(p) for p in payloads}) == 1:
        return lt, np.frombuffer(b''.join(payloads), dtype=np.uint8).reshape(len(payloads), len(payloads[0]))
    return lt, payloads


def _summary(buf):
    # ({channel id: topic}, [(chunk start, [(channel id, message index offset)])]) or None
    end = len(buf) - 8
    op, ln = _REC(buf, end - 29)
    if op != 0x02 or ln != 20:
        raise McapFormatError('no footer record')
    s = _U64(buf, end - 20)[0]
    if s == 0:
        return None
    if not 8 <= s < end - 29:
        raise McapFormatError('summary offset outside the file')
    channels, chunks = {}, []
    off = s
    while off < end - 29:
        op, ln = _REC(buf, off)
        body, nxt = off + 9, off + 9 + ln
        if nxt > end - 29:
            raise McapFormatError('summary record runs past the footer')
        if op == 0x04:
            cid = _U16(buf, body)[0]
            channels[cid], _ = _string(buf, body + 4)
        elif op == 0x08:
            start = _U64(buf, body + 16)[0]
            p = body + 32
            n = _U32(buf, p)[0]
            p += 4
            entries = [(_U16(buf, q)[0], _U64(buf, q + 2)[0]) for q in range(p, p + n, 10)]
            chunks.append((start, entries))
        off = nxt
    if not chunks:
        return None
    chunks.sort()
    return channels, chunks


def _chunk_records(buf, start):
    # the (decompressed) records of the chunk record at ``start``
    op, ln = _REC(buf, start)
    if op != 0x06:
        raise McapFormatError('chunk index does not point at a chunk')
    return _chunk_body(buf, start + 9, start + 9 + ln)


def _chunk_body(buf, body, end):
    # the (decompressed) records of a chunk whose body spans [body, end)
    p = body + 16                   # message start and end times
    size = _U64(buf, p)[0]
    p += 12                         # uncompressed size and CRC
    comp, p = _string(buf, p)
    rlen = _U64(buf, p)[0]
    p += 8
    if p + rlen > end:
        raise McapFormatError('chunk runs past its record')
    records = _decompress(comp, buf[p:p + rlen], size)
    if len(records) != size:
        raise McapFormatError('chunk decompresses to the wrong size')
    return records


def _message_index(buf, off, cid):
    # (log times, offsets) of one message index record
    import numpy as np
    op, ln = _REC(buf, off)
    if op != 0x07 or _U16(buf, off + 9)[0] != cid:
        raise McapFormatError('chunk index does not point at its message index')
    n = _U32(buf, off + 11)[0]
    if n % 16 or 15 + n > 9 + ln:
        raise McapFormatError('bad message index')
    pairs = np.frombuffer(buf[off + 15:off + 15 + n], dtype='<u8').reshape(-1, 2)
    return pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
