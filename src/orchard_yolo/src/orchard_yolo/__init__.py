"""orchard_yolo: YOLOv3 / YOLOv3-tiny tree detection (paper sections 7-8), ROS-free core; see README.md."""
