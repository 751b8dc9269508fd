#include "orchard_planner/map_io.h"

#include <cmath>
#include <exception>
#include <sstream>

#include <octomap/AbstractOcTree.h>

namespace orchard_planner
{
namespace
{
bool endsWith(const std::string& s, const std::string& suffix)
{
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// liboctomap's stream readers trust their input: a stream that ends early leaves the child bits
// uninitialised and one that claims children below the last level recurses past the tree depth.
// So the structure is walked first, without building anything: "" when the stream is exactly one
// well-formed tree of at most `depth` levels, else what is wrong.
class StreamCheck
{
public:
  StreamCheck(const std::vector<std::int8_t>& data, unsigned depth) : data_(data), depth_(depth) {}

  /// OccupancyOcTreeBase::writeBinaryNode: 2 bytes per inner node, 2 bits per child
  /// (01 occupied leaf, 10 free leaf, 11 has children, 00 unknown).
  std::string binary()
  {
    if (!binaryNode(0))
      return error_;
    return trailing();
  }

  /// OcTreeBaseImpl::writeNodesRecurs with OcTreeNode: a float value and one byte of child bits.
  std::string full()
  {
    if (!fullNode(0))
      return error_;
    return trailing();
  }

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
    if (depth < depth_)
      return false;
    std::ostringstream s;
    s << "tree deeper than " << depth_ << " levels";
    error_ = s.str();
    return true;
  }

  bool binaryNode(unsigned depth)
  {
    const std::size_t at = pos_;
    if (!take(2))
      return false;
    const unsigned bits = static_cast<unsigned char>(data_[at]) | (static_cast<unsigned char>(data_[at + 1]) << 8);
    for (unsigned i = 0; i < 8; ++i)
    {
      const unsigned code = (bits >> (2 * i)) & 3u;  // bit 2i set: free or inner; bit 2i+1: occupied or inner
      if (code == 3u && (tooDeep(depth + 1) || !binaryNode(depth + 1)))
        return false;
    }
    return true;
  }

  bool fullNode(unsigned depth)
  {
    const std::size_t at = pos_;
    if (!take(sizeof(float) + 1))
      return false;
    const unsigned children = static_cast<unsigned char>(data_[at + sizeof(float)]);
    for (unsigned i = 0; i < 8; ++i)
      if (((children >> i) & 1u) && (tooDeep(depth) || !fullNode(depth + 1)))
        return false;
    return true;
  }

  std::string trailing() const
  {
    if (pos_ == data_.size())
      return "";
    std::ostringstream s;
    s << data_.size() - pos_ << " bytes after the end of the tree";
    return s.str();
  }

  const std::vector<std::int8_t>& data_;
  unsigned depth_;
  std::size_t pos_ = 0;
  std::string error_;
};
}  // namespace

std::string checkOctomapMessage(bool binary, const std::string& id, double resolution,
                                const std::vector<std::int8_t>& data)
{
  if (!std::isfinite(resolution) || resolution <= 0.0 || resolution > 100.0)
  {
    std::ostringstream s;
    s << "resolution " << resolution << " must be in (0, 100] m";
    return s.str();
  }
  if (data.empty())
    return "empty data";
  const unsigned depth = 16;  // octomap::OcTree's fixed tree depth
  if (binary)
  {
    // octomap_msgs::binaryMsgToMap: every occupancy tree's binary stream is the same bit format.
    if (id.find("OcTree") == std::string::npos)
      return "binary map with id '" + id + "' is not an occupancy octree";
    const std::string malformed = StreamCheck(data, depth).binary();
    return malformed.empty() ? "" : "malformed binary octree: " + malformed;
  }
  // octomap_msgs::fullMsgToMap: the tree type is in id; only OcTree's node layout is read here.
  if (id != "OcTree")
    return "full map with id '" + id + "' is not an OcTree (only OcTree is supported)";
  const std::string malformed = StreamCheck(data, depth).full();
  return malformed.empty() ? "" : "malformed octree: " + malformed;
}

std::unique_ptr<octomap::OcTree> octreeFromMessage(bool binary, const std::string& id, double resolution,
                                                   const std::vector<std::int8_t>& data, std::string* error)
{
  auto fail = [&](const std::string& why) {
    if (error)
      *error = why;
    return std::unique_ptr<octomap::OcTree>();
  };
  const std::string invalid = checkOctomapMessage(binary, id, resolution, data);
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

void octreeToBinaryData(const octomap::OcTree& tree, std::vector<std::int8_t>* data)
{
  std::stringstream stream;
  tree.writeBinaryData(stream);
  const std::string bytes = stream.str();
  data->assign(bytes.begin(), bytes.end());
}

std::unique_ptr<octomap::OcTree> loadMapFile(const std::string& filename, std::string* error)
{
  auto fail = [&](const std::string& why) {
    if (error)
      *error = why;
    return std::unique_ptr<octomap::OcTree>();
  };
  try
  {
    if (endsWith(filename, ".bt"))
    {
      std::unique_ptr<octomap::OcTree> tree(new octomap::OcTree(0.1));
      if (!tree->readBinary(filename))
        return fail("cannot read '" + filename + "' as a binary octree (.bt)");
      if (tree->size() == 0)
        return fail("'" + filename + "' holds an empty map");
      return tree;
    }
    if (endsWith(filename, ".ot"))
    {
      std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(filename));
      if (!any)
        return fail("cannot read '" + filename + "' as an octree (.ot)");
      std::unique_ptr<octomap::OcTree> tree(dynamic_cast<octomap::OcTree*>(any.get()));
      if (!tree)
        return fail("'" + filename + "' is a " + any->getTreeType() + ", not an OcTree");
      any.release();
      if (tree->size() == 0)
        return fail("'" + filename + "' holds an empty map");
      return tree;
    }
    return fail("map file '" + filename + "' must end in .bt or .ot");
  }
  catch (const std::exception& e)
  {
    return fail(std::string("reading '") + filename + "' threw: " + e.what());
  }
}

}  // namespace orchard_planner
