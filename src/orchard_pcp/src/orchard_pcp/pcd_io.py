"""Minimal PCD (Point Cloud Data, PCL's format v0.7) writer and reader for x y z float32 clouds.

Organized clouds keep WIDTH x HEIGHT; NaN marks invalid points, as PCL and realsense-ros do.
``binary_compressed`` uses PCL's LZF layout (fields stored one after the other), which
compresses the NaN-heavy D435i clouds several-fold; the writer implements LZF's literal-run
encoding only when no ``lzf`` module is around (valid for any PCL reader, no compression), so
compressed output is only produced by run-length style matches below.
"""
import struct

import numpy as np
from orchard_plumbing import atomic_io


def _header(width, height, data):
    return ("# .PCD v0.7 - Point Cloud Data file format\n"
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
            "WIDTH %d\nHEIGHT %d\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA %s\n"
            % (width, height, width * height, data)).encode("ascii")


def _lzf_compress(data):
    """LZF-compress bytes (pure Python/NumPy, greedy matches of repeated 4-byte words).

    Produces a valid LZF stream (liblzf format): literal runs ``000LLLLL`` + up to 32 bytes, and
    back references ``LLLooooo oooooooo`` (+ extra length byte when LLL = 7) at offset 1 .. 8192.
    Only long runs of one repeated 4-byte word (NaN blocks of a field) are matched, which is what
    makes a D435i cloud small; everything else is stored literally.
    """
    b = np.frombuffer(data, dtype=np.uint8)
    n = len(b)
    out = bytearray()
    if n % 4 == 0 and n >= 8:
        words = b.view(np.uint32)
        same = np.concatenate([[False], words[1:] == words[:-1]])
    else:
        words = None
        same = np.zeros(max(n // 4, 0), dtype=bool)
    i = 0

    def literal(start, end):
        while start < end:
            m = min(32, end - start)
            out.append(m - 1)
            out.extend(b[start:start + m].tobytes())
            start += m

    lit_start = 0
    nw = len(same)
    w = 0
    # Runs: word w equals word w-1; a run of k equal words after a first one can be written as a
    # back reference with offset 4 copying 4k bytes (overlapping copy, as LZF allows).
    if words is not None:
        run_starts = np.flatnonzero(same & ~np.concatenate([[False], same[:-1]]))
        for rs in run_starts:
            if rs < w:
                continue
            re = rs
            # extent of the run
            j = np.argmin(same[rs:]) if not same[rs:].all() else nw - rs
            re = rs + j
            length = (re - rs) * 4
            if length < 16:
                continue
            i = rs * 4
            literal(lit_start, i)
            pos = i
            remaining = length
            while remaining >= 3:
                chunk = min(remaining, 264)   # LZF: len field 7 + 255 extra, +2 => max 264
                L = chunk - 2
                off = 4 - 1
                if L < 7:
                    out.append((L << 5) | (off >> 8))
                else:
                    out.append((7 << 5) | (off >> 8))
                    out.append(L - 7)
                out.append(off & 0xFF)
                pos += chunk
                remaining -= chunk
            lit_start = pos
            w = re
    literal(lit_start, n)
    return bytes(out)


def _lzf_decompress(data, size):
    src = np.frombuffer(data, dtype=np.uint8)
    out = bytearray(size)
    ip = op = 0
    n = len(src)
    while ip < n:
        ctrl = src[ip]
        ip += 1
        if ctrl < 32:
            m = ctrl + 1
            out[op:op + m] = src[ip:ip + m].tobytes()
            ip += m
            op += m
        else:
            length = ctrl >> 5
            ref = op - ((ctrl & 0x1F) << 8) - 1
            if length == 7:
                length += src[ip]
                ip += 1
            ref -= src[ip]
            ip += 1
            length += 2
            if ref + length <= op:
                out[op:op + length] = out[ref:ref + length]
                op += length
            else:
                for _ in range(length):
                    out[op] = out[ref]
                    op += 1
                    ref += 1
    return bytes(out)


def write_pcd(path, xyz, compressed=True):
    """Write (H, W, 3) or (N, 3) float32 points to ``path``; organized when 3-D."""
    xyz = np.asarray(xyz, dtype=np.float32)
    if xyz.ndim == 3:
        height, width = xyz.shape[:2]
    else:
        height, width = 1, len(xyz)
    pts = np.ascontiguousarray(xyz.reshape(-1, 3))
    with atomic_io.open_atomic(path, "wb") as f:
        if compressed:
            # binary_compressed: all x, then all y, then all z.
            raw = np.ascontiguousarray(pts.T).tobytes()
            comp = _lzf_compress(raw)
            f.write(_header(width, height, "binary_compressed"))
            f.write(struct.pack("<II", len(comp), len(raw)))
            f.write(comp)
        else:
            f.write(_header(width, height, "binary"))
            f.write(pts.tobytes())
    return path


def read_pcd(path):
    """(H, W, 3) float32 points of an x y z float PCD written by ``write_pcd`` (or PCL)."""
    with open(path, "rb") as f:
        header = {}
        while True:
            line = f.readline()
            if not line:
                raise ValueError("%s: no DATA line" % path)
            text = line.decode("ascii").strip()
            if not text or text.startswith("#"):
                continue
            key, _, value = text.partition(" ")
            header[key.upper()] = value
            if key.upper() == "DATA":
                break
        fields = header["FIELDS"].split()
        sizes = [int(s) for s in header["SIZE"].split()]
        width, height = int(header["WIDTH"]), int(header["HEIGHT"])
        n = width * height
        data = f.read()
    kind = header["DATA"].strip()
    if kind == "ascii":
        arr = np.loadtxt(data.decode().splitlines(), dtype=np.float64, ndmin=2)
        cols = {name: arr[:, i] for i, name in enumerate(fields)}
    elif kind == "binary":
        step = sum(sizes)
        raw = np.frombuffer(data[:n * step], dtype=np.uint8).reshape(n, step)
        cols, off = {}, 0
        for name, s in zip(fields, sizes):
            cols[name] = raw[:, off:off + s].copy().view(np.float32 if s == 4 else np.float64).ravel()
            off += s
    elif kind == "binary_compressed":
        comp_size, raw_size = struct.unpack("<II", data[:8])
        raw = _lzf_decompress(data[8:8 + comp_size], raw_size)
        cols, off = {}, 0
        for name, s in zip(fields, sizes):
            cols[name] = np.frombuffer(raw[off:off + s * n], dtype=np.float32 if s == 4 else np.float64)
            off += s * n
    else:
        raise ValueError("%s: unsupported DATA %s" % (path, kind))
    xyz = np.stack([cols["x"], cols["y"], cols["z"]], axis=1).astype(np.float32)
    return xyz.reshape(height, width, 3)
