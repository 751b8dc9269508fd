# All detections of one method on one frame.
std_msgs/Header header           # stamp and frame of the source image / cloud
orchard_msgs/TreeDetection[] detections
float64 processing_time          # wall time spent on this frame by the detector (s)
