"""The exit status a shell gets from a launch: its required node's.

`roslaunch` exits 0 whatever its nodes did, so a script cannot tell a finished mission from one
refused for a bad parameter. `rosrun orchard_bringup launch_status PACKAGE FILE.launch ARGS`
runs the launch and exits with the status of the first required node that ended (the node's own
code; 128 + N for a node killed by signal N; 130 when the launch was interrupted first).
"""
import signal

EXIT_LAUNCH_ERROR = 2        # the launch file or its arguments were refused before any node ran
EXIT_INTERRUPTED = 128 + signal.SIGINT
EXIT_UNKNOWN = 1             # a required node ended without an exit code roslaunch could read


def node_of_process(process_name):
    """roslaunch names a node's process NAME-N: the node's name."""
    head, sep, tail = process_name.rpartition("-")
    return head if sep and tail.isdigit() else process_name


def exit_status(deaths, required):
    """Status for ``deaths`` ([(process name, exit code or None)] in order) given the ``required``
    node names: the first required node's code; EXIT_INTERRUPTED when none of them ended."""
    for process, code in deaths:
        if node_of_process(process) not in required:
            continue
        if code is None:
            return EXIT_UNKNOWN
        return 128 - code if code < 0 else code    # Popen: -N = killed by signal N
    return EXIT_INTERRUPTED
