# Simulator ground truth for one tree in one camera frame.
uint32 tree_id
float32 x_min                    # box enclosing the whole tree, minor branches included, in
float32 y_min                    #   pixels of the colour image (clipped to the image)
float32 x_max
float32 y_max
bool fully_in_view               # the unclipped box lies inside the image
bool in_depth_range              # every point of the tree is within the depth range limit
float32 visible_fraction         # fraction of the tree's projected pixels not occluded
float64 distance                 # camera centre to the stem, horizontal (m)
float64 height                   # true tree height (m)
