"""Files that are never left half-written, for every output of the workspace (the simulator's
truth and datasets, orchard_mapping's localisation, the mission's records and report, orchard_yolo's
checkpoints and exports, orchard_pcp's frame export): each is written to a temp file in its own
folder, then renamed over the target with os.replace (atomic on POSIX), so a reader sees the old
file or the new one, never a mix. ROS-free.

A target must be a regular file or absent: a device (/dev/full), a FIFO, a directory or a symlink
is refused before anything is written (a rename would replace the device node or the link itself).
Every write, flush and fsync is checked: a full disk raises OSError naming the file, the temp file
is removed and the old target kept.
"""
import contextlib
import errno
import json
import os
import stat
import tempfile

OUTPUT_MODE = 0o644   # mkstemp makes 0600; outputs are for everyone who can read the folder


class OutputTargetError(OSError):
    """An output path that is not a regular file (nor absent): nothing was written."""


def check_target(path):
    """Raise OutputTargetError unless path is absent or a regular file (not a symlink)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(st.st_mode):
        what = "a symbolic link"
    elif stat.S_ISDIR(st.st_mode):
        what = "a directory"
    elif stat.S_ISREG(st.st_mode):
        return
    elif stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode):
        what = "a device"
    elif stat.S_ISFIFO(st.st_mode):
        what = "a FIFO"
    else:
        what = "not a regular file"
    raise OutputTargetError(errno.EINVAL, "refusing to write %s: it is %s, an output must be a regular file or "
                            "absent" % (path, what), path)


def _make_temp(folder, name):
    """(fd, path) of a new temp file beside the target; its name ends with the target's, so a writer
    that picks the format from the extension (cv2, PIL, numpy) sees the right one."""
    return tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix="-" + name)


def _named(exc, path):
    """The OSError of a failed write, its message naming the output file."""
    if isinstance(exc, OSError) and exc.errno is not None:
        return OSError(exc.errno, "cannot write %s: %s" % (path, exc.strerror or exc), path)
    return exc


def _fsync_file(tmp):
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _commit(tmp, path):
    os.chmod(tmp, OUTPUT_MODE)
    os.replace(tmp, path)


def _prepare(path):
    """The target checked and its folder created: (folder, file name)."""
    path = os.fspath(path)
    check_target(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    return folder, os.path.basename(path)


def _remove(tmp):
    try:
        os.unlink(tmp)
    except FileNotFoundError:
        pass


@contextlib.contextmanager
def _abandon_on_error(tmp, path):
    """On any error in the block: the temp file removed (the old target kept) and an OSError
    re-raised naming the target path."""
    try:
        yield
    except BaseException as exc:
        _remove(tmp)
        named = _named(exc, path)
        if named is exc:
            raise
        raise named from exc


def write_bytes(path, data):
    """Write bytes to path atomically; on any error the temp file is removed, the old file kept."""
    folder, name = _prepare(path)
    fd, tmp = _make_temp(folder, name)
    with _abandon_on_error(tmp, path):
        try:
            view = memoryview(data)
            while view:
                written = os.write(fd, view)
                view = view[written:]
            os.fsync(fd)
        finally:
            os.close(fd)
        _commit(tmp, path)


def write_text(path, text):
    write_bytes(path, text.encode("utf-8"))


def write_json(path, doc, sort_keys=False, allow_nan=False):
    """JSON (indent 1, a final newline); NaN refused unless allow_nan, so the file stays strict JSON."""
    write_text(path, json.dumps(doc, indent=1, sort_keys=sort_keys, allow_nan=allow_nan) + "\n")


def write_with(path, writer):
    """Atomic output of a library that writes to a path itself (torch.save, torch.onnx.export,
    cv2.imwrite, PIL's save, ndarray.tofile): ``writer(tmp_path)`` writes a temp file beside the
    target (same extension), which is then fsynced and renamed over path. A writer that returns
    False (cv2.imwrite's failure) or leaves no regular file is an error; the old target is kept."""
    folder, name = _prepare(path)
    fd, tmp = _make_temp(folder, name)
    os.close(fd)
    with _abandon_on_error(tmp, path):
        if writer(tmp) is False:
            raise OSError(errno.EIO, "cannot write %s: the writer reported a failure" % path, path)
        if not os.path.isfile(tmp) or os.path.islink(tmp):
            raise OSError(errno.EIO, "cannot write %s: the writer left no file" % path, path)
        _fsync_file(tmp)
        _commit(tmp, path)


@contextlib.contextmanager
def open_atomic(path, mode="w", encoding="utf-8", newline=None):
    """``with open_atomic(path, "w") as f:`` for writers that take a file object (json.dump, csv,
    np.save); the file replaces path when the block ends without an exception."""
    if mode not in ("w", "wb"):
        raise ValueError("open_atomic: mode must be 'w' or 'wb', not %r" % mode)
    folder, name = _prepare(path)
    fd, tmp = _make_temp(folder, name)
    with _abandon_on_error(tmp, path):
        kwargs = {} if mode == "wb" else dict(encoding=encoding, newline=newline)
        with os.fdopen(fd, mode, **kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        _commit(tmp, path)
