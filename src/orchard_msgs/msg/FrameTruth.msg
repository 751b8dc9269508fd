# Simulator ground truth for one colour frame (published on /sim/ground_truth/frame).
std_msgs/Header header           # same stamp and frame as /camera/color/image_raw
orchard_msgs/TreeBox[] trees     # every tree whose projection touches the image
