"""make_report, run as a command: --help, rebuilding a folder, clear errors and exit status."""
import json
import os
import subprocess
import sys

import report_fixtures as fx

NODE = os.path.join(os.path.dirname(__file__), "..", "..", "nodes", "make_report")
SRC = os.path.join(os.path.dirname(__file__), "..", "..", "src")


def run(*args):
    env = dict(os.environ, PYTHONPATH=os.path.abspath(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, NODE] + list(args), capture_output=True, text=True, env=env,
                          timeout=300)


def test_help():
    r = run("--help")
    assert r.returncode == 0
    assert "OUTPUT_DIR" in r.stdout and "Exit status" in r.stdout and "--check-html" in r.stdout


def test_node_is_executable():
    assert os.access(NODE, os.X_OK)


def test_rebuilds_every_file(tmp_path):
    folder = fx.write_inputs(tmp_path)
    r = run(folder)
    assert r.returncode == 0, r.stderr
    assert "report.json" in r.stdout
    with open(os.path.join(folder, "report.json")) as f:
        report = json.load(f)
    for name in report["files"]:
        assert os.path.exists(os.path.join(folder, name))
    assert report["detection"]["pcp"]["fps"] == 1.7


def test_missing_folder(tmp_path):
    r = run(str(tmp_path / "absent"))
    assert r.returncode == 1
    assert "absent does not exist" in r.stderr and "Traceback" not in r.stderr


def test_unreadable_json_named_and_nothing_changed(tmp_path):
    folder = fx.write_inputs(tmp_path)
    assert run(folder).returncode == 0
    with open(os.path.join(folder, "report.json")) as f:
        old = f.read()
    with open(os.path.join(folder, "perception.json"), "w") as f:
        f.write('{"methods": ')
    r = run(folder)
    assert r.returncode == 1
    assert "perception.json: not valid JSON" in r.stderr and "line 1" in r.stderr
    assert "Traceback" not in r.stderr
    with open(os.path.join(folder, "report.json")) as f:
        assert f.read() == old


def test_bad_arguments():
    r = run()
    assert r.returncode == 2 and "OUTPUT_DIR" in r.stderr
