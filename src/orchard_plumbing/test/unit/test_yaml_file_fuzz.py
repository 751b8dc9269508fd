"""read_yaml on good files and on a few hundred generated bad ones: each is read or refused with a
YamlFileError naming the file; nothing else comes out."""
import os
import random

import pytest

from orchard_plumbing.yaml_file import YamlFileError, read_yaml

GOOD = """# a camera_info as rostopic echo writes it
width: 848
height: 480
distortion_model: plumb_bob
D: [0.0, 0.0, 0.0, 0.0, 0.0]
K: [421.5, 0.0, 424.0, 0.0, 421.5, 240.0, 0.0, 0.0, 1.0]
nested:
  list:
    - {a: 1, b: "two"}
    - &anchor [1, 2, 3]
  again: *anchor
"""


def test_a_good_file_reads(tmp_path):
    path = tmp_path / "info.yaml"
    path.write_text(GOOD)
    doc = read_yaml(str(path))
    assert doc["width"] == 848 and doc["nested"]["again"] == [1, 2, 3]
    path.write_text("")
    assert read_yaml(str(path)) == {}


@pytest.mark.parametrize("content, why", [
    (b"- 1\n- 2\n", "holds a list, not a mapping"),
    (b"just text", "holds a str, not a mapping"),
    (b"a: [1, 2\n", "not valid YAML"),
    (b"a: 1\n\tb: 2\n", "not valid YAML"),
    (b"\xff\xfe\x00a: 1", "not UTF-8 text"),
    (b"[" * 5000, None),
])
def test_bad_files_are_refused_naming_the_file_and_the_reason(tmp_path, content, why):
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    with pytest.raises(YamlFileError) as info:
        read_yaml(str(path))
    assert str(info.value).startswith(str(path) + ": ")
    if why:
        assert why in str(info.value)


def test_a_missing_file_a_folder_and_a_huge_file_are_refused(tmp_path):
    with pytest.raises(YamlFileError, match="cannot read it"):
        read_yaml(str(tmp_path / "none.yaml"))
    with pytest.raises(YamlFileError, match="not a regular file"):
        read_yaml(str(tmp_path))
    big = tmp_path / "big.yaml"
    big.write_bytes(b"a: 1\n" * 100)
    with pytest.raises(YamlFileError, match="more than a YAML file of this kind holds"):
        read_yaml(str(big), max_bytes=100)


def _cases():
    rng = random.Random(5)
    good = GOOD.encode()
    cases = [good[:k] for k in range(0, len(good), 3)]                       # cut everywhere
    for _ in range(150):                                                       # bytes flipped
        b = bytearray(good)
        for _ in range(rng.randint(1, 6)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        cases.append(bytes(b))
    cases += [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 400))) for _ in range(50)]
    cases += [bytes(rng.choice(b"[]{}:-,&*!|>'\"%@` \n\ta1") for _ in range(rng.randrange(1, 300)))
              for _ in range(80)]                                              # YAML's own syntax, shuffled
    cases += [b"[" * n + b"]" * n for n in (10, 1000, 20000)] + [b"a: " * 20000 + b"1"]
    return cases


def test_every_generated_file_is_read_or_refused_by_name(tmp_path):
    cases = _cases()
    assert len(cases) > 300
    path = str(tmp_path / "fuzz.yaml")
    refused, wrong = 0, []
    for k, data in enumerate(cases):
        with open(path, "wb") as f:
            f.write(data)
        try:
            doc = read_yaml(path)
            assert isinstance(doc, dict)
        except YamlFileError as exc:
            refused += 1
            if not str(exc).startswith(path + ": "):
                wrong.append("case %d: %s" % (k, exc))
        except Exception as exc:  # anything else is a crash of the reader
            wrong.append("case %d %r: %s: %s" % (k, data[:60], type(exc).__name__, exc))
    assert not wrong, "\n".join(wrong[:20])
    assert refused > len(cases) // 3
    os.unlink(path)
