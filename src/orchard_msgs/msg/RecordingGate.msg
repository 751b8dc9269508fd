# The mission's recording gate (/mission/recording): frames stamped while `recording` is true
# are data-collection frames. header.stamp is the time of the switch (ROS time), so a
# bag replays the gate exactly: a subscriber compares it with each frame's stamp, never with the
# time the gate message happened to arrive.
Header header
bool recording
int32 tree_id      # the tree of the data-collection waypoint while recording, -1 otherwise
