// Inserting one depth scan into an octomap::OcTree (the mapping of the paper's section 4.2).
//
// Two methods with the same sensor model:
//  * insertPerRay: octomap_server's own method (OctomapServer::insertScan): one ray per point,
//    a free and an occupied key set per scan, then one OcTree::updateNode per key. The baseline.
//  * ScanInserter::insert: the fast method used by the nodelet. Points are first reduced to the
//    distinct voxels they end in (a scan at 0.05 m has tens to hundreds of points per end voxel),
//    one ray is cast per end voxel (as OctoMap's own "discretize" insertion does; here to the
//    mean of the first run of consecutive points that reached the voxel, which follows
//    octomap_server's rays more closely than the voxel centre), the sets are bitmaps of the cube
//    max_range reaches, and the resulting free and occupied keys are applied to the tree in a
//    single depth-first pass in Morton order (batchUpdate), which visits every touched inner node
//    once instead of once per key. The tree it produces equals the one sequential
//    OcTree::updateNode calls on the same keys produce (checked by the gtests).
//
// Semantics shared by both (octomap_server's): free space along each ray from the sensor origin,
// occupied at the end point; a point farther than max_range clears free space up to max_range
// only and marks nothing occupied; a voxel seen occupied in a scan is not also cleared by it.
//
// ROS-free. Points are in the tree's frame (map), sensor origin likewise.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

namespace orchard_mapping
{
/// Rigid transform T_map_sensor: row-major rotation and translation, in floats for speed.
struct RigidTransform
{
  float r[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
  float t[3] = { 0, 0, 0 };
};

/// Sensor model of an insertion (octomap_server's sensor_model/* names).
struct InsertionConfig
{
  double max_range = 3.0;  ///< m; <= 0 = unlimited. D435i depth range of the paper (sec. 9)

  std::string validate() const;
};

/// What one insertion did.
struct InsertionStats
{
  std::size_t points = 0;         ///< points given
  std::size_t nonfinite = 0;      ///< NaN / Inf points skipped (invalid pixels of an organized cloud)
  std::size_t out_of_map = 0;     ///< points or rays outside the tree's key range, skipped
  std::size_t beyond_range = 0;   ///< points farther than max_range: free space only, up to max_range
  std::size_t filtered = 0;       ///< points outside [min_z, max_z] (transforming insert only)
  std::size_t end_voxels = 0;     ///< distinct ray end voxels (fast method) / rays cast (per-ray)
  std::size_t occupied_keys = 0;  ///< voxels updated as occupied
  std::size_t free_keys = 0;      ///< voxels updated as free
  double seconds_keys = 0.0;      ///< fast method: end voxels of the points
  double seconds_rays = 0.0;      ///< fast method: ray casting
  double seconds_update = 0.0;    ///< fast method: sorting and updating the tree
};

/// Open-addressing hash set of packed OcTree keys (x | y << 16 | z << 32), reused between scans.
class KeySet
{
public:
  static inline std::uint64_t pack(const octomap::OcTreeKey& k)
  {
    return std::uint64_t(k[0]) | (std::uint64_t(k[1]) << 16) | (std::uint64_t(k[2]) << 32);
  }
  static inline octomap::OcTreeKey unpack(std::uint64_t p)
  {
    return octomap::OcTreeKey(static_cast<octomap::key_type>(p & 0xffff),
                              static_cast<octomap::key_type>((p >> 16) & 0xffff),
                              static_cast<octomap::key_type>((p >> 32) & 0xffff));
  }

  KeySet();
  void clear();
  /// true when p was not in the set.
  bool insert(std::uint64_t p)
  {
    if ((size_ + 1) * 2 > table_.size())
      grow();
    std::size_t i = slot(p);
    while (true)
    {
      const std::uint64_t v = table_[i];
      if (v == p)
        return false;
      if (v == kEmpty)
      {
        table_[i] = p;
        keys_.push_back(p);
        ++size_;
        return true;
      }
      i = (i + 1) & mask_;
    }
  }
  bool insert(const octomap::OcTreeKey& k) { return insert(pack(k)); }
  bool contains(const octomap::OcTreeKey& k) const { return contains(pack(k)); }
  bool contains(std::uint64_t p) const
  {
    std::size_t i = slot(p);
    while (true)
    {
      const std::uint64_t v = table_[i];
      if (v == p)
        return true;
      if (v == kEmpty)
        return false;
      i = (i + 1) & mask_;
    }
  }
  std::size_t size() const { return size_; }
  /// Keys in insertion order.
  const std::vector<std::uint64_t>& keys() const { return keys_; }

private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  std::size_t slot(std::uint64_t p) const
  {
    return static_cast<std::size_t>((p * 0x9E3779B97F4A7C15ull) >> shift_) & mask_;
  }
  void grow();

  std::vector<std::uint64_t> table_;
  std::vector<std::uint64_t> keys_;
  std::size_t size_ = 0;
  std::size_t mask_ = 0;
  unsigned shift_ = 0;
};

/// Set of the voxels of a cube of keys around a centre, as a bitmap (plus the keys in insertion
/// order): the sets of one scan whose rays all stay within max_range of the sensor.
class LocalVoxelSet
{
public:
  static constexpr std::uint64_t kMaxBits = std::uint64_t(1) << 27;  ///< 16 MB: larger cubes use KeySet

  /// Empties the set and centres its cube (2 radius + 1 keys a side); false if too large.
  bool reset(const octomap::OcTreeKey& centre, int radius);
  /// true when k was not in the set; keys outside the cube are ignored (false).
  bool insert(const octomap::OcTreeKey& k)
  {
    std::uint64_t i;
    if (!inside(k, &i))
      return false;
    std::uint64_t& word = bits_[i >> 6];
    const std::uint64_t bit = std::uint64_t(1) << (i & 63);
    if (word & bit)
      return false;
    word |= bit;
    keys_.push_back(KeySet::pack(k));
    return true;
  }
  bool contains(const octomap::OcTreeKey& k) const
  {
    std::uint64_t i;
    return inside(k, &i) && (bits_[i >> 6] >> (i & 63) & 1);
  }
  std::size_t size() const { return keys_.size(); }
  const std::vector<std::uint64_t>& keys() const { return keys_; }

private:
  std::uint64_t index(const octomap::OcTreeKey& k) const
  {
    return (static_cast<std::uint64_t>(k[0] - base_[0]) * side_ + static_cast<std::uint64_t>(k[1] - base_[1])) * side_ +
           static_cast<std::uint64_t>(k[2] - base_[2]);
  }
  bool inside(const octomap::OcTreeKey& k, std::uint64_t* i) const
  {
    const unsigned dx = static_cast<unsigned>(static_cast<int>(k[0]) - base_[0]);
    const unsigned dy = static_cast<unsigned>(static_cast<int>(k[1]) - base_[1]);
    const unsigned dz = static_cast<unsigned>(static_cast<int>(k[2]) - base_[2]);
    if (dx >= side_ || dy >= side_ || dz >= side_)
      return false;
    *i = (static_cast<std::uint64_t>(dx) * side_ + dy) * side_ + dz;
    return true;
  }

  std::vector<std::uint64_t> bits_;
  std::vector<std::uint64_t> keys_;
  std::uint64_t side_ = 0;
  int base_[3] = { 0, 0, 0 };
};

/// One log-odds update of one voxel, with the voxel's Morton code (the order batchUpdate needs).
struct KeyUpdate
{
  std::uint64_t morton;  ///< interleaved key bits, level 15 (root) first
  float log_odds;        ///< added to the voxel's log-odds (then clamped)
};

/// Morton code of a key: bit 3l + i holds bit l of key[i], so sorting the codes sorts the keys
/// depth-first in the octree's child order.
std::uint64_t mortonCode(const octomap::OcTreeKey& key);
octomap::OcTreeKey mortonDecode(std::uint64_t code);

/// Applies the updates (distinct keys) to the tree; sorts them first. Equivalent to
/// tree.updateNode(key, log_odds, false) for each update, in any order, but in one depth-first
/// pass. Requires the tree's default depth (16).
void batchUpdate(octomap::OcTree& tree, std::vector<KeyUpdate>& updates);

/// The fast insertion (see the file comment). Keeps its buffers between scans: one per thread.
class ScanInserter
{
public:
  explicit ScanInserter(const InsertionConfig& config = InsertionConfig());
  const InsertionConfig& config() const { return config_; }

  /// xyz: n points of 3 floats, point i at xyz[i * stride], in the tree's frame.
  InsertionStats insert(octomap::OcTree& tree, const float* xyz, std::size_t n, std::size_t stride,
                        const octomap::point3d& origin);
  InsertionStats insert(octomap::OcTree& tree, const octomap::Pointcloud& points, const octomap::point3d& origin);
  /// Points in the sensor frame, transformed on the fly by T_map_sensor (sensor origin = its
  /// translation); points whose map z lies outside [min_z, max_z] are skipped (octomap_server's
  /// pointcloud_min_z / max_z). One pass over the data: no intermediate map-frame copy.
  InsertionStats insert(octomap::OcTree& tree, const float* xyz_sensor, std::size_t n, std::size_t stride,
                        const RigidTransform& T_map_sensor, float min_z, float max_z);

private:
  template <bool kTransform>
  InsertionStats insertImpl(octomap::OcTree& tree, const float* xyz, std::size_t n, std::size_t stride,
                            const RigidTransform& T, float min_z, float max_z, const octomap::point3d& origin);

  InsertionConfig config_;
  KeySet occupied_, far_ends_, free_;                     // unlimited range
  LocalVoxelSet local_occupied_, local_far_, local_free_;  // limited range
  std::vector<KeyUpdate> updates_;
  std::vector<octomap::point3d> occupied_ends_;
};

/// octomap_server's per-ray insertion (the baseline): returns the same statistics.
InsertionStats insertPerRay(octomap::OcTree& tree, const octomap::Pointcloud& points, const octomap::point3d& origin,
                            const InsertionConfig& config);

}  // namespace orchard_mapping
