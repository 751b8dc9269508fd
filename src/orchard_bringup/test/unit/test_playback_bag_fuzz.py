"""Fuzz of playback's bag reader (bag_inspection.inspect_bag): a few hundred generated bad bags
(empty, cut at every section, random bytes, bytes flipped, huge declared counts and sizes). Each is
read whole or refused with a PlaybackError naming the file; nothing else may come out."""
import random
import struct

import pytest

from orchard_bringup.playback.bag_inspection import inspect_bag
from orchard_bringup.playback.errors import PlaybackError
from test_playback_inspection import write_bag

MAGIC = b"#ROSBAG V2.0\n"


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("good") / "good.bag")
    write_bag(path, frames=4, tf=True, cloud=True)
    with open(path, "rb") as f:
        return f.read()


def _records(data):
    """(offset, header fields {name: (value offset, bytes)}, data offset, data length) of each record."""
    out, pos = [], len(MAGIC)
    while pos + 4 <= len(data):
        hlen = struct.unpack_from("<I", data, pos)[0]
        fields, p, end = {}, pos + 4, pos + 4 + hlen
        while p + 4 <= end:
            flen = struct.unpack_from("<I", data, p)[0]
            name, _, value = data[p + 4:p + 4 + flen].partition(b"=")
            fields[name] = (p + 4 + len(name) + 1, value)
            p += 4 + flen
        if end + 4 > len(data):
            break
        dlen = struct.unpack_from("<I", data, end)[0]
        out.append((pos, fields, end + 4, dlen))
        pos = end + 4 + dlen
    return out


def _cuts(data):
    """Cut at every record's header, data and end, and at 60 places between."""
    cuts = {0, 1, len(MAGIC) - 1, len(MAGIC), len(data) - 1}
    for pos, _, dpos, dlen in _records(data):
        cuts |= {pos + 1, pos + 4, dpos - 2, dpos + dlen // 2, dpos + dlen - 1}
    rng = random.Random(1)
    cuts |= {rng.randrange(len(data)) for _ in range(60)}
    return sorted(c for c in cuts if 0 <= c < len(data))


def _huge(data):
    """The bag with each count, size and position field of its records made huge, one at a time."""
    out = []
    for pos, fields, dpos, _ in _records(data):
        for name, (voff, value) in fields.items():
            if len(value) in (4, 8) and name in (b"index_pos", b"conn_count", b"chunk_count", b"size",
                                                 b"count", b"chunk_pos", b"ver"):
                for big in (0xFFFFFFFF, 0x7FFFFFFF):
                    b = bytearray(data)
                    b[voff:voff + len(value)] = struct.pack("<Q" if len(value) == 8 else "<I", big)
                    out.append(("%s at %d = %#x" % (name.decode(), pos, big), bytes(b)))
        b = bytearray(data)                       # the record's data length
        b[dpos - 4:dpos] = struct.pack("<I", 0xFFFFFFF0)
        out.append(("data length at %d" % pos, bytes(b)))
    return out


def _cases(good):
    rng = random.Random(7)
    cases = [("empty", b""), ("magic only", MAGIC)]
    cases += [("cut at %d" % c, good[:c]) for c in _cuts(good)]
    cases += [("random %d" % k, bytes(rng.randrange(256) for _ in range(rng.choice((13, 100, 4096)))))
              for k in range(30)]
    cases += [("magic + random %d" % k, MAGIC + bytes(rng.randrange(256) for _ in range(rng.randrange(8, 3000))))
              for k in range(30)]
    for k in range(150):
        b = bytearray(good)
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(MAGIC), len(b))] = rng.randrange(256)
        cases.append(("flipped %d" % k, bytes(b)))
    return cases + _huge(good)


def test_the_good_bag_reads(good, tmp_path):
    path = tmp_path / "good.bag"
    path.write_bytes(good)
    assert inspect_bag(str(path)).verified


def test_every_bad_bag_is_read_or_refused_by_name(good, tmp_path):
    cases = _cases(good)
    assert len(cases) > 300
    refused, wrong = 0, []
    for name, data in cases:
        path = tmp_path / "bad.bag"
        path.write_bytes(data)
        try:
            inspect_bag(str(path))
        except PlaybackError as exc:
            refused += 1
            if str(path) not in str(exc):
                wrong.append("%s: the refusal does not name the file: %s" % (name, exc))
        except Exception as exc:  # anything else is a crash of the reader
            wrong.append("%s: %s: %s" % (name, type(exc).__name__, exc))
    assert not wrong, "\n".join(wrong[:20])
    assert refused > len(cases) // 2          # most of them cannot be read
