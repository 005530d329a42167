# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A lean reader of MCAP message payloads for a few topics (the bulk path of the tools).

rosbags parses every record into objects; for replay we only need the raw CDR bytes of one or
two topics, so this walks the records with ``struct`` and slices payloads out of the
(decompressed) chunks. Anything unexpected raises ``McapFormatError`` and the caller falls
back to rosbags.
"""
import struct

_MAGIC = b'\x89MCAP0\r\n'
_U16 = struct.Struct('<H').unpack_from
_U32 = struct.Struct('<I').unpack_from
_U64 = struct.Struct('<Q').unpack_from
_REC = struct.Struct('<BQ').unpack_from


class McapFormatError(Exception):
    """The file is not a plain MCAP this reader handles."""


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
            p = body + 8 + 8
            size = _U64(buf, p)[0]
            p += 8 + 4
            comp, p = _string(buf, p)
            rlen = _U64(buf, p)[0]
            p += 8
            chunk = _decompress(comp, buf[p:p + rlen], size)
            cbuf = memoryview(chunk)
            _walk(cbuf, 0, len(cbuf), topics, want, out, top=False)
        elif op == 0x0F and top:      # DataEnd: the summary section follows
            return
        off = nxt
