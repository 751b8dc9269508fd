"""The launch files of orchard_pcp parse and resolve (roslaunch's own check)."""
import glob
import os

import pytest

roslaunch = pytest.importorskip("roslaunch")
HERE = os.path.dirname(os.path.abspath(__file__))
PKG = os.path.abspath(os.path.join(HERE, "..", ".."))


def _have_package():
    import rospkg
    try:
        rospkg.RosPack().get_path("orchard_pcp")
        return True
    except rospkg.ResourceNotFound:
        return False


@pytest.mark.skipif(not _have_package(), reason="orchard_pcp is not on ROS_PACKAGE_PATH (source the workspace)")
@pytest.mark.parametrize("path", sorted(glob.glob(os.path.join(PKG, "launch", "*.launch"))
                                  + glob.glob(os.path.join(PKG, "test", "integration", "*.test"))))
def test_launch_file_checks(path):
    from roslaunch import rlutil
    assert rlutil.check_roslaunch(path) is None
