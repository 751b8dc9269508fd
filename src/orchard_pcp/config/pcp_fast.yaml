# The project's fast configuration (orchard_pcp::Config::fast(), bench_pcp): an overlay of
# config/pcp.yaml that gives the same accepted clusters and heights (within 1 cm), ~10x faster.
# Format of each comment: (type) what changes and why the answer does not.
order: crop_first       # (paper|crop_first) crop (grown by two voxel diagonals) before the voxel grid: the same voxels from ~3x fewer points
voxel:
  impl: fast            # (pcl|fast) radix-sorted voxel keys: the same voxels and centroids
outliers:
  impl: fast            # (pcl|fast) exact k nearest neighbours from a voxel hash: the same statistic, the same points removed
mls:
  impl: fast            # (pcl|fast) PCL's plane + weighted quadratic fit, neighbours from a voxel hash, vectorised
ground:
  impl: fast            # (pcl|fast) PCL's RANSAC (its samples, hypotheses, refit) with a vectorized inlier count: the same plane
cluster:
  search: grid          # (kdtree_sorted|kdtree|grid) union-find over a grid: exactly the connected components PCL finds
