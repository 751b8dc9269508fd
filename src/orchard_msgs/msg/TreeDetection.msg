# One tree detection in one frame, by one method.
string METHOD_PCP = pcp
string METHOD_YOLOV3 = yolov3
string METHOD_YOLOV3_TINY = yolov3-tiny
string METHOD_FUSED = fused

string method                    # one of the METHOD_* constants
float32 confidence               # detector score in [0, 1]; 1 for PCP clusters that pass every check
geometry_msgs/Point position     # tree centre in the header frame of the owning array (m)
float64 height                   # estimated tree height (m), NaN when not measured
float64 width                    # estimated crown width (m), NaN when not measured
float64 trunk_diameter           # estimated trunk diameter (m), NaN when not measured
float64 distance                 # distance from the camera to the tree (m), NaN when unknown
# 2D box in pixels of the source image (image-based methods; all zero otherwise), in pixel-edge
# coordinates: a box covering columns c0..c1 and rows r0..r1 has x_min = c0, x_max = c1 + 1,
# y_min = r0, y_max = r1 + 1 (the centre of pixel (col, row) is at (col + 0.5, row + 0.5) here;
# image_geometry's pixel-centre coordinates are 0.5 less: orchard_plumbing.camera)
float32 box_x_min
float32 box_y_min
float32 box_x_max
float32 box_y_max
uint32 point_count               # points in the cluster (PCP), 0 otherwise
int32 tree_id                    # associated map / truth tree, -1 when not associated
