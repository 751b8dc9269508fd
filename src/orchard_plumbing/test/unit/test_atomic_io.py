"""atomic_io: a target is the old file or the new one, never a mix."""
import errno
import json
import os
import stat

import pytest

from orchard_plumbing import atomic_io


def test_json_lands_whole_and_readable(tmp_path):
    path = tmp_path / "sub" / "out.json"
    atomic_io.write_json(str(path), {"a": 1})
    assert json.loads(path.read_text()) == {"a": 1}
    assert oct(os.stat(path).st_mode & 0o777) == oct(0o644)
    assert [p.name for p in path.parent.iterdir()] == ["out.json"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    path = tmp_path / "out.json"
    path.write_text("old")
    with pytest.raises(ValueError):
        atomic_io.write_json(str(path), {"x": float("nan")})      # strict JSON refuses NaN
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def test_a_device_target_is_refused_before_anything_is_written():
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    before = os.stat("/dev/full")
    with pytest.raises(atomic_io.OutputTargetError) as err:
        atomic_io.write_bytes("/dev/full", b"data")
    assert "/dev/full" in str(err.value) and "device" in str(err.value)
    after = os.stat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    with pytest.raises(atomic_io.OutputTargetError):
        atomic_io.write_with("/dev/full", lambda tmp: open(tmp, "wb").close())


def test_a_symlink_target_is_refused_and_left_alone(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    with pytest.raises(atomic_io.OutputTargetError) as err:
        atomic_io.write_json(str(link), {"a": 1})
    assert str(link) in str(err.value) and "symbolic link" in str(err.value)
    assert link.is_symlink() and real.read_text() == "old"
    assert _names(tmp_path) == ["link.json", "real.json"]


def test_a_directory_target_is_refused(tmp_path):
    (tmp_path / "out").mkdir()
    with pytest.raises(atomic_io.OutputTargetError) as err:
        atomic_io.write_text(str(tmp_path / "out"), "x")
    assert "directory" in str(err.value)
    assert _names(tmp_path) == ["out"] and _names(tmp_path / "out") == []


def test_a_fifo_target_is_refused(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(atomic_io.OutputTargetError) as err:
        with atomic_io.open_atomic(str(fifo)) as f:
            f.write("x")
    assert "FIFO" in str(err.value)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_write_with_gives_a_temp_path_with_the_extension_and_mode_0644(tmp_path):
    path = tmp_path / "model.onnx"
    path.write_bytes(b"old")
    seen = []

    def writer(tmp):
        seen.append(tmp)
        with open(tmp, "wb") as f:
            f.write(b"new")

    atomic_io.write_with(str(path), writer)
    assert path.read_bytes() == b"new"
    assert os.path.dirname(seen[0]) == str(tmp_path) and seen[0].endswith(".onnx")
    assert oct(os.stat(path).st_mode & 0o777) == oct(0o644)
    assert _names(tmp_path) == ["model.onnx"]


@pytest.mark.parametrize("writer", [
    lambda tmp: 1 / 0,                       # raises
    lambda tmp: False,                       # cv2.imwrite's failure
    lambda tmp: os.unlink(tmp),              # leaves no file
])
def test_a_failing_writer_keeps_the_old_file_and_leaves_no_temp(tmp_path, writer):
    path = tmp_path / "out.png"
    path.write_bytes(b"old")
    with pytest.raises((ZeroDivisionError, OSError)) as err:
        atomic_io.write_with(str(path), writer)
    if isinstance(err.value, OSError):
        assert str(path) in str(err.value)
    assert path.read_bytes() == b"old"
    assert _names(tmp_path) == ["out.png"]


def test_open_atomic_replaces_only_when_the_block_succeeds(tmp_path):
    path = tmp_path / "rows.csv"
    with atomic_io.open_atomic(str(path)) as f:
        f.write("a,b\n")
    assert path.read_text() == "a,b\n"
    assert oct(os.stat(path).st_mode & 0o777) == oct(0o644)
    with pytest.raises(RuntimeError):
        with atomic_io.open_atomic(str(path), "wb") as f:
            f.write(b"half")
            raise RuntimeError("writer failed")
    assert path.read_text() == "a,b\n"
    assert _names(tmp_path) == ["rows.csv"]


def _temp_on_dev_full(monkeypatch):
    """Every temp file is still created in the folder, but its fd writes to /dev/full (ENOSPC)."""
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    real = atomic_io._make_temp

    def make_temp(folder, name):
        fd, tmp = real(folder, name)
        os.close(fd)
        return os.open("/dev/full", os.O_WRONLY), tmp

    monkeypatch.setattr(atomic_io, "_make_temp", make_temp)


def test_a_full_disk_names_the_file_removes_the_temp_and_keeps_the_old(tmp_path, monkeypatch):
    _temp_on_dev_full(monkeypatch)
    path = tmp_path / "big.bin"
    path.write_bytes(b"old")
    with pytest.raises(OSError) as err:
        atomic_io.write_bytes(str(path), b"x" * 100000)
    assert err.value.errno == errno.ENOSPC and str(path) in str(err.value)
    with pytest.raises(OSError) as err:
        with atomic_io.open_atomic(str(path), "wb") as f:
            f.write(b"x" * 100000)
    assert err.value.errno == errno.ENOSPC and str(path) in str(err.value)
    assert path.read_bytes() == b"old"
    assert _names(tmp_path) == ["big.bin"]
