"""The services the playback calls: /tree_localisation/localise_trees and /tree_fusion/save."""
import rospy
import rosservice
from orchard_msgs.srv import LocaliseTrees

from ..errors import PlaybackError

LOCALISE_TREES = "/tree_localisation/localise_trees"
FUSION_SAVE = "/tree_fusion/save"


def localise_trees(timeout):
    """Calls /tree_localisation/localise_trees (once it exists, within ``timeout`` s); its response."""
    rospy.wait_for_service(LOCALISE_TREES, timeout=timeout)
    return rospy.ServiceProxy(LOCALISE_TREES, LocaliseTrees)()


def call_save(timeout):
    """Calls /tree_fusion/save (std_srvs/Trigger or Empty); PlaybackError when it is absent or fails."""
    try:
        rospy.wait_for_service(FUSION_SAVE, timeout=timeout)
    except rospy.ROSException:
        raise PlaybackError("service /tree_fusion/save is not available after %.0f s (save_timeout): is the "
                            "tree_fusion node in perception.launch running?" % timeout)
    cls = rosservice.get_service_class_by_name(FUSION_SAVE)
    res = rospy.ServiceProxy(FUSION_SAVE, cls)()
    if hasattr(res, "success") and not res.success:
        raise PlaybackError("/tree_fusion/save failed: %s" % getattr(res, "message", ""))


SAVE_ERRORS = (PlaybackError, rospy.ROSException, rospy.ServiceException)
