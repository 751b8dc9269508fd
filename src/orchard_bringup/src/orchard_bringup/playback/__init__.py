"""ROS-free core of ``playback.launch``: rosbag inspection, layout detection, the fixed camera pose
used when a bag has no /tf, image decompression and the deterministic frame-by-frame stepping.

nodes/playback is the thin shell that reads parameters, publishes and subscribes.
"""
