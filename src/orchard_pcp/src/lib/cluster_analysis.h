// One cluster's measurements and the cluster checks of the paper's section 6, and the
// measurements beyond it (height above the ground under the stem, trunk diameter, crown width).
// Private to the library: Pipeline::process runs it on every cluster.
#pragma once

#include "orchard_pcp/config.h"
#include "orchard_pcp/pipeline.h"

namespace orchard_pcp {

// Fills every measured field and the status of `cluster`, whose indices (into `objects`) are set,
// from the height axis, ground plane and ground points in `result`.
void analyseCluster(const Config& config, const Roi& roi, const Cloud& objects, const Result& result,
                    TreeCluster& cluster);

}  // namespace orchard_pcp
