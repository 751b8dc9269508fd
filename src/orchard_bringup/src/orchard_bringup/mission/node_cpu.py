"""CPU seconds each process of the mission has used, from /proc (ROS-free).

The mission reports them per node beside the real-time factor (mission.json `mission.cpu_s`),
so that where the machine's time goes is measured in the same run.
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


def cpu_by_node(pids, proc="/proc"):
    """{node: CPU seconds} of {node: pid}; nodes sharing a process (nodelets) share its figure once,
    under the first name, and the others list that name."""
    out, seen = {}, {}
    for name in sorted(pids):
        pid = pids[name]
        if pid in seen:
            out[name] = "in %s" % seen[pid]
            continue
        seconds = process_cpu_seconds(pid, proc)
        if seconds is not None:
            out[name] = round(seconds, 2)
            seen[pid] = name
    return out
