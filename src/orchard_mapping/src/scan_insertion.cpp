#include "orchard_mapping/scan_insertion.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace orchard_mapping
{
std::string InsertionConfig::validate() const
{
  if (!std::isfinite(max_range))
  {
    std::ostringstream s;
    s << "sensor_model/max_range = " << max_range << " m is not finite (<= 0 = unlimited)";
    return s.str();
  }
  return "";
}

// ---- KeySet ------------------------------------------------------------------------------------
constexpr std::uint64_t LocalVoxelSet::kMaxBits;
constexpr std::uint64_t KeySet::kEmpty;
KeySet::KeySet()
{
  table_.assign(1u << 12, kEmpty);
  mask_ = table_.size() - 1;
  shift_ = 64 - 12;
}

void KeySet::clear()
{
  // Only the used slots are dirty: clearing them is cheaper than a full fill for sparse use.
  if (keys_.size() * 8 < table_.size())
  {
    for (std::uint64_t p : keys_)
    {
      std::size_t i = slot(p);
      while (table_[i] != p)
        i = (i + 1) & mask_;
      table_[i] = kEmpty;
    }
    // Every key is removed, so a probe that walks over an already emptied slot still finds its key.
  }
  else
  {
    std::fill(table_.begin(), table_.end(), kEmpty);
  }
  keys_.clear();
  size_ = 0;
}

void KeySet::grow()
{
  std::vector<std::uint64_t> keys;
  keys.swap(keys_);
  table_.assign(table_.size() * 2, kEmpty);
  mask_ = table_.size() - 1;
  --shift_;
  size_ = 0;
  keys_.reserve(keys.size() * 2);
  for (std::uint64_t p : keys)
    insert(p);
}

// ---- Morton codes ------------------------------------------------------------------------------
namespace
{
inline std::uint64_t spread3(std::uint64_t v)  // 16 bits -> every third bit of 48
{
  v &= 0xffff;
  v = (v | (v << 16)) & 0x0000ff0000ffull;
  v = (v | (v << 8)) & 0x00f00f00f00full;
  v = (v | (v << 4)) & 0x0c30c30c30c3ull;
  v = (v | (v << 2)) & 0x249249249249ull;
  return v;
}
inline std::uint64_t compact3(std::uint64_t v)
{
  v &= 0x249249249249ull;
  v = (v | (v >> 2)) & 0x0c30c30c30c3ull;
  v = (v | (v >> 4)) & 0x00f00f00f00full;
  v = (v | (v >> 8)) & 0x0000ff0000ffull;
  v = (v | (v >> 16)) & 0xffff;
  return v;
}

// LSD radix sort of the updates by their 48-bit Morton code, 8 bits per pass.
void radixSort(std::vector<KeyUpdate>& v, std::vector<KeyUpdate>& tmp)
{
  const std::size_t n = v.size();
  if (n < 256)
  {
    std::sort(v.begin(), v.end(), [](const KeyUpdate& a, const KeyUpdate& b) { return a.morton < b.morton; });
    return;
  }
  tmp.resize(n);
  std::uint64_t all_or = 0;
  for (const auto& u : v)
    all_or |= u.morton;
  for (unsigned shift = 0; shift < 48; shift += 8)
  {
    if (((all_or >> shift) & 0xff) == 0)
      continue;  // every code has zeros here: the pass would not move anything
    std::size_t count[257] = { 0 };
    for (const auto& u : v)
      ++count[((u.morton >> shift) & 0xff) + 1];
    for (int i = 0; i < 256; ++i)
      count[i + 1] += count[i];
    for (const auto& u : v)
      tmp[count[(u.morton >> shift) & 0xff]++] = u;
    v.swap(tmp);
  }
}

struct BatchContext
{
  octomap::OcTree& tree;
  float clamp_min, clamp_max;
  unsigned depth;
};

// Mirrors OccupancyOcTreeBase::updateNodeRecurs (non-lazy) for a whole sorted key range at once.
void updateRange(BatchContext& ctx, octomap::OcTreeNode* node, bool node_just_created, const KeyUpdate* begin,
                 const KeyUpdate* end, unsigned depth)
{
  octomap::OcTree& tree = ctx.tree;
  if (depth == ctx.depth)
  {
    // Keys are distinct: exactly one update reaches a leaf.
    tree.updateNodeLogOdds(node, begin->log_odds);
    return;
  }
  if (!node_just_created && !tree.nodeHasChildren(node))
  {
    // A leaf above full depth (a pruned node): OcTree::updateNode's early abort skips every update
    // that cannot change it (already clamped in the update's direction).
    const float lo = node->getLogOdds();
    bool all_hits = true, all_misses = true;
    for (const KeyUpdate* u = begin; u != end && (all_hits || all_misses); ++u)
    {
      all_hits &= u->log_odds >= 0.0f;
      all_misses &= u->log_odds <= 0.0f;
    }
    if ((all_hits && lo >= ctx.clamp_max) || (all_misses && lo <= ctx.clamp_min))
      return;
  }
  const unsigned shift = 3 * (ctx.depth - 1 - depth);
  for (const KeyUpdate* p = begin; p != end;)
  {
    const unsigned idx = static_cast<unsigned>((p->morton >> shift) & 7);
    const KeyUpdate* q = p + 1;
    while (q != end && static_cast<unsigned>((q->morton >> shift) & 7) == idx)
      ++q;
    bool created = false;
    if (!tree.nodeChildExists(node, idx))
    {
      if (!tree.nodeHasChildren(node) && !node_just_created)
        tree.expandNode(node);  // pruned node: its 8 children inherit its value
      else
      {
        tree.createNodeChild(node, idx);
        created = true;
      }
    }
    updateRange(ctx, tree.getNodeChild(node, idx), created, p, q, depth + 1);
    p = q;
  }
  if (!tree.pruneNode(node))
    node->updateOccupancyChildren();
}
}  // namespace

std::uint64_t mortonCode(const octomap::OcTreeKey& key)
{
  return spread3(key[0]) | (spread3(key[1]) << 1) | (spread3(key[2]) << 2);
}

octomap::OcTreeKey mortonDecode(std::uint64_t code)
{
  return octomap::OcTreeKey(static_cast<octomap::key_type>(compact3(code)),
                            static_cast<octomap::key_type>(compact3(code >> 1)),
                            static_cast<octomap::key_type>(compact3(code >> 2)));
}

void batchUpdate(octomap::OcTree& tree, std::vector<KeyUpdate>& updates)
{
  if (updates.empty())
    return;
  static thread_local std::vector<KeyUpdate> tmp;
  radixSort(updates, tmp);
  std::size_t first = 0;
  if (tree.getRoot() == nullptr)
  {
    // The root is protected in OcTree: let updateNode create it with the first key.
    tree.updateNode(mortonDecode(updates[0].morton), updates[0].log_odds, false);
    first = 1;
  }
  if (first == updates.size())
    return;
  BatchContext ctx{ tree, tree.getClampingThresMinLog(), tree.getClampingThresMaxLog(), tree.getTreeDepth() };
  updateRange(ctx, tree.getRoot(), false, updates.data() + first, updates.data() + updates.size(), 0);
}

// ---- fast insertion ----------------------------------------------------------------------------
namespace
{
double since(std::chrono::steady_clock::time_point& t)
{
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

// OcTreeBaseImpl::coordToKeyChecked, inlined: floor(coordinate / resolution) + 2^15 in double, as
// octomap computes it (so the keys are the same), without a library call per coordinate.
inline bool keyOf(double inv_resolution, float x, float y, float z, octomap::OcTreeKey& key)
{
  const double c[3] = { inv_resolution * x, inv_resolution * y, inv_resolution * z };
  for (int i = 0; i < 3; ++i)
  {
    if (!(c[i] > -32768.0 && c[i] < 32767.0))
      return false;
    int k = static_cast<int>(c[i]);
    k -= (c[i] < k);  // floor
    key[i] = static_cast<octomap::key_type>(k + 32768);
  }
  return true;
}
}  // namespace

bool LocalVoxelSet::reset(const octomap::OcTreeKey& centre, int radius)
{
  if (radius < 1)
    return false;
  const std::uint64_t side = 2 * static_cast<std::uint64_t>(radius) + 1;
  if (side * side * side > kMaxBits)
    return false;
  for (int i = 0; i < 3; ++i)
    if (static_cast<int>(centre[i]) - radius < 0 || static_cast<int>(centre[i]) + radius > 0xffff)
      return false;  // the cube would leave the key range: use a KeySet instead
  const std::size_t words = static_cast<std::size_t>((side * side * side + 63) / 64);
  if (side_ == side && bits_.size() == words)
  {
    // Same cube size: clear the words the last scan touched only (sparse), or all (dense).
    if (keys_.size() * 4 < words)
      for (std::uint64_t p : keys_)
        bits_[index(KeySet::unpack(p)) >> 6] = 0;
    else
      std::fill(bits_.begin(), bits_.end(), 0);
  }
  else
    bits_.assign(words, 0);
  side_ = side;
  for (int i = 0; i < 3; ++i)
    base_[i] = static_cast<int>(centre[i]) - radius;
  keys_.clear();
  return true;
}

namespace
{
// The points of one scan: n points of 3 floats, point i at xyz[i * stride]; in the sensor frame
// when transformed by T (then kept only where their map z lies in [min_z, max_z]).
struct ScanPoints
{
  const float* xyz;
  std::size_t n, stride;
  const RigidTransform& T;
  float min_z, max_z;
};

// Point i of the scan in the map frame into p; false (and counted) when it is skipped.
template <bool kTransform>
inline bool mapPoint(const ScanPoints& scan, std::size_t i, float p[3], InsertionStats& stats)
{
  const float* q = scan.xyz + i * scan.stride;
  if (!std::isfinite(q[0] + q[1] + q[2]))  // NaN or Inf in any coordinate
  {
    ++stats.nonfinite;
    return false;
  }
  if (kTransform)
  {
    const RigidTransform& T = scan.T;
    p[2] = T.r[6] * q[0] + T.r[7] * q[1] + T.r[8] * q[2] + T.t[2];
    if (p[2] < scan.min_z || p[2] > scan.max_z)
    {
      ++stats.filtered;
      return false;
    }
    p[0] = T.r[0] * q[0] + T.r[1] * q[1] + T.r[2] * q[2] + T.t[0];
    p[1] = T.r[3] * q[0] + T.r[4] * q[1] + T.r[5] * q[2] + T.t[1];
  }
  else
  {
    p[0] = q[0];
    p[1] = q[1];
    p[2] = q[2];
  }
  return true;
}

// The ray to an occupied voxel goes to the mean of the run of consecutive points that first
// reached it (closer to octomap_server's rays than the voxel centre).
struct EndRun
{
  bool is_open = false;
  octomap::point3d sum;
  std::size_t n = 0;

  void open(const octomap::point3d& first)
  {
    is_open = true;
    sum = first;
    n = 1;
  }
  void extend(const float p[3])
  {
    if (is_open)
    {
      sum += octomap::point3d(p[0], p[1], p[2]);
      ++n;
    }
  }
  // Writes the mean over the run's first point (the last of ends).
  void close(std::vector<octomap::point3d>& ends)
  {
    if (is_open)
      ends.back() = sum * (1.0f / static_cast<float>(n));
    is_open = false;
  }
};
}  // namespace

// ScanInserter's three phases for one set type (KeySet: any range; LocalVoxelSet: a bitmap of the
// cube the sensor's max_range reaches, much more cache friendly than hashing every ray step).
template <class Set>
struct ScanSets
{
  Set& occupied;
  Set& far_ends;
  Set& free;
  std::vector<octomap::point3d>& occupied_ends;  // ray target of each occupied key, in insertion order
  std::vector<KeyUpdate>& updates;

  void castRay(const octomap::OcTree& tree, const octomap::point3d& origin, const octomap::OcTreeKey& key_origin,
               const octomap::OcTreeKey& key_end, const octomap::point3d& end, InsertionStats& stats)
  {
    // Amanatides & Woo 3D DDA, step for step as OcTreeBaseImpl::computeRayKeys (so a ray visits the
    // same voxels), writing straight into the free set instead of a KeyRay.
    if (key_origin == key_end)
      return;
    free.insert(key_origin);
    octomap::point3d direction = end - origin;
    const float length = static_cast<float>(direction.norm());
    direction /= length;
    const double resolution = tree.getResolution();
    int step[3];
    double t_max[3], t_delta[3];
    octomap::OcTreeKey current = key_origin;
    for (unsigned i = 0; i < 3; ++i)
    {
      if (direction(i) > 0.0)
        step[i] = 1;
      else if (direction(i) < 0.0)
        step[i] = -1;
      else
        step[i] = 0;
      if (step[i] != 0)
      {
        double border = tree.keyToCoord(current[i]);
        border += static_cast<float>(step[i] * resolution * 0.5);
        t_max[i] = (border - origin(i)) / direction(i);
        t_delta[i] = resolution / std::fabs(direction(i));
      }
      else
      {
        t_max[i] = std::numeric_limits<double>::max();
        t_delta[i] = std::numeric_limits<double>::max();
      }
    }
    while (true)
    {
      unsigned dim;
      if (t_max[0] < t_max[1])
        dim = t_max[0] < t_max[2] ? 0 : 2;
      else
        dim = t_max[1] < t_max[2] ? 1 : 2;
      const int next = static_cast<int>(current[dim]) + step[dim];
      if (next < 0 || next > 0xffff)
      {
        ++stats.out_of_map;
        return;
      }
      current[dim] = static_cast<octomap::key_type>(next);
      t_max[dim] += t_delta[dim];
      if (current == key_end)
        return;
      if (std::min(std::min(t_max[0], t_max[1]), t_max[2]) > length)
        return;  // overshot the end point (rounding): stop as computeRayKeys does
      free.insert(current);
    }
  }

  // One scan: its end voxels, one ray per end voxel, then the tree's update.
  template <bool kTransform>
  void run(octomap::OcTree& tree, const ScanPoints& scan, const octomap::point3d& origin,
           const octomap::OcTreeKey& key_origin, double max_range, InsertionStats& stats)
  {
    auto clock = std::chrono::steady_clock::now();
    collectEndVoxels<kTransform>(tree, scan, origin, max_range, stats);
    stats.end_voxels = occupied.size() + far_ends.size();
    stats.seconds_keys = since(clock);
    castRays(tree, origin, key_origin, stats);
    stats.seconds_rays = since(clock);
    applyUpdates(tree, stats);
    stats.seconds_update = since(clock);
  }

  // End voxels: occupied (point within range) or far (ray clipped at max_range).
  template <bool kTransform>
  void collectEndVoxels(const octomap::OcTree& tree, const ScanPoints& scan, const octomap::point3d& origin,
                        double max_range, InsertionStats& stats)
  {
    const bool limited = max_range > 0.0;
    const float max_range_sq = static_cast<float>(max_range * max_range);
    const double inv_res = 1.0 / tree.getResolution();
    octomap::OcTreeKey key, last(0, 0, 0);
    bool have_last = false;
    occupied_ends.clear();
    EndRun run;
    const float ox = origin.x(), oy = origin.y(), oz = origin.z();
    for (std::size_t i = 0; i < scan.n; ++i)
    {
      float p[3];
      if (!mapPoint<kTransform>(scan, i, p, stats))
        continue;
      const float dx = p[0] - ox, dy = p[1] - oy, dz = p[2] - oz;
      const float d2 = dx * dx + dy * dy + dz * dz;
      if (limited && d2 > max_range_sq)
      {
        ++stats.beyond_range;
        const float f = static_cast<float>(max_range) / std::sqrt(d2);
        if (!keyOf(inv_res, ox + dx * f, oy + dy * f, oz + dz * f, key))
        {
          ++stats.out_of_map;
          continue;
        }
        far_ends.insert(key);
        continue;
      }
      if (!keyOf(inv_res, p[0], p[1], p[2], key))
      {
        ++stats.out_of_map;
        continue;
      }
      if (have_last && key == last)
      {
        run.extend(p);  // neighbouring pixels mostly end in the same voxel: one ray
        continue;
      }
      run.close(occupied_ends);
      last = key;
      have_last = true;
      if (occupied.insert(key))
      {
        occupied_ends.push_back(octomap::point3d(p[0], p[1], p[2]));
        run.open(occupied_ends.back());
      }
    }
    run.close(occupied_ends);
  }

  // One ray per end voxel.
  void castRays(const octomap::OcTree& tree, const octomap::point3d& origin, const octomap::OcTreeKey& key_origin,
                InsertionStats& stats)
  {
    for (std::size_t i = 0; i < occupied.keys().size(); ++i)
    {
      const octomap::OcTreeKey k = KeySet::unpack(occupied.keys()[i]);
      castRay(tree, origin, key_origin, k, occupied_ends[i], stats);
    }
    for (std::uint64_t packed : far_ends.keys())
    {
      const octomap::OcTreeKey k = KeySet::unpack(packed);
      castRay(tree, origin, key_origin, k, tree.keyToCoord(k), stats);
    }
  }

  // Misses for free voxels not seen occupied in this scan, hits for occupied ones.
  void applyUpdates(octomap::OcTree& tree, InsertionStats& stats)
  {
    const float hit = tree.getProbHitLog(), miss = tree.getProbMissLog();
    updates.clear();
    updates.reserve(free.size() + occupied.size());
    for (std::uint64_t packed : free.keys())
    {
      const octomap::OcTreeKey k = KeySet::unpack(packed);
      if (!occupied.contains(k))
        updates.push_back(KeyUpdate{ mortonCode(k), miss });
    }
    stats.free_keys = updates.size();
    for (std::uint64_t packed : occupied.keys())
      updates.push_back(KeyUpdate{ mortonCode(KeySet::unpack(packed)), hit });
    stats.occupied_keys = occupied.size();
    batchUpdate(tree, updates);
  }
};

ScanInserter::ScanInserter(const InsertionConfig& config) : config_(config)
{
}

InsertionStats ScanInserter::insert(octomap::OcTree& tree, const octomap::Pointcloud& points,
                                    const octomap::point3d& origin)
{
  if (points.size() == 0)
    return insert(tree, nullptr, 0, 3, origin);
  return insert(tree, &points[0](0), points.size(), sizeof(octomap::point3d) / sizeof(float), origin);
}

InsertionStats ScanInserter::insert(octomap::OcTree& tree, const float* xyz, std::size_t n, std::size_t stride,
                                    const octomap::point3d& origin)
{
  return insertImpl<false>(tree, xyz, n, stride, RigidTransform(), -std::numeric_limits<float>::max(),
                           std::numeric_limits<float>::max(), origin);
}

InsertionStats ScanInserter::insert(octomap::OcTree& tree, const float* xyz_sensor, std::size_t n, std::size_t stride,
                                    const RigidTransform& T, float min_z, float max_z)
{
  return insertImpl<true>(tree, xyz_sensor, n, stride, T, min_z, max_z, octomap::point3d(T.t[0], T.t[1], T.t[2]));
}

template <bool kTransform>
InsertionStats ScanInserter::insertImpl(octomap::OcTree& tree, const float* xyz, std::size_t n, std::size_t stride,
                                        const RigidTransform& T, float min_z, float max_z,
                                        const octomap::point3d& origin)
{
  InsertionStats stats;
  stats.points = n;
  octomap::OcTreeKey key_origin;
  if (!tree.coordToKeyChecked(origin, key_origin))
  {
    stats.out_of_map = n;
    return stats;
  }
  // Every voxel of a scan lies within max_range (plus the half diagonal of the end voxel) of the
  // origin: with a limited range, bitmaps of that cube replace the hash sets.
  const double max_range = config_.max_range;
  const ScanPoints scan{ xyz, n, stride, T, min_z, max_z };
  const int radius = max_range > 0.0 ? static_cast<int>(std::ceil(max_range / tree.getResolution())) + 2 : 0;
  if (max_range > 0.0 && local_occupied_.reset(key_origin, radius) && local_far_.reset(key_origin, radius) &&
      local_free_.reset(key_origin, radius))
  {
    ScanSets<LocalVoxelSet> sets{ local_occupied_, local_far_, local_free_, occupied_ends_, updates_ };
    sets.run<kTransform>(tree, scan, origin, key_origin, max_range, stats);
  }
  else
  {
    occupied_.clear();
    far_ends_.clear();
    free_.clear();
    ScanSets<KeySet> sets{ occupied_, far_ends_, free_, occupied_ends_, updates_ };
    sets.run<kTransform>(tree, scan, origin, key_origin, max_range, stats);
  }
  return stats;
}

// ---- baseline: octomap_server's insertScan -----------------------------------------------------
InsertionStats insertPerRay(octomap::OcTree& tree, const octomap::Pointcloud& points, const octomap::point3d& origin,
                            const InsertionConfig& config)
{
  InsertionStats stats;
  stats.points = points.size();
  octomap::KeySet free_cells, occupied_cells;
  octomap::KeyRay ray;
  octomap::OcTreeKey key;
  const double max_range = config.max_range;
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const octomap::point3d& point = points[i];
    if (!std::isfinite(point.x()) || !std::isfinite(point.y()) || !std::isfinite(point.z()))
    {
      ++stats.nonfinite;
      continue;
    }
    ++stats.end_voxels;
    if (max_range <= 0.0 || (point - origin).norm() <= max_range)
    {
      if (tree.computeRayKeys(origin, point, ray))
        free_cells.insert(ray.begin(), ray.end());
      else
        ++stats.out_of_map;
      if (tree.coordToKeyChecked(point, key))
        occupied_cells.insert(key);
    }
    else
    {
      ++stats.beyond_range;
      const octomap::point3d new_end = origin + (point - origin).normalized() * static_cast<float>(max_range);
      if (tree.computeRayKeys(origin, new_end, ray))
        free_cells.insert(ray.begin(), ray.end());
      else
        ++stats.out_of_map;
    }
  }
  for (const auto& k : free_cells)
    if (occupied_cells.find(k) == occupied_cells.end())
    {
      tree.updateNode(k, false);
      ++stats.free_keys;
    }
  for (const auto& k : occupied_cells)
    tree.updateNode(k, true);
  stats.occupied_keys = occupied_cells.size();
  return stats;
}

}  // namespace orchard_mapping
