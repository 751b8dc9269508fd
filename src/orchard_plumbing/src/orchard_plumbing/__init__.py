"""The workspace's shared vocabulary (ROS-free cores): camera, transforms, points, parameters, files."""
