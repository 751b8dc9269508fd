"""Files that are never left half-written: each is written to a temp file in its own folder, then
renamed over the target with os.replace (atomic on POSIX), so a reader sees the old file or the
new one, never a mix."""
import os
import tempfile


def atomic_write_bytes(path, data):
    """Write bytes to path atomically; on any error the temp file is removed, the old file kept."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix="-" + os.path.basename(path))
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file 0600; a report is for everyone who can read the folder.
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text):
    atomic_write_bytes(path, text.encode("utf-8"))


def commit(output_dir, files):
    """Write every (name, bytes) of files into output_dir, each atomically, in the given order.
    Callers render everything first so that an error while rendering changes no file at all."""
    for name, data in files:
        atomic_write_bytes(os.path.join(output_dir, name), data)
