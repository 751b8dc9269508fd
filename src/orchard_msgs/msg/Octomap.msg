# An OctoMap, with the field layout of octomap_msgs/Octomap (not packaged in Debian),
# so that octomap_msgs conversion code applies unchanged.
std_msgs/Header header
bool binary                      # true: binary (occupancy only) stream; false: full .ot stream
string id                        # octree class id, e.g. "OcTree"
float64 resolution               # voxel edge length (m)
int8[] data                      # serialized tree (octomap::OcTree::writeBinaryData / write)
