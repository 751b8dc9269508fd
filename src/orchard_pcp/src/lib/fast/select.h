// Exact selection of the k nearest distances for the outlier statistic (kNN over voxel-hash
// candidates): a threshold searched with vectorized counts instead of a sort.
#pragma once

#include <vector>

#include "kernels.h"

namespace orchard_pcp {
namespace stages {
namespace fast {

// The `want` smallest of d[0..n) (n >= want) moved to buf[0..want); returns the largest of them.
// A threshold t is searched first (vectorized counts, starting from `guess`, the previous query's
// answer, which is updated) so that only a few values above the want-th remain to be dropped one
// by one.
float selectSmallestIn(const Kernels& kern, const float* d, int n, int want, float& guess, std::vector<float>& buf);

// selectSmallestIn on a prefilter: the values below a generous threshold (1.6 x the previous
// query's answer, squared: ~1.26 x in distance) are packed first, so that the threshold search
// runs on ~1.5 x `want` values instead of all candidates. When at least `want` values pass, the
// `want` smallest are all among them: the same answer.
float selectSmallest(const Kernels& kern, const float* d, int n, int want, float& guess, std::vector<float>& buf,
                     std::vector<float>& pre);

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
