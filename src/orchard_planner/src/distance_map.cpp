#include "orchard_planner/distance_map.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace orchard_planner
{
DistanceMap::DistanceMap() = default;
DistanceMap::~DistanceMap() = default;

double pointBoxDistance(const Vec3& p, const Vec3& c, double size)
{
  const double h = 0.5 * size;
  const double dx = std::max(std::fabs(p.x - c.x) - h, 0.0);
  const double dy = std::max(std::fabs(p.y - c.y) - h, 0.0);
  const double dz = std::max(std::fabs(p.z - c.z) - h, 0.0);
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

namespace
{
struct SubtreeState
{
  bool occupied = false;  // some voxel inside is occupied
  bool free = false;      // some voxel inside is known free
  bool complete = true;   // every voxel inside is known
};

SubtreeState classify(const octomap::OcTree& tree, const octomap::OcTreeNode* node)
{
  SubtreeState s;
  if (!tree.nodeHasChildren(node))
  {
    s.occupied = tree.isNodeOccupied(node);
    s.free = !s.occupied;
    return s;
  }
  for (unsigned i = 0; i < 8; ++i)
  {
    if (!tree.nodeChildExists(node, i))
    {
      s.complete = false;
      continue;
    }
    const SubtreeState c = classify(tree, tree.getNodeChild(node, i));
    s.occupied = s.occupied || c.occupied;
    s.free = s.free || c.free;
    s.complete = s.complete && c.complete;
  }
  return s;
}

std::size_t cellsFor(const Box3& box, double res)
{
  const double nx = std::floor((box.max.x - box.min.x) / res) + 2.0;
  const double ny = std::floor((box.max.y - box.min.y) / res) + 2.0;
  const double nz = std::floor((box.max.z - box.min.z) / res) + 2.0;
  const double n = nx * ny * nz;
  return n > 4e18 ? std::numeric_limits<std::size_t>::max() : static_cast<std::size_t>(n);
}

/// Squared distance transform of one line (Felzenszwalb & Huttenlocher's lower envelope of
/// parabolas): f[q] <- min_p (q - p)^2 + f[p], values >= inf ignored and the result capped at inf.
/// v, a (apex position and value) are scratch of n entries, z of n + 1.
void envelope(float* f, int n, float inf, int* v, float* a, float* z)
{
  int k = -1;
  for (int q = 0; q < n; ++q)
  {
    if (f[q] >= inf)
      continue;
    const float fq = f[q] + static_cast<float>(q) * q;
    float s = -std::numeric_limits<float>::infinity();
    while (k >= 0)
    {
      const int p = v[k];
      s = (fq - (a[k] + static_cast<float>(p) * p)) / (2.0f * static_cast<float>(q - p));
      if (s > z[k])
        break;
      --k;
    }
    if (k < 0)
      s = -std::numeric_limits<float>::infinity();
    ++k;
    v[k] = q;
    a[k] = f[q];
    z[k] = s;
    z[k + 1] = std::numeric_limits<float>::infinity();
  }
  if (k < 0)
    return;  // no obstacle within reach on this line
  k = 0;
  for (int q = 0; q < n; ++q)
  {
    while (z[k + 1] < static_cast<float>(q))
      ++k;
    const float d = static_cast<float>(q - v[k]) * static_cast<float>(q - v[k]) + a[k];
    f[q] = std::min(d, inf);
  }
}

/// envelope() on every line along one axis of an nx-wide grid: `outer` groups of lines
/// (outer_stride apart), nx lines per group, consecutive elements `stride` apart. Lines are
/// gathered 16 at a time so that every read and write touches whole cache lines.
void envelopePass(float* f, int n, std::size_t stride, int nx, int outer, std::size_t outer_stride, float inf)
{
  constexpr int kBatch = 16;
  std::vector<float> lines(static_cast<std::size_t>(kBatch) * n), z(static_cast<std::size_t>(n) + 1),
      a(static_cast<std::size_t>(n));
  std::vector<int> v(static_cast<std::size_t>(n));
  for (int o = 0; o < outer; ++o)
    for (int x0 = 0; x0 < nx; x0 += kBatch)
    {
      const int batch = std::min(kBatch, nx - x0);
      float* base = f + o * outer_stride + x0;
      for (int q = 0; q < n; ++q)
        for (int b = 0; b < batch; ++b)
          lines[static_cast<std::size_t>(b) * n + q] = base[q * stride + b];
      for (int b = 0; b < batch; ++b)
        envelope(&lines[static_cast<std::size_t>(b) * n], n, inf, v.data(), a.data(), z.data());
      for (int q = 0; q < n; ++q)
        for (int b = 0; b < batch; ++b)
          base[q * stride + b] = lines[static_cast<std::size_t>(b) * n + q];
    }
}
}  // namespace

std::unique_ptr<octomap::OcTree> coarsenTree(const octomap::OcTree& tree, int levels, bool unknown_as_occupied)
{
  if (levels <= 0)
    return std::unique_ptr<octomap::OcTree>(new octomap::OcTree(tree));
  const unsigned depth = tree.getTreeDepth();
  levels = std::min<int>(levels, static_cast<int>(depth) - 1);
  const unsigned max_depth = depth - static_cast<unsigned>(levels);
  const double coarse_res = tree.getResolution() * static_cast<double>(1u << levels);
  std::unique_ptr<octomap::OcTree> coarse(new octomap::OcTree(coarse_res));
  coarse->setOccupancyThres(tree.getOccupancyThres());
  const float occupied = coarse->getClampingThresMaxLog(), free = coarse->getClampingThresMinLog();
  if (tree.getRoot() == nullptr)
    return coarse;
  for (auto it = tree.begin_tree(max_depth), end = tree.end_tree(); it != end; ++it)
  {
    // Nodes at max_depth, and real leaves above it (pruned, larger than a coarse voxel).
    if (it.getDepth() < max_depth && tree.nodeHasChildren(&(*it)))
      continue;
    const SubtreeState s = classify(tree, &(*it));
    float value;
    if (s.occupied)
      value = occupied;
    else if (unknown_as_occupied)
      value = (s.complete && s.free) ? free : occupied;
    else if (s.free)
      value = free;
    else
      continue;
    const double size = it.getSize();
    const int n = std::max(1, static_cast<int>(std::lround(size / coarse_res)));
    const octomap::point3d c = it.getCoordinate();
    const double x0 = c.x() - 0.5 * size, y0 = c.y() - 0.5 * size, z0 = c.z() - 0.5 * size;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          coarse->setNodeValue(octomap::point3d(static_cast<float>(x0 + (i + 0.5) * coarse_res),
                                                static_cast<float>(y0 + (j + 0.5) * coarse_res),
                                                static_cast<float>(z0 + (k + 0.5) * coarse_res)),
                               value, true);
  }
  coarse->updateInnerOccupancy();
  return coarse;
}

std::string DistanceMap::build(const octomap::OcTree& tree, const Box3& query_box, const DistanceMapOptions& options)
{
  const auto t0 = std::chrono::steady_clock::now();
  reused_ = false;
  if (!(options.radius >= 0.0) || !std::isfinite(options.radius))
    return clear("distance map radius must be finite and >= 0");
  if (!(query_box.max.x > query_box.min.x && query_box.max.y > query_box.min.y && query_box.max.z > query_box.min.z))
    return clear("empty planning volume");
  if (tree.size() == 0)
    return clear("the map is empty");

  // Smallest coarsening whose box fits in max_cells.
  int levels = 0;
  double res = tree.getResolution();
  Box3 box;
  for (;; ++levels, res *= 2.0)
  {
    const double grow = options.radius + res;
    box = query_box;
    box.min.x -= grow, box.min.y -= grow, box.min.z -= grow;
    box.max.x += grow, box.max.y += grow, box.max.z += grow;
    if (cellsFor(box, res) <= options.max_cells)
      break;
    if (levels >= 8)
    {
      std::ostringstream s;
      s << "the planning volume needs more than " << options.max_cells
        << " distance map cells even at 256x the voxel size";
      return clear(s.str());
    }
  }
  std::unique_ptr<octomap::OcTree> coarse;
  if (levels > 0)
    coarse = coarsenTree(tree, levels, options.unknown_as_occupied);
  const octomap::OcTree& source = coarse ? *coarse : tree;
  octomap::OcTreeKey key_min, key_max;
  if (!source.coordToKeyChecked(box.min.x, box.min.y, box.min.z, key_min) ||
      !source.coordToKeyChecked(box.max.x, box.max.y, box.max.z, key_max))
    return clear("the planning volume is outside the octree's coordinate range");

  const double max_distance = options.radius + 3.0 * source.getResolution();
  const int size[3] = { key_max[0] - key_min[0] + 1, key_max[1] - key_min[1] + 1, key_max[2] - key_min[2] + 1 };
  double origin[3];
  for (int a = 0; a < 3; ++a)
    origin[a] = source.keyToCoord(key_min[a]) - 0.5 * source.getResolution();
  const bool same_geometry = ready() && levels == coarsening_ && source.getResolution() == resolution_ &&
                             max_distance == max_distance_ && std::equal(size, size + 3, size_) &&
                             std::equal(origin, origin + 3, origin_) &&
                             options.unknown_as_occupied == unknown_as_occupied_;
  map_resolution_ = tree.getResolution();
  coarsening_ = levels;
  resolution_ = source.getResolution();
  half_diagonal_ = 0.5 * std::sqrt(3.0) * resolution_;
  max_distance_ = max_distance;
  unknown_as_occupied_ = options.unknown_as_occupied;
  std::copy(size, size + 3, size_);
  std::copy(origin, origin + 3, origin_);
  box_ = box;
  query_box_ = query_box;

  std::vector<std::uint64_t> bits;
  rasterise(source, options.unknown_as_occupied, &bits);
  if (same_geometry && bits == obstacles_)
    reused_ = true;  // the same obstacles: the distance transform stands
  else
  {
    obstacles_.swap(bits);
    transform();
    ++revision_;
  }
  build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return "";
}

std::string DistanceMap::clear(const std::string& why)
{
  distance_.clear();
  obstacles_.clear();
  ++revision_;
  return why;
}

void DistanceMap::rasterise(const octomap::OcTree& tree, bool unknown_as_occupied, std::vector<std::uint64_t>* bits) const
{
  const std::size_t cells = static_cast<std::size_t>(size_[0]) * size_[1] * size_[2];
  // With unknown_as_occupied every cell starts as an obstacle and the known free leaves clear it.
  bits->assign((cells + 63) / 64, unknown_as_occupied ? ~std::uint64_t(0) : 0);
  const octomap::OcTreeKey key_min = tree.coordToKey(origin_[0] + 0.5 * resolution_, origin_[1] + 0.5 * resolution_,
                                                     origin_[2] + 0.5 * resolution_);
  const unsigned depth = tree.getTreeDepth();
  const octomap::point3d bbx_min(static_cast<float>(box_.min.x), static_cast<float>(box_.min.y),
                                 static_cast<float>(box_.min.z));
  const octomap::point3d bbx_max(static_cast<float>(box_.max.x), static_cast<float>(box_.max.y),
                                 static_cast<float>(box_.max.z));
  for (auto it = tree.begin_leafs_bbx(bbx_min, bbx_max), end = tree.end_leafs_bbx(); it != end; ++it)
  {
    const bool occupied = tree.isNodeOccupied(*it);
    if (occupied == unknown_as_occupied)
      continue;  // nothing to change: obstacle on an empty start, or obstacle on an all-obstacle start
    const int n = 1 << (depth - it.getDepth());
    const octomap::OcTreeKey key = it.getIndexKey();
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::max(0, static_cast<int>(key[a]) - static_cast<int>(key_min[a]));
      hi[a] = std::min(size_[a], static_cast<int>(key[a]) - static_cast<int>(key_min[a]) + n);
    }
    for (int k = lo[2]; k < hi[2]; ++k)
      for (int j = lo[1]; j < hi[1]; ++j)
        for (int i = lo[0]; i < hi[0]; ++i)
        {
          const std::size_t c = index(i, j, k);
          if (occupied)
            (*bits)[c >> 6] |= std::uint64_t(1) << (c & 63);
          else
            (*bits)[c >> 6] &= ~(std::uint64_t(1) << (c & 63));
        }
  }
  if (unknown_as_occupied && cells % 64 != 0)
    bits->back() &= (std::uint64_t(1) << (cells % 64)) - 1;  // keep the padding bits equal between builds
}

void DistanceMap::transform()
{
  const int nx = size_[0], ny = size_[1], nz = size_[2];
  const int cap = static_cast<int>(std::ceil(max_distance_ / resolution_)) + 1;  // cells
  const float inf = static_cast<float>(cap) * cap;
  distance_.assign(static_cast<std::size_t>(nx) * ny * nz, inf);
  // x: the distance to the nearest obstacle in the row (two sweeps), squared.
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
    {
      float* row = &distance_[index(0, j, k)];
      const std::size_t first = index(0, j, k);
      int gap = cap;
      for (int i = 0; i < nx; ++i)
      {
        gap = isObstacle(first + i) ? 0 : std::min(gap + 1, cap);
        row[i] = static_cast<float>(gap) * gap;
      }
      gap = cap;
      for (int i = nx - 1; i >= 0; --i)
      {
        gap = isObstacle(first + i) ? 0 : std::min(gap + 1, cap);
        row[i] = std::min(row[i], static_cast<float>(gap) * gap);
      }
    }
  // y, then z: lower envelopes of parabolas.
  envelopePass(distance_.data(), ny, nx, nx, nz, static_cast<std::size_t>(nx) * ny, inf);
  envelopePass(distance_.data(), nz, static_cast<std::size_t>(nx) * ny, nx, ny, nx, inf);
  const float res = static_cast<float>(resolution_), max_distance = static_cast<float>(max_distance_);
  for (float& d : distance_)
    d = std::min(std::sqrt(d) * res, max_distance);
}

double DistanceMap::clearance(const Vec3& p) const
{
  if (!ready() || !box_.contains(p))
    return -std::numeric_limits<double>::infinity();
  const int i = cellOf(p.x, 0), j = cellOf(p.y, 1), k = cellOf(p.z, 2);
  if (i < 0 || j < 0 || k < 0 || i >= size_[0] || j >= size_[1] || k >= size_[2])
    return -std::numeric_limits<double>::infinity();
  const double d = distance_[index(i, j, k)];
  const double ex = p.x - cellCentre(i, 0), ey = p.y - cellCentre(j, 1), ez = p.z - cellCentre(k, 2);
  return d - std::sqrt(ex * ex + ey * ey + ez * ez) - half_diagonal_;
}

bool DistanceMap::isFree(const Vec3& p, double r) const
{
  if (!ready() || !query_box_.contains(p))
    return false;
  if (clearance(p) > r)
    return true;
  return nearestWithin(p, r, true) > r;
}

double DistanceMap::distanceWithin(const Vec3& p, double reach) const
{
  if (!ready() || !query_box_.contains(p))
    return -std::numeric_limits<double>::infinity();
  const double bound = clearance(p);
  if (bound >= reach)
    return bound;
  return std::min(nearestWithin(p, reach, false), reach);
}

double DistanceMap::nearestWithin(const Vec3& p, double r, bool stop_at_first) const
{
  // Every obstacle voxel whose cube meets the sphere: slice by slice in z, row by row in y, and
  // along each row's chord in x a scan of the obstacle bits 64 at a time (most words are empty).
  // The distance map's box covers the query box grown by the largest radius + one voxel, so
  // none is missed.
  const double h = 0.5 * resolution_;
  double nearest = std::numeric_limits<double>::infinity();
  const int k0 = std::max(cellOf(p.z - r, 2), 0), k1 = std::min(cellOf(p.z + r, 2), size_[2] - 1);
  for (int k = k0; k <= k1; ++k)
  {
    const double dz = std::max(std::fabs(p.z - cellCentre(k, 2)) - h, 0.0);
    const double rest_z = r * r - dz * dz;
    if (rest_z < 0.0)
      continue;
    const double ry = std::sqrt(rest_z);
    const int j0 = std::max(cellOf(p.y - ry, 1), 0), j1 = std::min(cellOf(p.y + ry, 1), size_[1] - 1);
    for (int j = j0; j <= j1; ++j)
    {
      const double dy = std::max(std::fabs(p.y - cellCentre(j, 1)) - h, 0.0);
      const double rest_y = rest_z - dy * dy;
      if (rest_y < 0.0)
        continue;
      const double rx = std::sqrt(rest_y);
      const int i0 = std::max(cellOf(p.x - rx, 0), 0), i1 = std::min(cellOf(p.x + rx, 0), size_[0] - 1);
      if (i1 < i0)
        continue;
      const std::size_t first = index(i0, j, k), last = index(i1, j, k);
      for (std::size_t w = first >> 6; w <= (last >> 6); ++w)
      {
        std::uint64_t bits = obstacles_[w];
        if (w == (first >> 6))
          bits &= ~std::uint64_t(0) << (first & 63);
        if (w == (last >> 6) && (last & 63) != 63)
          bits &= (std::uint64_t(1) << ((last & 63) + 1)) - 1;
        for (; bits != 0; bits &= bits - 1)
        {
          const std::size_t cell = (w << 6) + static_cast<std::size_t>(__builtin_ctzll(bits));
          const int i = i0 + static_cast<int>(cell - first);
          const double dx = std::max(std::fabs(p.x - cellCentre(i, 0)) - h, 0.0);
          const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
          if (d < nearest)
            nearest = d;
          if (stop_at_first && d <= r)
            return d;
        }
      }
    }
  }
  return nearest;
}

}  // namespace orchard_planner
