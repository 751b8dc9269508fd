#!/usr/bin/env python3
"""`make bench`: run every benchmark of the workspace and print its figures.

A benchmark is either a Python script `src/PKG/bench/bench_*.py` (run with the venv's Python on
the built workspace) or a C++ executable named `bench_*` that a package builds into
`devel/lib/PKG/`. Each prints its own figures (ratios against a baseline measured in the same
run); this runner adds the machine and a summary, and exits non-zero if one failed.
"""
import argparse
import glob
import os
import platform
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "src", "orchard_plumbing", "src"))

from orchard_plumbing.cpu import detect_cpu  # noqa: E402


def discover():
    found = [("python", p) for p in sorted(glob.glob(os.path.join(ROOT, "src", "*", "bench", "bench_*.py")))]
    for exe in sorted(glob.glob(os.path.join(ROOT, "devel", "lib", "*", "bench_*"))):
        if os.access(exe, os.X_OK) and not os.path.isdir(exe):
            found.append(("c++", exe))
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--filter", default="", help="run only benchmarks whose path contains this")
    args = parser.parse_args()
    python = os.path.join(ROOT, ".venv", "bin", "python")
    if not os.path.exists(python):
        python = sys.executable
    print("[bench] machine: %s, %d cores, %s" % (detect_cpu().describe(), os.cpu_count(), platform.platform()))
    failed = []
    for kind, path in discover():
        if args.filter not in path:
            continue
        rel = os.path.relpath(path, ROOT)
        print("\n[bench] === %s ===" % rel, flush=True)
        start = time.time()
        cmd = [python, path] if kind == "python" else [path]
        rc = subprocess.call(cmd, cwd=ROOT)
        print("[bench] %s: %s in %.0f s" % (rel, "ok" if rc == 0 else "FAILED rc=%d" % rc, time.time() - start))
        if rc != 0:
            failed.append(rel)
    if failed:
        print("\n[bench] failed: %s" % ", ".join(failed))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
