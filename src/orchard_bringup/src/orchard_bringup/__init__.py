"""OrchardScout bringup: the mission executive's ROS-free parts and the report."""
