"""The machine the figures were measured on: FPS only mean something with the CPU named."""
import os
import platform


def cpu_model():
    """The CPU model string from /proc/cpuinfo (Linux), else platform.processor(), else "unknown"."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def describe(perception_machine=None):
    """report.json's `machine`: where perception ran (perception.json's "machine" when given) and
    the host that built the report."""
    host_cpu = cpu_model()
    return {
        "cpu": perception_machine or host_cpu,
        "cpu_source": "perception.json" if perception_machine else "report host",
        "report_host": {"cpu": host_cpu, "cores": os.cpu_count(), "platform": platform.platform(),
                        "python": platform.python_version()},
    }
