"""The launches the playback starts (perception, the mapper) and its temporary files (ROS-free).

Each child is a ``roslaunch ... --wait`` process. A child that exits early is a failed playback
(``check``); at the end each gets SIGINT (roslaunch's own shutdown), then SIGTERM if it hangs.
"""
import os
import signal
import subprocess
import tempfile

from .errors import PlaybackError


class ChildProcesses:
    def __init__(self, log, stop_timeout=20.0, kill_timeout=10.0):
        self.log = log
        self.stop_timeout, self.kill_timeout = stop_timeout, kill_timeout
        self.children, self.temp_files = [], []

    def start(self, cmd):
        """Starts ``cmd`` + ``--wait`` (roslaunch waits for the master)."""
        self.log("info", "starting: %s" % " ".join(cmd))
        self.children.append(subprocess.Popen(cmd + ["--wait"]))

    def temp_file(self, text, prefix, suffix):
        """Path of a new file holding ``text``, removed by ``stop``."""
        fd, path = tempfile.mkstemp(prefix=prefix, suffix=suffix)
        with os.fdopen(fd, "w") as f:
            f.write(text)
        self.temp_files.append(path)
        return path

    def check(self):
        """PlaybackError naming the first child that has exited."""
        for p in self.children:
            if p.poll() is not None:
                raise PlaybackError("%s exited with status %s" % (" ".join(p.args[:3]), p.returncode))

    def stop(self):
        for p in self.children:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in self.children:
            try:
                p.wait(timeout=self.stop_timeout)
            except subprocess.TimeoutExpired:
                p.terminate()
                p.wait(timeout=self.kill_timeout)
        for f in self.temp_files:
            if os.path.exists(f):
                os.unlink(f)
