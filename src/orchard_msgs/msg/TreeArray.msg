# A set of trees, e.g. /sim/ground_truth/trees or /trees/map.
std_msgs/Header header           # frame of every Tree.position (normally "map")
orchard_msgs/Tree[] trees
