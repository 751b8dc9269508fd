// Files in and JSON out for the command-line tools (pcp_cli, bench_pcp). ROS-free.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "orchard_pcp/cloud_check.h"
#include "orchard_pcp/pipeline.h"

namespace orchard_pcp {

// A file that checkCloudFile (cloud_check.h) refused before PCL's reader saw it; what(): the
// file and the reason.
class CloudFileRefused : public std::runtime_error {
 public:
  CloudFileRefused(const std::string& path, const std::string& reason)
      : std::runtime_error(path + ": refused: " + reason), reason_(reason) {}
  const std::string& reason() const { return reason_; }

 private:
  std::string reason_;
};

// Loads a .pcd or .ply file (x, y, z; organized PCDs keep their width x height) once
// checkCloudFile(path, limits) has passed it. Throws CloudFileRefused when the check refuses it,
// std::runtime_error naming the file when PCL cannot read it.
Cloud::Ptr loadCloud(const std::string& path, const CloudFileLimits& limits = {});

// The .pcd / .ply files of a folder, sorted by name; a file path gives itself.
std::vector<std::string> listClouds(const std::string& path);

struct JsonOptions {
  bool all_clusters = false;   // also clusters rejected for too few points
  int indent = 0;              // 0: one line
};

// One frame's result as a JSON object: stages (ms, points), total_ms, ground plane, clusters.
std::string resultToJson(const Result& result, const std::string& source, const JsonOptions& options = {});

// Writes the points of every cluster with >= min_points points as float32 (x, y, z, cluster id)
// records (for the evaluation's matching to ground truth). Throws std::runtime_error naming the
// file when it cannot be written whole.
void writeClusterPoints(const Result& result, const std::string& path, std::size_t min_points);

std::string jsonEscape(const std::string& s);

}  // namespace orchard_pcp
