"""The report's files, each written atomically (orchard_plumbing.atomic_io), in an order that keeps
report.json last."""
import os

from orchard_plumbing.atomic_io import write_bytes as atomic_write_bytes, write_text as atomic_write_text  # noqa: F401


def commit(output_dir, files):
    """Write every (name, bytes) of files into output_dir, each atomically, in the given order.
    Callers render everything first so that an error while rendering changes no file at all."""
    for name, data in files:
        atomic_write_bytes(os.path.join(output_dir, name), data)
