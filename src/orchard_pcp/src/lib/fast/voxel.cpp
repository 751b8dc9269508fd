// The voxel grid of the fast configuration: pcl::VoxelGrid's voxels and float arithmetic, keys
// radix-sorted instead of std::sort: the same centroids in the same order.
#include <cmath>
#include <cstdint>
#include <limits>

#include "cell_grid.h"
#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace stages {

using fast::radixSortPairs;

void voxelGrid(const Cloud& in, double leaf, Cloud& out) {
  out.clear();
  out.header = in.header;
  out.height = 1;
  out.is_dense = true;
  if (in.empty()) {
    out.width = 0;
    return;
  }
  // pcl::VoxelGrid's arithmetic: float inverse leaf, floor(p * inv) - floor(min * inv).
  const float inv = 1.0f / static_cast<float>(leaf);
  Eigen::Array4f lo = Eigen::Array4f::Constant(std::numeric_limits<float>::max());
  Eigen::Array4f hi = Eigen::Array4f::Constant(std::numeric_limits<float>::lowest());
  for (const auto& p : in.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    lo = lo.min(p.getArray4fMap());
    hi = hi.max(p.getArray4fMap());
  }
  const std::int64_t dx = static_cast<std::int64_t>((hi[0] - lo[0]) * inv) + 1;
  const std::int64_t dy = static_cast<std::int64_t>((hi[1] - lo[1]) * inv) + 1;
  const std::int64_t dz = static_cast<std::int64_t>((hi[2] - lo[2]) * inv) + 1;
  if (dx * dy * dz > static_cast<std::int64_t>(std::numeric_limits<std::int32_t>::max())) {
    out = in;  // what PCL does when the indices would overflow
    return;
  }
  const int min0 = static_cast<int>(std::floor(lo[0] * inv));
  const int min1 = static_cast<int>(std::floor(lo[1] * inv));
  const int min2 = static_cast<int>(std::floor(lo[2] * inv));
  const int max0 = static_cast<int>(std::floor(hi[0] * inv));
  const int max1 = static_cast<int>(std::floor(hi[1] * inv));
  const std::uint32_t mul1 = static_cast<std::uint32_t>(max0 - min0 + 1);
  const std::uint32_t mul2 = mul1 * static_cast<std::uint32_t>(max1 - min1 + 1);
  std::vector<std::uint32_t> keys;
  std::vector<int> idx;
  keys.reserve(in.size());
  idx.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const auto& p = in[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const int i0 = static_cast<int>(std::floor(p.x * inv) - static_cast<float>(min0));
    const int i1 = static_cast<int>(std::floor(p.y * inv) - static_cast<float>(min1));
    const int i2 = static_cast<int>(std::floor(p.z * inv) - static_cast<float>(min2));
    keys.push_back(static_cast<std::uint32_t>(i0) + static_cast<std::uint32_t>(i1) * mul1 +
                   static_cast<std::uint32_t>(i2) * mul2);
    idx.push_back(static_cast<int>(i));
  }
  radixSortPairs(keys, idx);
  out.reserve(keys.size() / 2);
  for (std::size_t a = 0; a < keys.size();) {
    std::size_t b = a;
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    while (b < keys.size() && keys[b] == keys[a]) sum += in[idx[b++]].getVector3fMap();
    sum /= static_cast<float>(b - a);
    out.push_back(Point(sum.x(), sum.y(), sum.z()));
    a = b;
  }
  out.width = static_cast<std::uint32_t>(out.size());
}

}  // namespace stages
}  // namespace orchard_pcp
