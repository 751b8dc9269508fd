"""ROS side of the mission executive: the bag recorder and the ports the executive flies through."""
