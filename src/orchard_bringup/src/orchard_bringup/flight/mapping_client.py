"""The flight client's calls to the mapping nodes (orchard_mapping): tree localisation, saving the
map and the map's occupied voxel centres. The localisation node's parameters are read and set
beside its service, so remapping the service moves them too."""
import numpy as np
import rosgraph.names
import rospy
from orchard_msgs.srv import LocaliseTrees, SaveMap
from sensor_msgs.msg import PointCloud2

from . import names
from .topics import Latest


def localiser_param(key):
    """The resolved name of a parameter of the tree localisation node: the namespace of its service
    (/tree_localisation/centre_method at the root namespace)."""
    service = rospy.resolve_name(names.LOCALISE_TREES)
    return rosgraph.names.ns_join(rosgraph.names.namespace(service), key)


def localise(centre_method, settle_time, name="[flight]"):
    rospy.set_param(localiser_param("centre_method"), centre_method)
    rospy.sleep(float(settle_time))  # the map is published periodically
    res = rospy.ServiceProxy(names.LOCALISE_TREES, LocaliseTrees)()
    if not res.success:
        raise RuntimeError("localise_trees failed: %s" % res.message)
    rospy.loginfo("%s localised (%s): %s", name, centre_method, res.message)
    return res


def save_map(filename, name="[flight]"):
    saved = rospy.ServiceProxy(names.SAVE_MAP, SaveMap)(filename)
    if not saved.success:
        rospy.logwarn("%s %s", name, saved.message)
    return saved.success


def ground_z_max():
    """Height below which the localisation removes the voxels as ground (the top view greys them)."""
    return rospy.get_param(localiser_param("ground_z"), 0.0) + rospy.get_param(localiser_param("ground_threshold"), 0.6)


def cloud_xyz(msg):
    """(N, 3) float array of a PointCloud2 with float32 x, y, z at offsets 0, 4, 8."""
    n = msg.width * msg.height
    if n == 0:
        return np.zeros((0, 3))
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(n, msg.point_step)
    return raw[:, :12].copy().view(np.float32).reshape(n, 3).astype(float)


def occupied_voxels(timeout=10.0):
    """Occupied voxel centres (N, 3) from the mapper's centres topic (empty when none came).

    Subscribed only for this call: the mapper builds its latched centres for a subscriber that
    connects, and none for a subscription kept between calls, which a large map makes costly."""
    latest = Latest(names.MAP_CENTRES, PointCloud2)
    try:
        msg = latest.wait(timeout)
    finally:
        latest.close()
    return cloud_xyz(msg) if msg is not None else np.zeros((0, 3))
