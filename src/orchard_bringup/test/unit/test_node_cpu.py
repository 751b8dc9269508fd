"""CPU seconds and peak memory per node from /proc."""
import os

from orchard_bringup.mission.node_cpu import cpu_by_node, peak_rss_by_node, process_cpu_seconds, process_peak_rss_mb


def test_this_process_has_used_some_cpu_and_a_missing_one_none():
    sum(i * i for i in range(200000))                     # burn a little
    assert process_cpu_seconds(os.getpid()) > 0
    assert process_cpu_seconds(2 ** 30) is None


def test_a_command_name_with_spaces_and_parentheses_parses(tmp_path):
    (tmp_path / "42").mkdir()
    # pid (comm) state ppid ... utime=250 stime=50 at fields 14 and 15
    rest = "S 1 1 1 0 -1 4194304 100 0 0 0 250 50 0 0 20 0 1 0 100 0 0"
    (tmp_path / "42" / "stat").write_text("42 (my (odd) node) %s\n" % rest)
    tick = os.sysconf("SC_CLK_TCK")
    assert process_cpu_seconds(42, proc=str(tmp_path)) == (250 + 50) / tick


def test_nodes_of_one_process_are_counted_once():
    pid = os.getpid()
    out = cpu_by_node({"/a_manager": pid, "/b_nodelet": pid, "/gone": 2 ** 30})
    assert isinstance(out["/a_manager"], float) and out["/b_nodelet"] == "in /a_manager"
    assert "/gone" not in out


def test_peak_memory_of_this_process_and_of_a_fake_status(tmp_path):
    assert process_peak_rss_mb(os.getpid()) > 1.0            # a Python interpreter holds megabytes
    assert process_peak_rss_mb(2 ** 30) is None
    (tmp_path / "7").mkdir()
    (tmp_path / "7" / "status").write_text("Name:\tsim\nVmPeak:\t 900000 kB\nVmHWM:\t  204800 kB\n")
    assert process_peak_rss_mb(7, proc=str(tmp_path)) == 200.0
    (tmp_path / "8").mkdir()
    (tmp_path / "8" / "status").write_text("Name:\tkernel thread\n")
    assert process_peak_rss_mb(8, proc=str(tmp_path)) is None
    out = peak_rss_by_node({"/sim": 7, "/sim_nodelet": 7}, proc=str(tmp_path))
    assert out == {"/sim": 200.0, "/sim_nodelet": "in /sim"}
