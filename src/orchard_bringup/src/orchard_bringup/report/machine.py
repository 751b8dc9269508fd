"""The machine the figures were measured on: FPS only mean something with the CPU named."""
import os
import platform

from orchard_plumbing.cpu import cpu_name


def describe(perception_machine=None):
    """report.json's `machine`: where perception ran (perception.json's "machine" when given) and
    the host that built the report."""
    host_cpu = cpu_name()
    return {
        "cpu": perception_machine or host_cpu,
        "cpu_source": "perception.json" if perception_machine else "report host",
        "report_host": {"cpu": host_cpu, "cores": os.cpu_count(), "platform": platform.platform(),
                        "python": platform.python_version()},
    }
