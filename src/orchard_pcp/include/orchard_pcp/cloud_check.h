// A .pcd / .ply file checked before PCL's reader sees it (PCL trusts the header: a truncated or
// corrupt file crashes it, a header that promises billions of points makes it allocate or parse
// for minutes). Reads the header only; ROS-free and PCL-free.
#pragma once

#include <cstdint>
#include <string>

namespace orchard_pcp {

struct CloudFileLimits {
  std::uint64_t max_points = 100000000;        // a D435i frame has 921 600
  std::uint64_t max_bytes = 4ull << 30;        // memory the read would take (PCL's blob + the cloud)
  std::uint64_t max_header_bytes = 1u << 16;   // a header longer than this is not one
};

struct CloudFileCheck {
  bool ok = false;
  std::string reason;        // why the file is refused (empty when ok)
  std::uint64_t points = 0;  // the points the header declares
};

// Checks that `path` is a .pcd or .ply whose header is complete and consistent (fields x, y, z;
// sizes and types PCL reads; WIDTH x HEIGHT = POINTS), whose data holds what the header promises
// (binary: the exact bytes; compressed: the block sizes; ascii: at least two characters a value),
// declares at least one point and fits `limits`.
CloudFileCheck checkCloudFile(const std::string& path, const CloudFileLimits& limits = {});

}  // namespace orchard_pcp
