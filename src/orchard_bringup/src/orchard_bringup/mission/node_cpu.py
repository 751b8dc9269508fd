"""CPU seconds and peak memory of each process of the mission, from /proc (ROS-free).

The mission reports them per node beside the real-time factor (mission.json `mission.cpu_s`,
`mission.peak_rss_mb`), so that where the machine's time and memory go is measured in the same run.
"""
import os

_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def process_cpu_seconds(pid, proc="/proc"):
    """User + system CPU seconds of process ``pid`` (its threads included), or None when it is gone
    or /proc cannot be read."""
    try:
        with open(os.path.join(proc, str(int(pid)), "stat")) as f:
            stat = f.read()
    except (OSError, ValueError):
        return None
    # Why after the last ')': the command name in parentheses may itself hold spaces or ')'.
    fields = stat[stat.rfind(")") + 2:].split()
    try:
        utime, stime = int(fields[11]), int(fields[12])
    except (IndexError, ValueError):
        return None
    return (utime + stime) / float(_CLK_TCK)


def process_peak_rss_mb(pid, proc="/proc"):
    """The largest resident memory process ``pid`` has had so far (VmHWM), in MiB, or None when it
    is gone or /proc cannot be read."""
    try:
        with open(os.path.join(proc, str(int(pid)), "status")) as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0     # kB
    except (OSError, ValueError, IndexError):
        return None
    return None


def _by_node(pids, figure, proc):
    """{node: figure(pid)} of {node: pid}; nodes sharing a process (nodelets) share its figure once,
    under the first name, and the others list that name."""
    out, seen = {}, {}
    for name in sorted(pids):
        pid = pids[name]
        if pid in seen:
            out[name] = "in %s" % seen[pid]
            continue
        value = figure(pid, proc)
        if value is not None:
            out[name] = round(value, 2)
            seen[pid] = name
    return out


def cpu_by_node(pids, proc="/proc"):
    """{node: CPU seconds} of {node: pid} (see _by_node for nodelets)."""
    return _by_node(pids, process_cpu_seconds, proc)


def peak_rss_by_node(pids, proc="/proc"):
    """{node: peak resident MiB} of {node: pid} (see _by_node for nodelets)."""
    return _by_node(pids, process_peak_rss_mb, proc)
