#include "orchard_pcp/cloud_io.h"

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <orchard_plumbing/atomic_file.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>

namespace orchard_pcp {
namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  std::string tail = s.substr(s.size() - suffix.size());
  std::transform(tail.begin(), tail.end(), tail.begin(), ::tolower);
  return tail == suffix;
}

bool isDirectory(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

std::string num(double v, int precision = 4) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream os;
  os << std::fixed << std::setprecision(precision) << v;
  return os.str();
}

std::string vec(const Eigen::Vector3f& v) {
  return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]";
}

}  // namespace

std::string jsonEscape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", ch);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out;
}

Cloud::Ptr loadCloud(const std::string& path, const CloudFileLimits& limits) {
  const CloudFileCheck check = checkCloudFile(path, limits);
  if (!check.ok) throw CloudFileRefused(path, check.reason);
  Cloud::Ptr cloud(new Cloud);
  int rc = -1;
  if (endsWith(path, ".pcd")) {
    pcl::PCLPointCloud2 blob;
    rc = pcl::io::loadPCDFile(path, blob);
    if (rc == 0) {
      bool x = false, y = false, z = false;
      for (const auto& f : blob.fields) {
        x |= f.name == "x";
        y |= f.name == "y";
        z |= f.name == "z";
      }
      if (!(x && y && z)) throw std::runtime_error(path + ": no x, y, z fields");
      pcl::fromPCLPointCloud2(blob, *cloud);
    }
  } else if (endsWith(path, ".ply")) {
    rc = pcl::io::loadPLYFile(path, *cloud);
  } else {
    throw std::runtime_error(path + ": not a .pcd or .ply file");
  }
  if (rc != 0) throw std::runtime_error(path + ": cannot be read");
  return cloud;
}

std::vector<std::string> listClouds(const std::string& path) {
  std::vector<std::string> out;
  if (!isDirectory(path)) {
    out.push_back(path);
    return out;
  }
  DIR* dir = opendir(path.c_str());
  if (!dir) throw std::runtime_error(path + ": cannot open the folder");
  while (dirent* e = readdir(dir)) {
    std::string name = e->d_name;
    if (endsWith(name, ".pcd") || endsWith(name, ".ply")) out.push_back(path + "/" + name);
  }
  closedir(dir);
  std::sort(out.begin(), out.end());
  return out;
}

std::string resultToJson(const Result& r, const std::string& source, const JsonOptions& opt) {
  const std::string nl = opt.indent > 0 ? "\n" : "";
  const std::string in1 = opt.indent > 0 ? std::string(opt.indent, ' ') : "";
  const std::string in2 = in1 + in1;
  std::ostringstream os;
  os << "{" << nl << in1 << "\"source\": \"" << jsonEscape(source) << "\"," << (nl.empty() ? " " : nl);
  os << in1 << "\"input_points\": " << r.input_points << ", \"total_ms\": " << num(r.total_ms, 3)
     << ", \"total_cpu_ms\": " << num(r.total_cpu_ms, 3)
     << ", \"accepted\": " << r.accepted() << "," << (nl.empty() ? " " : nl);
  os << in1 << "\"stages\": [";
  for (std::size_t i = 0; i < r.stages.size(); ++i)
    os << (i ? ", " : "") << "{\"name\": \"" << r.stages[i].name << "\", \"ms\": " << num(r.stages[i].ms, 3)
       << ", \"cpu_ms\": " << num(r.stages[i].cpu_ms, 3)
       << ", \"points\": " << r.stages[i].points << "}";
  os << "]," << (nl.empty() ? " " : nl);
  os << in1 << "\"warnings\": [";
  for (std::size_t i = 0; i < r.warnings.size(); ++i)
    os << (i ? ", " : "") << "\"" << jsonEscape(r.warnings[i]) << "\"";
  os << "]," << (nl.empty() ? " " : nl);
  os << in1 << "\"ground\": {\"found\": " << (r.ground_found ? "true" : "false")
     << ", \"plane\": [" << num(r.ground_plane[0], 6) << ", " << num(r.ground_plane[1], 6) << ", "
     << num(r.ground_plane[2], 6) << ", " << num(r.ground_plane[3], 6) << "], \"inliers\": " << r.ground_inliers
     << ", \"clearance_removed\": " << r.ground_clearance_removed << "}," << (nl.empty() ? " " : nl);
  os << in1 << "\"up\": " << vec(r.up) << "," << (nl.empty() ? " " : nl);
  std::size_t small = 0;
  os << in1 << "\"clusters\": [";
  bool first = true;
  for (const auto& c : r.clusters) {
    if (c.status == ClusterStatus::kTooFewPoints && !opt.all_clusters && !c.trunk_view) {
      ++small;
      continue;
    }
    os << (first ? "" : ",") << (nl.empty() ? " " : nl) << in2 << "{\"id\": " << c.id << ", \"status\": \""
       << statusName(c.status) << "\", \"accepted\": " << (c.status == ClusterStatus::kAccepted ? "true" : "false")
       << ", \"points\": " << c.point_count << ", \"height\": " << num(c.height) << ", \"extent\": " << num(c.extent)
       << ", \"width\": " << num(c.width) << ", \"boundary_distance\": " << num(c.min_boundary_distance)
       << ", \"trunk_diameter\": " << num(c.trunk_diameter)
       << ", \"trunk_view\": \"" << (c.trunk_view ? "stem" : std::isfinite(c.trunk_diameter) ? "whole" : "none") << "\""
       << ", \"crown_width\": " << num(c.crown_width)
       << ", \"ground_level\": " << num(c.ground_level) << ", \"distance\": " << num(c.distance)
       << ", \"centroid\": " << vec(c.centroid) << ", \"stem\": " << vec(c.stem) << ", \"min\": " << vec(c.min)
       << ", \"max\": " << vec(c.max) << "}";
    first = false;
  }
  os << (first ? "" : nl + in1) << "]," << (nl.empty() ? " " : nl);
  os << in1 << "\"small_clusters\": " << small << nl << "}";
  return os.str();
}

void writeClusterPoints(const Result& r, const std::string& path, std::size_t min_points) {
  std::string bytes;
  for (const auto& c : r.clusters) {
    if (c.point_count < min_points) continue;
    for (int i : c.indices) {
      const auto& p = (*r.objects)[i];
      const float rec[4] = {p.x, p.y, p.z, static_cast<float>(c.id)};
      bytes.append(reinterpret_cast<const char*>(rec), sizeof(rec));
    }
  }
  std::string error;
  if (!orchard_plumbing::writeFileAtomic(path, bytes, &error)) throw std::runtime_error(error);
}

}  // namespace orchard_pcp
