"""Files that are never left half-written, for every output of the workspace (the simulator's
truth and datasets, orchard_mapping's localisation, the mission's records and report): each is
written to a temp file in its own folder, then renamed over the target with os.replace (atomic on
POSIX), so a reader sees the old file or the new one, never a mix. ROS-free."""
import json
import os
import tempfile


def write_bytes(path, data):
    """Write bytes to path atomically; on any error the temp file is removed, the old file kept."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix="-" + os.path.basename(path))
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file 0600; outputs are for everyone who can read the folder.
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text(path, text):
    write_bytes(path, text.encode("utf-8"))


def write_json(path, doc, sort_keys=False, allow_nan=False):
    """JSON (indent 1, a final newline); NaN refused unless allow_nan, so the file stays strict JSON."""
    write_text(path, json.dumps(doc, indent=1, sort_keys=sort_keys, allow_nan=allow_nan) + "\n")
