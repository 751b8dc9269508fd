"""ROS side of the playback: publishers, subscribers and service calls that nodes/playback wires
to the ROS-free core (the modules of orchard_bringup.playback)."""
