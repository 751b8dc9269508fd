# Lets the unit tests import the ROS-free Python core without a built workspace.
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
