#!/usr/bin/env python3
"""Run every test of the workspace and print one closing line `N passed, N failed`.

Four kinds, all headless:
  0. catkin_lint --strict over src/ (one test: every package's CMakeLists.txt and package.xml), and
     one test that every rostest file and unit test folder is registered with catkin, so that
     `catkin_make run_tests` runs the same set as this script,
  1. C++ gtests registered with catkin_add_gtest and roslaunch_add_file_check's checks (each
     package's run_tests_<pkg>_gtest and run_tests_<pkg>_roslaunch-check targets),
  2. Python unit tests with pytest (every `test/unit` folder of a package),
  3. rostests: every `*.test` under a package's `test/` folder, one rostest (and so one
     roscore on its own port) per file.
Counts come from the JUnit XML each runner writes. A runner that fails without writing a
result (crash, build error, a test that did not run) counts as a failure, never as a pass.
Exit status is non-zero on any failure or when no test ran.
"""
import argparse
import glob
import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
RESULTS = os.path.join(ROOT, "build", "test_results_all")
SLOWEST = 10     # test cases listed by time at the end


def count_junit(path, timings=None):
    """(passed, failed, skipped, failed_names) of one JUnit XML file; appends (seconds, name) of
    every test case to ``timings`` when given."""
    try:
        tree = ET.parse(path)
    except (ET.ParseError, OSError) as exc:
        return 0, 1, 0, ["unreadable result %s: %s" % (path, exc)]
    passed = failed = skipped = 0
    names = []
    for case in tree.getroot().iter("testcase"):
        name = "%s.%s" % (case.get("classname", ""), case.get("name", ""))
        if timings is not None:
            try:
                timings.append((float(case.get("time", "0") or 0.0), name))
            except ValueError:
                pass
        if case.find("failure") is not None or case.find("error") is not None:
            failed += 1
            names.append(name)
        elif case.find("skipped") is not None:
            skipped += 1
        else:
            passed += 1
    return passed, failed, skipped, names


class Tally:
    def __init__(self):
        self.passed = self.failed = self.skipped = 0
        self.failed_names = []
        self.timings = []          # (seconds, test case) of every case with a result
        self.suites = []           # (kind, seconds)

    def add_file(self, path):
        p, f, s, names = count_junit(path, self.timings)
        self.passed += p
        self.failed += f
        self.skipped += s
        self.failed_names += names
        return p, f, s

    def add_failure(self, name):
        self.failed += 1
        self.failed_names.append(name)


def run(cmd, log_path, env=None, timeout=None):
    with open(log_path, "w") as log:
        try:
            return subprocess.run(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
                                  env=env, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            log.write("\n[run_tests] TIMEOUT after %s s\n" % timeout)
            return 124


def run_lint(tally, args):
    """catkin_lint --strict on src/ and the catkin registration check: one test case each."""
    check_registration(tally, args)
    log = os.path.join(RESULTS, "catkin_lint.log")
    lint = os.path.join(os.path.dirname(args.python), "catkin_lint")
    start = time.time()
    rc = run([lint if os.path.exists(lint) else "catkin_lint", "--strict", "-q", os.path.join(ROOT, "src")], log)
    seconds = time.time() - start
    tally.timings.append((seconds, "catkin_lint.src"))
    if rc == 0:
        tally.passed += 1
    else:
        tally.add_failure("catkin_lint.src (exit %d, see %s)" % (rc, os.path.relpath(log, ROOT)))
    print("[lint]    catkin_lint --strict src: %s  %.0f s" % ("clean" if rc == 0 else "FAILED", seconds))


def build_targets(pattern):
    """Targets of the configured build whose name matches ``pattern`` (make help)."""
    out = subprocess.run(["make", "-C", os.path.join(ROOT, "build"), "help"], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, universal_newlines=True).stdout
    names = [line.split()[-1] for line in out.splitlines() if line.startswith("... ")]
    return sorted(n for n in names if re.fullmatch(pattern, n))


def registered_tests():
    """Names of the tests registered with catkin (ctest -N in build/)."""
    out = subprocess.run(["ctest", "-N"], cwd=os.path.join(ROOT, "build"), stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, universal_newlines=True).stdout
    return set(re.findall(r"Test\s+#\d+: (\S+)", out))


def check_registration(tally, args):
    """Every rostest file and unit test folder is registered with catkin (add_rostest,
    catkin_run_tests_target pytest), so that `catkin_make run_tests` runs what this script runs."""
    registered = registered_tests()
    missing = []
    for path in rostest_files():
        pkg, rel = package_of(path)
        if "_ctest_%s_rostest_%s" % (pkg, rel.replace("/", "_")) not in registered:
            missing.append("%s: add_rostest(%s)" % (pkg, rel))
    for d in unit_test_dirs():
        pkg, rel = package_of(d)
        if "_ctest_%s_pytest_unit" % pkg not in registered:
            missing.append("%s: catkin_run_tests_target(pytest unit ...) for %s" % (pkg, rel))
    tally.timings.append((0.0, "registration.catkin"))
    if missing:
        tally.add_failure("registration.catkin: not registered: %s" % "; ".join(missing))
    else:
        tally.passed += 1
    print("[lint]    tests registered with catkin: %s" % ("all" if not missing else "MISSING " + "; ".join(missing)))


def package_of(path):
    """(package, path relative to it) of a file or folder under src/."""
    rel = os.path.relpath(os.path.realpath(path), os.path.realpath(os.path.join(ROOT, "src")))
    pkg, _, rest = rel.partition(os.sep)
    return pkg, rest


def run_gtests(tally, args):
    """The gtests and roslaunch file checks: each package's run_tests_<pkg>_gtest and
    run_tests_<pkg>_roslaunch-check targets (its pytest and rostests run below)."""
    out = os.path.join(ROOT, "build", "test_results")
    subprocess.run(["rm", "-rf", out])
    log = os.path.join(RESULTS, "gtest.log")
    start = time.time()
    targets = build_targets(r"run_tests_\w+_(gtest|roslaunch-check)")
    rc = run(["catkin_make", "-j%d" % args.jobs] + targets, log) if targets else 0
    files = sorted(glob.glob(os.path.join(out, "*", "gtest-*.xml")) +
                   glob.glob(os.path.join(out, "*", "roslaunch-check_*.xml")))
    before_p, before = tally.passed, tally.failed
    for f in files:
        tally.add_file(f)
    print("[gtest]   %d result files, %d passed, %d failed  %.0f s (log: %s)"
          % (len(files), tally.passed - before_p, tally.failed - before, time.time() - start,
             os.path.relpath(log, ROOT)))
    if not targets:
        tally.add_failure("no run_tests_<package>_gtest target in build/: is the workspace configured?")
    if rc != 0 and tally.failed == before:
        tally.add_failure("catkin_make %s exited %d" % (" ".join(targets), rc))


def unit_test_dirs():
    dirs = sorted(glob.glob(os.path.join(ROOT, "src", "*", "test", "unit")))
    return [d for d in dirs if glob.glob(os.path.join(d, "test_*.py"))]


def run_pytest(tally, args):
    """One pytest process per package: test modules of different packages may share names."""
    dirs = unit_test_dirs()
    if not dirs:
        print("[pytest]  no Python unit tests found")
        return
    for d in dirs:
        pkg = os.path.basename(os.path.dirname(os.path.dirname(d)))
        xml = os.path.join(RESULTS, "pytest-%s.xml" % pkg)
        log = os.path.join(RESULTS, "pytest-%s.log" % pkg)
        if os.path.exists(xml):
            os.unlink(xml)
        start = time.time()
        rc = run([args.python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--junitxml", xml, d], log)
        before = tally.failed
        p = f = s = 0
        if os.path.exists(xml):
            p, f, s = tally.add_file(xml)
        print("[pytest]  %-40s %d passed, %d failed, %d skipped  %.0f s"
              % (os.path.relpath(d, ROOT), p, f, s, time.time() - start))
        # pytest: 0 all passed, 1 some failed, 5 none collected; anything else is a runner error
        if rc not in (0, 1) or (rc == 1 and tally.failed == before):
            tally.add_failure("pytest %s exited %d (see %s)" % (os.path.relpath(d, ROOT), rc, log))


def rostest_files():
    files = glob.glob(os.path.join(ROOT, "src", "*", "test", "**", "*.test"), recursive=True)
    return sorted(os.path.realpath(f) for f in files)


def run_rostests(tally, args):
    files = sorted(set(rostest_files()))
    base = os.path.join(RESULTS, "rostest")
    for i, path in enumerate(files, 1):
        name = os.path.splitext(os.path.basename(path))[0]
        pkg = os.path.basename(os.path.dirname(os.path.dirname(path)))
        rel = os.path.relpath(path, ROOT)
        result_dir = os.path.join(base, name)
        subprocess.run(["rm", "-rf", result_dir])
        log = os.path.join(base, name + ".log")
        os.makedirs(result_dir, exist_ok=True)
        start = time.time()
        rc = run(["rostest", "--results-base-dir", result_dir, path], log,
                 timeout=args.rostest_timeout)
        xmls = glob.glob(os.path.join(result_dir, "**", "*.xml"), recursive=True)
        before_p, before_f = tally.passed, tally.failed
        for x in xmls:
            tally.add_file(x)
        if rc != 0 and tally.failed == before_f:
            tally.add_failure("rostest %s exited %d (see %s)" % (rel, rc, log))
        if not xmls and rc == 0:
            tally.add_failure("rostest %s wrote no result" % rel)
        print("[rostest] (%d/%d) %-40s %d passed, %d failed  %.0f s"
              % (i, len(files), rel, tally.passed - before_p, tally.failed - before_f,
                 time.time() - start))
    if not files:
        print("[rostest] no rostest files found")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", choices=["lint", "gtest", "pytest", "rostest"], action="append",
                        help="run only this kind (repeatable); default: all four")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2,
                        help="parallel build jobs for the gtests (default: cores)")
    parser.add_argument("--python", default=None,
                        help="interpreter for pytest (default: the one running this script)")
    parser.add_argument("--rostest-timeout", type=float, default=1800.0,
                        help="seconds before one rostest file is killed and failed (default 1800: the full mission on a loaded machine)")
    args = parser.parse_args()
    if args.python is None:
        venv = os.path.join(ROOT, ".venv", "bin", "python")
        args.python = venv if os.path.exists(venv) else sys.executable
    os.makedirs(RESULTS, exist_ok=True)
    os.makedirs(os.path.join(ROOT, "build", "ros_logs"), exist_ok=True)
    os.environ.setdefault("ROS_LOG_DIR", os.path.join(ROOT, "build", "ros_logs"))
    os.environ.setdefault("MPLBACKEND", "Agg")
    kinds = args.only or ["lint", "gtest", "pytest", "rostest"]
    tally = Tally()
    start = time.time()
    for kind, runner in (("lint", run_lint), ("gtest", run_gtests), ("pytest", run_pytest), ("rostest", run_rostests)):
        if kind in kinds:
            began = time.time()
            runner(tally, args)
            tally.suites.append((kind, time.time() - began))
    print("[run_tests] time per kind: %s" % ", ".join("%s %.0f s" % ks for ks in tally.suites))
    slowest = sorted(tally.timings, reverse=True)[:SLOWEST]
    if slowest:
        print("[run_tests] slowest tests:")
        for seconds, name in slowest:
            print("  %7.1f s  %s" % (seconds, name))
    for name in tally.failed_names:
        print("FAILED: %s" % name)
    total = tally.passed + tally.failed
    if total == 0:
        tally.add_failure("no test ran")
        print("FAILED: no test ran")
    print("[run_tests] %.0f s; %d skipped" % (time.time() - start, tally.skipped))
    print("%d passed, %d failed" % (tally.passed, tally.failed))
    return 1 if tally.failed else 0


if __name__ == "__main__":
    sys.exit(main())
