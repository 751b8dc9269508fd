"""OrchardScout's headless orchard simulator: ROS-free core (worlds, drone, D435i camera).

Nothing in this package imports rospy; the ROS wrapper lives in ``nodes/sim_node``.
"""
