"""A node's private parameters read into its table at start (the ROS side of params.py).

A misspelt key, a wrong type or a value out of range is logged fatally, naming the parameter, and
the node exits with status 2 before it subscribes or publishes anything.
"""
from .params import ConfigError, read_params

EXIT_BAD_PARAMETER = 2


def read_private_params(table, node_name, ignore=()):
    """read_params(table, rospy.get_param("~", {})) or a fatal log and SystemExit(2)."""
    import rospy
    try:
        return read_params(table, rospy.get_param("~", {}), prefix="~", ignore=ignore)
    except ConfigError as exc:
        fail_bad_parameter(node_name, exc)


def fail_bad_parameter(node_name, error):
    """Log a parameter error fatally and exit with status 2 (for readers beside read_private_params)."""
    import rospy
    rospy.logfatal("[%s] %s", node_name, error)
    raise SystemExit(EXIT_BAD_PARAMETER)
