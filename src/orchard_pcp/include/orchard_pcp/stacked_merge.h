// Beyond the paper: joins the clusters of one tree that Euclidean clustering split in height.
//
// Seen from the side, a leafy crown's visible surface is its front, 0.2-0.4 m nearer than the
// trunk that enters it from below: at the paper's 0.10 m tolerance (sec. 6) trunk and crown come out
// as two clusters, each "too short". Two clusters are one tree when they are stacked: their
// horizontal extents overlap across the view (the narrower one's centre inside the wider one),
// and they are within `gap` of each other in depth and in height.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "orchard_pcp/stages.h"

namespace orchard_pcp {

// Merges stacked clusters of `clusters` (indices into `objects`) in place; `up` is the unit vertical
// in the cloud's frame. Clusters with fewer than `min_points` points are left alone (noise).
// Returns the number of merges.
int mergeStackedClusters(const Cloud& objects, const Eigen::Vector3f& up, double gap, int min_points,
                         stages::Clusters& clusters);

}  // namespace orchard_pcp
