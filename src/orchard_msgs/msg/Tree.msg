# One apple tree: from the simulator's ground truth, from the map (paper section 4.3)
# or fused from perception (paper section 8). Unknown quantities are NaN, never 0.

uint32 id                        # tree id, unique within a world / map
int32 row                        # row index (0 = first row), -1 when unknown
geometry_msgs/Point position     # stem at ground level, in the header frame of the owning array (m)
float64 height                   # ground to highest point of the tree (m)
float64 trunk_diameter           # stem diameter 0.3 m above ground (m)
float64 crown_width              # widest horizontal extent of the crown (m)
uint32 n_views                   # number of detections averaged into this tree (0 for truth)
float64 height_sigma             # standard deviation of the height over those views (m)
