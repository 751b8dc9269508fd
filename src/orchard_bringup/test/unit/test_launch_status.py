"""launch_status: the shell gets the required node's status from a launch."""
import os
import socket
import subprocess

from orchard_bringup.launch_status import EXIT_INTERRUPTED, EXIT_UNKNOWN, exit_status, node_of_process

NODES = os.path.join(os.path.dirname(__file__), "..", "..", "nodes")


def test_the_first_required_node_gives_the_status():
    deaths = [("tree_fusion-3", 1), ("mission-9", 2), ("playback-2", 0)]
    assert exit_status(deaths, {"mission", "playback"}) == 2
    assert exit_status([("mission-9", 0)], {"mission"}) == 0


def test_signals_unknown_codes_and_interruption():
    assert exit_status([("mission-9", -9)], {"mission"}) == 137
    assert exit_status([("mission-9", None)], {"mission"}) == EXIT_UNKNOWN
    assert exit_status([("yolo_detector-7", 1)], {"mission"}) == EXIT_INTERRUPTED
    assert exit_status([], {"mission"}) == EXIT_INTERRUPTED


def test_process_names_map_to_node_names():
    assert node_of_process("mission-9") == "mission"
    assert node_of_process("pcp-manager-12") == "pcp-manager"
    assert node_of_process("odd") == "odd"


def _free_port():
    with socket.socket() as s:
        s.bind(("", 0))
        return s.getsockname()[1]


def test_a_refused_playback_gives_status_2_at_the_shell(tmp_path):
    """A real launch (its own master): playback refuses a missing bag with status 2."""
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % _free_port(), ROS_LOG_DIR=str(tmp_path))
    rc = subprocess.call([os.path.join(NODES, "launch_status"), "orchard_bringup", "playback.launch",
                          "bag:=%s" % (tmp_path / "missing.bag"), "output:=%s" % (tmp_path / "out")],
                         env=env, timeout=120, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert rc == 2


def test_an_unknown_launch_file_is_status_2():
    rc = subprocess.call([os.path.join(NODES, "launch_status"), "orchard_bringup", "no_such.launch"],
                         timeout=60, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert rc == 2
