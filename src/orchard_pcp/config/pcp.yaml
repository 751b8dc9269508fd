# orchard_pcp: the paper's point cloud pipeline (sec. 6, fig. 6) - every key with its default.
# The defaults equal orchard_pcp::Config's (checked by test_pcp_core ConfigFile.MatchesDefaults).
# Unknown keys and out-of-range values are refused at start, naming the key and its range.
# Format of each comment: (type, unit, range) meaning - paper section.
# Frame: the cloud's optical frame (x right, y down, z forward), e.g. camera_depth_optical_frame.

order: paper                  # (paper|crop_first) paper = fig. 6: NaN removal, voxel grid, ROI crop; crop_first = NaN removal + ROI crop grown by two voxel diagonals in one pass, voxel grid, exact crop (the same voxels, from ~3x fewer points) - sec. 6
range_max: 10.0               # (double, m, (0, 1000]) points farther from the camera are dropped with the NaNs, before the voxel grid: no
                              #   D435i depth is data beyond ~10 m, and saturated pixels (65.535 m) overflow the voxel index - sec. 6

voxel:
  enabled: true               # (bool) voxel-grid downsampling - sec. 6
  leaf_size: 0.02             # (double, m, [0.001, 0.5]) voxel edge; the paper gives no value (chosen on a tuning world, README) - sec. 6
  impl: pcl                   # (pcl|fast) pcl::VoxelGrid, or radix-sorted voxel keys (the same voxels and centroids)

roi:
  shape: frustum              # (frustum|box) region of interest around the image centre - sec. 6
  half_angle_x_deg: 25.0      # (double, deg, (0, 89]) frustum: left/right of the optical axis - sec. 6
  half_angle_y_deg: 29.0      # (double, deg, (0, 89]) frustum: above/below the axis = the D435i's +-29 deg: a tree cut by the image edge is
                              #   partial; 26 deg left the 2.5-2.6 m trees of the default world no stand-off within a 4 m lane - sec. 6
  z_min: 0.2                  # (double, m, [0, 50]) frustum: nearest depth
  z_max: 3.5                  # (double, m, (z_min, 100]) frustum: farthest depth; beyond the 3 m depth range (sec. 9) so it is no boundary
  x_min: -1.0                 # (double, m, [-100, 100]) box (shape: box): optical x from
  x_max: 1.0                  # (double, m, (x_min, 100]) box: optical x to
  y_min: -2.0                 # (double, m, [-100, 100]) box: optical y from
  y_max: 2.0                  # (double, m, (y_min, 100]) box: optical y to
  box_z_min: 0.2              # (double, m, [0, 100]) box: depth from
  box_z_max: 3.5              # (double, m, (box_z_min, 100]) box: depth to

outliers:
  enabled: true               # (bool) statistical outlier removal - sec. 6
  mean_k: 50                  # (int, -, [1, 1000]) neighbours of the mean distance: "50 neighbouring points" - sec. 6
  stddev_mul: 1.0             # (double, -, [0, 100]) removed beyond mean + 1 standard deviation - sec. 6
  impl: pcl                   # (pcl|fast) pcl::StatisticalOutlierRemoval (k-d tree), or exact k nearest neighbours from a voxel hash (the same statistic)

mls:
  enabled: true               # (bool) Moving Least Squares resampling "to improve the smoothness" - sec. 6
  search_radius: 0.05         # (double, m, (0, 1]) MLS neighbourhood; the paper gives no value (2.5 leaf sizes)
  polynomial_order: 2         # (int, -, [0, 3]) fitted polynomial (PCL's default 2; 0 and 1 project on the local plane); impl fast: [0, 2]
  impl: pcl                   # (pcl|fast) pcl::MovingLeastSquares, or the same projection (plane, Gaussian-weighted quadratic fit) with neighbours from a voxel hash

ground:
  enabled: true               # (bool) RANSAC removal of the biggest plane, "assumed to be the ground plane" - sec. 6
  distance_threshold: 0.05    # (double, m, (0, 1]) RANSAC inlier distance; the paper gives no value - sec. 6
  max_iterations: 1000        # (int, -, [1, 1000000]) RANSAC iterations at most
  probability: 0.99           # (double, -, (0, 1)) RANSAC: probability of drawing one outlier-free sample
  min_inliers: 100            # (int, -, [0, 1e9]) a plane with fewer inliers is not removed (no ground in view)
  clearance: 0.0              # (double, m, [0, 1]) points less than this above the plane are removed with it: a drip line, clods and grass tufts that RANSAC's threshold keeps join every stem of a row into one cluster (0 = the paper) - beyond the paper
  max_tilt_deg: 45.0          # (double, deg, [0, 90]) a plane whose normal is farther from up (the height axis) is not removed, with a warning: with the ground out of view RANSAC's largest plane is the front of the trees - beyond the paper
  impl: pcl                   # (pcl|fast) pcl::SACSegmentation, or the same RANSAC (PCL's samples, hypotheses and refit) with a vectorized inlier count

cluster:
  tolerance: 0.10             # (double, m, (0, 2]) Euclidean cluster tolerance: "fixed distance threshold of 0.1 m" - sec. 6
  merge_stacked: false        # (bool) join clusters stacked in height: a trunk under the front of a leafy crown, split by the
                              #   tolerance, is one tree (overlap across the view, within merge_gap in height and depth) - beyond the paper
  merge_gap: 0.30             # (double, m, (0, 2]) stacked clusters this close in height and in depth are one tree
  search: kdtree_sorted       # (kdtree_sorted|kdtree|grid) PCL's default sorted k-d tree, unsorted k-d tree, or grid union-find: all give the same clusters

checks:
  min_points: 250             # (int, -, [1, 1e9]) "only clusters that have at least 250 points" - sec. 6
  boundary_margin: 0.05       # (double, m, [0, 1]) a point "closer than 5 cm to the ROI boundary" makes the cluster partial - sec. 6
  min_height: 1.25            # (double, m, [0, 20]) "the cluster has to be taller than 1.25 m" - sec. 6
  taller_than_wide: true      # (bool) "while also being taller than it is wide" - sec. 6

height:
  offset: 0.30                # (double, m, [-1, 2]) "lengthened by 30 cm to compensate for the RANSAC procedure" (reference: offset) - sec. 6
  axis: camera_y              # (camera_y|gravity) camera_y = "max and min Y coordinate" (sec. 6); gravity = world up from tf (or pitch_deg): a tilted camera measures true height - beyond the paper
  pitch_deg: 0.0              # (double, deg, [-90, 90]) camera pitch (+ = looking down) for axis gravity when no pose is known - beyond the paper
  reference: offset           # (offset|plane|local) offset = extent + offset (sec. 6); plane = top above the RANSAC plane at the stem; local = top above the median ground point near the stem - beyond the paper
  ground_radius: 0.5          # (double, m, (0, 5]) reference local: ground points this close (horizontally) to the stem
  ground_min_points: 20       # (int, -, [1, 1e6]) reference local: fewer ground points there = use the plane

measure:
  trunk: true                 # (bool) estimate the trunk diameter (orchard_msgs/Tree.trunk_diameter) - beyond the paper (sec. 10: further research)
  trunk_height: 0.30          # (double, m, (0, 3]) above the ground, where the stem is measured (as the simulator's truth)
  trunk_band: 0.10            # (double, m, (0, 1]) thickness of the measured slice
  trunk_gap: 0.03             # (double, m, (0, 1]) a horizontal gap this wide separates the stem from vegetation in the slice
  trunk_min_points: 5         # (int, -, [1, 1e6]) points needed in the slice
  trunk_bands: 7              # (int, -, [1, 50]) slices half a trunk_band apart from trunk_height up the stem; the lowest that agrees
                              #   with their median is measured (ground vegetation widens the low ones, scaffolds the high ones)
  trunk_agreement: 0.10       # (double, -, (0, 1]) relative: a slice this close to the slices' median diameter is the stem
  crown: true                 # (bool) estimate the crown width (twice the widest reach from the stem) - beyond the paper
  crown_reach: horizontal     # (across | horizontal) that reach across the view (one side's silhouette) or in any horizontal direction (the near side's depth too, as orchard_sim's truth) - beyond the paper
  stem_depth: 0.30            # (double, m, (0, 2]) the bottom of the cluster that locates the stem
  trunk_views: true           # (bool) also measure the stem of a cluster not seen whole (a close view of a trunk, the crown cut off), where its base reaches the ground, it rises a band above its bands (no clump of grass) and its bands are in view: a diameter without a height - beyond the paper
  trunk_view_min_points: 60   # (int, -, [1, 1e9]) points a cluster needs to be measured as a stem alone
