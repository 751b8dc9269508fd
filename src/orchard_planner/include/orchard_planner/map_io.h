// OctoMap (de)serialisation without ROS: the orchard_msgs/Octomap fields (octomap_msgs' layout)
// to an octomap::OcTree as octomap_msgs' conversions.h does, and map files. ROS-free.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

namespace orchard_planner
{
/// "" when octreeFromMessage would accept these fields, else why not. Walks the stream's structure
/// without building a tree (fast: for a node that receives maps often and reads them rarely).
std::string checkOctomapMessage(bool binary, const std::string& id, double resolution,
                                const std::vector<std::int8_t>& data);

/// binary: the stream of OcTree::writeBinaryData (any occupancy tree id); else the full stream of
/// AbstractOcTree::write's data part (id must be an OcTree). Returns nullptr and *error on a
/// malformed message (bad resolution, empty or truncated data, unknown id, ...); never throws.
std::unique_ptr<octomap::OcTree> octreeFromMessage(bool binary, const std::string& id, double resolution,
                                                   const std::vector<std::int8_t>& data, std::string* error);

/// The fields of a binary message for `tree` (id "OcTree").
void octreeToBinaryData(const octomap::OcTree& tree, std::vector<std::int8_t>* data);

/// Loads a .bt (binary) or .ot (full) map file. nullptr and *error on failure.
std::unique_ptr<octomap::OcTree> loadMapFile(const std::string& filename, std::string* error);

}  // namespace orchard_planner
