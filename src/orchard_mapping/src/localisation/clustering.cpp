// Euclidean clustering of the crown columns projected onto the ground plane (sec. 4.3: 0.2 m).
#include <algorithm>
#include <unordered_map>
#include <utility>

#include "localisation/spatial_index.h"
#include "localisation/stages.h"

namespace orchard_mapping
{
namespace localisation
{
Clusters clusterColumns(const std::vector<double>& cx, const std::vector<double>& cy, double tolerance)
{
  DisjointSets sets(cx.size());
  {
    const double tol = tolerance * (1.0 + 1e-9);
    PlaneGrid grid(cx, cy, tol);
    for (std::size_t k = 0; k < cx.size(); ++k)
      grid.forNear(cx[k], cy[k], tol, [&](std::size_t m) {
        if (m > k)
          sets.unite(k, m);
      });
  }
  std::unordered_map<std::size_t, std::vector<std::size_t>> clusters_map;
  for (std::size_t k = 0; k < cx.size(); ++k)
    clusters_map[sets.find(k)].push_back(k);
  Clusters out;
  for (auto& kv : clusters_map)
    out.members.push_back(std::move(kv.second));
  std::sort(out.members.begin(), out.members.end());  // deterministic order (by smallest column index)
  out.cluster_of.resize(cx.size());
  for (std::size_t c = 0; c < out.members.size(); ++c)
    for (std::size_t k : out.members[c])
      out.cluster_of[k] = c;
  return out;
}

}  // namespace localisation
}  // namespace orchard_mapping
