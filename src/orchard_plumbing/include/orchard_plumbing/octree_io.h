// OctoMap streams and files read without trusting them: the orchard_msgs/Octomap fields
// (octomap_msgs' layout) to an octomap::OcTree as octomap_msgs' conversions.h does, and .bt / .ot
// map files. liboctomap's readers trust their input (a stream that ends early leaves child bits
// uninitialised, one that claims children below the last level recurses past the tree depth), so
// every stream is walked first without building anything. The walk also counts the voxels the
// occupied leaves stand for (a pruned leaf near the root stands for up to 2^45), so that a reader
// that expands them can refuse a map before it allocates. Header-only, ROS-free; never throws.
#pragma once

#include <cmath>
#include <cstdint>
#include <exception>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include "orchard_plumbing/atomic_file.h"

namespace orchard_plumbing
{
/// What a well-formed octree stream holds.
struct OctreeStreamInfo
{
  std::uint64_t inner_nodes = 0;      ///< nodes with children
  std::uint64_t occupied_leaves = 0;  ///< occupied leaves, at any depth
  std::uint64_t occupied_voxels = 0;  ///< full-resolution voxels those leaves cover (8^(16 - depth) each)
};

namespace octree_io_detail
{
inline bool endsWith(const std::string& s, const std::string& suffix)
{
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

constexpr unsigned kTreeDepth = 16;  // octomap::OcTree's fixed tree depth

/// Walks one stream: "" when it is exactly one well-formed tree of at most 16 levels.
class StreamCheck
{
public:
  explicit StreamCheck(const std::vector<std::int8_t>& data) : data_(data) {}

  /// OccupancyOcTreeBase::writeBinaryNode: 2 bytes per inner node, 2 bits per child (bit 2i + 1
  /// alone: occupied leaf; bit 2i alone: free leaf; both: has children; neither: unknown).
  std::string binary()
  {
    return binaryNode(0) ? trailing() : error_;
  }

  /// OcTreeBaseImpl::writeNodesRecurs with OcTreeNode: a float log-odds value and one byte of child bits.
  std::string full()
  {
    return fullNode(0) ? trailing() : error_;
  }

  const OctreeStreamInfo& info() const { return info_; }

private:
  bool take(std::size_t n)
  {
    if (pos_ + n > data_.size())
    {
      error_ = "data truncated";
      return false;
    }
    pos_ += n;
    return true;
  }

  bool tooDeep(unsigned depth)
  {
    if (depth < kTreeDepth)
      return false;
    error_ = "tree deeper than " + std::to_string(kTreeDepth) + " levels";
    return true;
  }

  void countOccupiedLeaf(unsigned depth)
  {
    ++info_.occupied_leaves;
    info_.occupied_voxels += std::uint64_t(1) << (3 * (kTreeDepth - depth));
  }

  bool binaryNode(unsigned depth)
  {
    const std::size_t at = pos_;
    if (!take(2))
      return false;
    ++info_.inner_nodes;
    const unsigned bits = static_cast<unsigned char>(data_[at]) | (static_cast<unsigned char>(data_[at + 1]) << 8);
    for (unsigned i = 0; i < 8; ++i)
    {
      const unsigned code = (bits >> (2 * i)) & 3u;
      if (code == 3u && (tooDeep(depth + 1) || !binaryNode(depth + 1)))
        return false;
      if (code == 2u)
        countOccupiedLeaf(depth + 1);
    }
    return true;
  }

  bool fullNode(unsigned depth)
  {
    const std::size_t at = pos_;
    if (!take(sizeof(float) + 1))
      return false;
    float log_odds = 0.0f;
    for (std::size_t b = 0; b < sizeof(float); ++b)
      reinterpret_cast<unsigned char*>(&log_odds)[b] = static_cast<unsigned char>(data_[at + b]);
    const unsigned children = static_cast<unsigned char>(data_[at + sizeof(float)]);
    if (children == 0u)
    {
      if (log_odds > 0.0f)  // OcTree's default occupancy threshold, 0.5 in probability
        countOccupiedLeaf(depth);
      return true;
    }
    ++info_.inner_nodes;
    for (unsigned i = 0; i < 8; ++i)
      if (((children >> i) & 1u) && (tooDeep(depth) || !fullNode(depth + 1)))
        return false;
    return true;
  }

  std::string trailing() const
  {
    if (pos_ == data_.size())
      return "";
    return std::to_string(data_.size() - pos_) + " bytes after the end of the tree";
  }

  const std::vector<std::int8_t>& data_;
  std::size_t pos_ = 0;
  std::string error_;
  OctreeStreamInfo info_;
};

/// The header of a .bt / .ot file (OcTree::readBinaryFileHeader, AbstractOcTree::readHeader):
/// a first line, then "id", "size", "res" lines up to "data". "" or what is wrong.
inline std::string parseFileHeader(std::istream& in, bool binary, std::string* id, double* resolution)
{
  std::string line;
  const std::string first = binary ? "# Octomap OcTree binary file" : "# Octomap OcTree file";
  if (!std::getline(in, line) || line.compare(0, first.size(), first) != 0)
    return "not an octree file: the first line is not '" + first + "'";
  bool has_res = false;
  for (int lines = 0; lines < 64 && std::getline(in, line); ++lines)
  {
    std::istringstream tokens(line);
    std::string key;
    if (!(tokens >> key) || key[0] == '#')
      continue;
    if (key == "data")
    {
      if (!has_res)
        return "the header has no 'res' line";
      if (id->empty())
        *id = "OcTree";  // binary files before liboctomap 1.4 carry no id
      return "";
    }
    if (key == "id")
      tokens >> *id;
    else if (key == "res")
    {
      if (!(tokens >> *resolution))
        return "the header's 'res' line holds no number";
      has_res = true;
    }
    else if (key != "size")
      return "unknown header line '" + line.substr(0, 40) + "'";
  }
  return "the header ends before its 'data' line";
}
}  // namespace octree_io_detail

/// "" when octreeFromMessage would accept these fields, else why not; *info (optional) gets what
/// the stream holds. Fast: a node that receives maps often and reads them rarely can afford it.
inline std::string checkOctomapMessage(bool binary, const std::string& id, double resolution,
                                       const std::vector<std::int8_t>& data, OctreeStreamInfo* info = nullptr)
{
  if (!std::isfinite(resolution) || resolution <= 0.0 || resolution > 100.0)
  {
    std::ostringstream s;
    s << "resolution " << resolution << " must be in (0, 100] m";
    return s.str();
  }
  if (data.empty())
    return "empty data";
  octree_io_detail::StreamCheck check(data);
  std::string malformed;
  if (binary)
  {
    // octomap_msgs::binaryMsgToMap: every occupancy tree's binary stream is the same bit format.
    if (id.find("OcTree") == std::string::npos)
      return "binary map with id '" + id + "' is not an occupancy octree";
    malformed = check.binary();
    if (!malformed.empty())
      return "malformed binary octree: " + malformed;
  }
  else
  {
    // octomap_msgs::fullMsgToMap: the tree type is in id; only OcTree's node layout is read here.
    if (id != "OcTree")
      return "full map with id '" + id + "' is not an OcTree (only OcTree is supported)";
    malformed = check.full();
    if (!malformed.empty())
      return "malformed octree: " + malformed;
  }
  if (info)
    *info = check.info();
  return "";
}

/// binary: the stream of OcTree::writeBinaryData (any occupancy tree id); else the full stream of
/// AbstractOcTree::write's data part (id must be an OcTree). Returns nullptr and *error on a
/// malformed message (bad resolution, empty or truncated data, unknown id, ...).
inline std::unique_ptr<octomap::OcTree> octreeFromMessage(bool binary, const std::string& id, double resolution,
                                                          const std::vector<std::int8_t>& data, std::string* error,
                                                          OctreeStreamInfo* info = nullptr)
{
  auto fail = [&](const std::string& why) {
    if (error)
      *error = why;
    return std::unique_ptr<octomap::OcTree>();
  };
  const std::string invalid = checkOctomapMessage(binary, id, resolution, data, info);
  if (!invalid.empty())
    return fail(invalid);
  try
  {
    std::stringstream stream;
    stream.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
    std::unique_ptr<octomap::OcTree> tree(new octomap::OcTree(resolution));
    if (binary)
      tree->readBinaryData(stream);
    else
      tree->readData(stream);
    if (stream.bad() || stream.fail())
      return fail("the octree stream could not be read");
    if (tree->size() == 0)
      return fail("the map holds no node");
    return tree;
  }
  catch (const std::exception& e)
  {
    return fail(std::string("deserialisation threw: ") + e.what());
  }
}

/// The data field of a binary message for `tree` (id "OcTree").
inline void octreeToBinaryData(const octomap::OcTree& tree, std::vector<std::int8_t>* data)
{
  std::stringstream stream;
  tree.writeBinaryData(stream);
  const std::string bytes = stream.str();
  data->assign(bytes.begin(), bytes.end());
}

/// Loads a .bt (binary) or .ot (full) map file, its header and stream checked before liboctomap
/// reads it. nullptr and *error (naming the file and the reason) on failure; *info (optional) as
/// checkOctomapMessage gives it.
inline std::unique_ptr<octomap::OcTree> loadMapFile(const std::string& filename, std::string* error,
                                                    OctreeStreamInfo* info = nullptr)
{
  auto fail = [&](const std::string& why) {
    if (error)
      *error = "'" + filename + "': " + why;
    return std::unique_ptr<octomap::OcTree>();
  };
  using octree_io_detail::endsWith;
  const bool binary = endsWith(filename, ".bt");
  if (!binary && !endsWith(filename, ".ot"))
    return fail("a map file must end in .bt (binary octree) or .ot (full octree)");
  std::ifstream in(filename, std::ios::binary);
  if (!in)
    return fail("cannot open it");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size <= 0)
    return fail("empty file (0 bytes)");
  std::string id;
  double resolution = 0.0;
  const std::string bad_header = octree_io_detail::parseFileHeader(in, binary, &id, &resolution);
  if (!bad_header.empty())
    return fail(bad_header);
  const std::streamoff start = in.tellg();
  std::vector<std::int8_t> data(static_cast<std::size_t>(size - start));
  if (!data.empty() && !in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size())))
    return fail("read error");
  std::string why;
  std::unique_ptr<octomap::OcTree> tree = octreeFromMessage(binary, id, resolution, data, &why, info);
  if (!tree)
    return fail(why);
  return tree;
}

/// Saves tree to a .bt (binary) or .ot (full) file atomically (atomic_file.h): never a half-written
/// file in place of a good one, never over a device or a link. false and *error naming the file.
inline bool saveMapFile(const octomap::OcTree& tree, const std::string& filename, std::string* error)
{
  using octree_io_detail::endsWith;
  const bool binary = endsWith(filename, ".bt");
  if (!binary && !endsWith(filename, ".ot"))
  {
    if (error)
      *error = "'" + filename + "': a map file must end in .bt (binary octree) or .ot (full octree)";
    return false;
  }
  std::stringstream stream;
  if (!(binary ? tree.writeBinaryConst(stream) : tree.write(stream)))
  {
    if (error)
      *error = "'" + filename + "': liboctomap could not serialise the map";
    return false;
  }
  return writeFileAtomic(filename, stream.str(), error);
}

}  // namespace orchard_plumbing
