#include "orchard_pcp/cloud_check.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>
#include <vector>

namespace orchard_pcp {
namespace {

struct Refusal : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void refuse(const std::string& why) { throw Refusal(why); }

constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();

// a * b, saturated (a count that overflows is refused as too large anyway).
std::uint64_t mul(std::uint64_t a, std::uint64_t b) { return a != 0 && b > kMax / a ? kMax : a * b; }
std::uint64_t add(std::uint64_t a, std::uint64_t b) { return b > kMax - a ? kMax : a + b; }

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && lower(s.substr(s.size() - suffix.size())) == suffix;
}

std::vector<std::string> tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string t; in >> t;) out.push_back(t);
  return out;
}

// A decimal count: digits only, below 2^63.
std::uint64_t count(const std::string& text, const std::string& what) {
  if (text.empty() || text.size() > 18 || !std::all_of(text.begin(), text.end(), ::isdigit))
    refuse(what + " '" + text + "' is not a count");
  return std::stoull(text);
}

// The file's first bytes: its header and a little more.
struct Head {
  std::uint64_t size = 0;
  std::string bytes;
};

Head readHead(const std::string& path, std::uint64_t limit) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) refuse("cannot be opened (" + std::string(std::strerror(errno)) + ")");
  if (!S_ISREG(st.st_mode)) refuse("not a regular file");
  Head h;
  h.size = static_cast<std::uint64_t>(st.st_size);
  if (h.size == 0) refuse("empty file (0 bytes)");
  std::ifstream in(path, std::ios::binary);
  if (!in) refuse("cannot be opened for reading");
  h.bytes.resize(static_cast<std::size_t>(std::min(h.size, limit)));
  in.read(&h.bytes[0], static_cast<std::streamsize>(h.bytes.size()));
  h.bytes.resize(static_cast<std::size_t>(in.gcount()));
  return h;
}

// The header's lines up to and with the one whose first word is `last`; data_offset: the byte
// after it. Refuses bytes that are not text, and a header without its last line.
std::vector<std::string> headerLines(const Head& h, const std::string& last, std::size_t& data_offset,
                                     const std::string& format) {
  std::vector<std::string> lines;
  std::size_t at = 0;
  while (at < h.bytes.size()) {
    const std::size_t nl = h.bytes.find('\n', at);
    std::string line = h.bytes.substr(at, nl == std::string::npos ? std::string::npos : nl - at);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    for (unsigned char c : line)
      if (c != '\t' && (c < 0x20 || c > 0x7e))
        refuse("not a " + format + " header: a non-text byte in line " + std::to_string(lines.size() + 1));
    lines.push_back(line);
    const auto words = tokens(line);
    if (!words.empty() && words[0] == last) {
      if (nl == std::string::npos && h.bytes.size() < h.size) break;  // the line is cut by the limit
      data_offset = nl == std::string::npos ? h.bytes.size() : nl + 1;
      return lines;
    }
    if (nl == std::string::npos) break;
    at = nl + 1;
  }
  refuse("not a " + format + " file, or its header is cut: no '" + last + "' line" +
         (h.bytes.size() < h.size ? " in its first " + std::to_string(h.bytes.size()) + " bytes" : ""));
}

// The bytes needed by `values` ascii numbers: one character and a separator each (no trailing one).
std::uint64_t asciiMinimum(std::uint64_t values) { return values ? mul(values, 2) - 1 : 0; }

void checkDataSize(std::uint64_t needed, std::uint64_t have, const std::string& promise) {
  if (have < needed)
    refuse("truncated: " + promise + " need at least " + std::to_string(needed) + " bytes of data, the file has " +
           std::to_string(have));
}

void checkLimits(std::uint64_t points, std::uint64_t bytes, const CloudFileLimits& limits) {
  if (points == 0) refuse("declares no points");
  if (points > limits.max_points)
    refuse("declares " + std::to_string(points) + " points, more than the " + std::to_string(limits.max_points) +
           " allowed");
  if (bytes > limits.max_bytes)
    refuse("reading it would take " + std::to_string(bytes >> 20) + " MiB, more than the " +
           std::to_string(limits.max_bytes >> 20) + " MiB allowed");
}

// --- PCD ------------------------------------------------------------------------------------
struct PcdHeader {
  std::vector<std::string> fields, types;
  std::vector<std::uint64_t> sizes, counts;
  std::uint64_t width = 0, height = 0, points = 0;
  std::string data;
};

PcdHeader parsePcd(const std::vector<std::string>& lines) {
  PcdHeader p;
  std::map<std::string, std::vector<std::string>> kv;
  for (const auto& line : lines) {
    auto w = tokens(line);
    if (w.empty() || w[0][0] == '#') continue;
    const std::string key = w[0];
    w.erase(w.begin());
    kv[key] = w;
  }
  for (const char* need : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS", "DATA"})
    if (!kv.count(need) || kv[need].empty()) refuse(std::string("PCD header without ") + need);
  p.fields = kv["FIELDS"];
  p.types = kv["TYPE"];
  for (const auto& s : kv["SIZE"]) p.sizes.push_back(count(s, "SIZE"));
  if (kv.count("COUNT"))
    for (const auto& s : kv["COUNT"]) p.counts.push_back(count(s, "COUNT"));
  else
    p.counts.assign(p.fields.size(), 1);
  p.width = count(kv["WIDTH"][0], "WIDTH");
  p.height = count(kv["HEIGHT"][0], "HEIGHT");
  p.points = count(kv["POINTS"][0], "POINTS");
  p.data = kv["DATA"][0];
  return p;
}

// Sizes and types PCL reads, x, y, z as float32; returns the bytes of one point.
std::uint64_t pcdPointStep(const PcdHeader& p) {
  const std::size_t n = p.fields.size();
  if (p.sizes.size() != n || p.types.size() != n || p.counts.size() != n)
    refuse("PCD header: " + std::to_string(n) + " FIELDS but " + std::to_string(p.sizes.size()) + " SIZE, " +
           std::to_string(p.types.size()) + " TYPE, " + std::to_string(p.counts.size()) + " COUNT entries");
  std::uint64_t step = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& t = p.types[i];
    const std::uint64_t s = p.sizes[i];
    const bool known = (t == "F" && (s == 4 || s == 8)) || ((t == "I" || t == "U") && (s == 1 || s == 2 || s == 4 || s == 8));
    if (!known) refuse("field '" + p.fields[i] + "': TYPE " + t + " SIZE " + std::to_string(s) + " is not a PCD type");
    if (p.counts[i] == 0 || p.counts[i] > 1000000) refuse("field '" + p.fields[i] + "': COUNT out of [1, 1000000]");
    step += s * p.counts[i];
  }
  for (const char* axis : {"x", "y", "z"}) {
    const auto it = std::find(p.fields.begin(), p.fields.end(), axis);
    if (it == p.fields.end()) refuse(std::string("no field ") + axis + " (the pipeline needs x, y, z)");
    const std::size_t i = static_cast<std::size_t>(it - p.fields.begin());
    if (p.types[i] != "F" || p.sizes[i] != 4 || p.counts[i] != 1)
      refuse(std::string("field ") + axis + " is not one float32 (TYPE F, SIZE 4, COUNT 1)");
  }
  return step;
}

// The two little-endian sizes at the start of binary_compressed data.
void compressedSizes(const std::string& path, std::uint64_t offset, std::uint32_t& packed, std::uint32_t& unpacked) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[8];
  in.seekg(static_cast<std::streamoff>(offset));
  if (!in.read(reinterpret_cast<char*>(b), 8)) refuse("truncated: binary_compressed data without its sizes");
  packed = b[0] | b[1] << 8 | b[2] << 16 | static_cast<std::uint32_t>(b[3]) << 24;
  unpacked = b[4] | b[5] << 8 | b[6] << 16 | static_cast<std::uint32_t>(b[7]) << 24;
}

CloudFileCheck checkPcd(const std::string& path, const CloudFileLimits& limits) {
  const Head h = readHead(path, limits.max_header_bytes);
  std::size_t offset = 0;
  const PcdHeader p = parsePcd(headerLines(h, "DATA", offset, "PCD"));
  const std::uint64_t step = pcdPointStep(p);
  if (mul(p.width, p.height) != p.points)
    refuse("WIDTH x HEIGHT (" + std::to_string(p.width) + " x " + std::to_string(p.height) + ") is not POINTS (" +
           std::to_string(p.points) + ")");
  const std::uint64_t blob = mul(p.points, step);
  checkLimits(p.points, add(blob, mul(p.points, 16)), limits);
  const std::uint64_t have = h.size - offset;
  const std::string promise = std::to_string(p.points) + " points of " + std::to_string(step) + " bytes";
  if (p.data == "binary") {
    checkDataSize(blob, have, promise);
  } else if (p.data == "binary_compressed") {
    std::uint32_t packed = 0, unpacked = 0;
    compressedSizes(path, offset, packed, unpacked);
    if (unpacked != blob)
      refuse("binary_compressed data unpacks to " + std::to_string(unpacked) + " bytes, " + promise + " are " +
             std::to_string(blob));
    if (packed == 0) refuse("binary_compressed data of 0 bytes");
    checkDataSize(add(8, packed), have, "its compressed block (" + std::to_string(packed) + " bytes) and sizes");
  } else if (p.data == "ascii") {
    std::uint64_t values = 0;
    for (auto c : p.counts) values += c;
    checkDataSize(asciiMinimum(mul(p.points, values)), have, promise + " in ascii");
  } else {
    refuse("DATA '" + p.data + "' is not ascii, binary or binary_compressed");
  }
  CloudFileCheck ok;
  ok.ok = true;
  ok.points = p.points;
  return ok;
}

// --- PLY ------------------------------------------------------------------------------------
struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::uint64_t fixed_bytes = 0, values = 0;  // per item, lists counted as empty
  std::vector<std::string> properties;
};

std::uint64_t plyTypeSize(const std::string& t) {
  static const std::map<std::string, std::uint64_t> sizes{
      {"char", 1},   {"uchar", 1}, {"short", 2}, {"ushort", 2}, {"int", 4},    {"uint", 4},    {"float", 4},
      {"double", 8}, {"int8", 1},  {"uint8", 1}, {"int16", 2},  {"uint16", 2}, {"int32", 4},   {"uint32", 4},
      {"float32", 4}, {"float64", 8}};
  const auto it = sizes.find(t);
  if (it == sizes.end()) refuse("PLY property type '" + t + "' unknown");
  return it->second;
}

void plyProperty(const std::vector<std::string>& w, std::vector<PlyElement>& elements) {
  if (elements.empty()) refuse("PLY property before any element");
  PlyElement& e = elements.back();
  if (w.size() == 5 && w[1] == "list") {  // list COUNT_TYPE ITEM_TYPE NAME
    e.fixed_bytes += plyTypeSize(w[2]);
    plyTypeSize(w[3]);
    e.values += 1;
    e.properties.push_back(w[4]);
  } else if (w.size() == 3) {
    e.fixed_bytes += plyTypeSize(w[1]);
    e.values += 1;
    e.properties.push_back(w[2]);
  } else {
    refuse("PLY property line '" + w[0] + " ...' malformed");
  }
}

std::vector<PlyElement> parsePly(const std::vector<std::string>& lines, std::string& format) {
  if (lines.empty() || tokens(lines[0]) != std::vector<std::string>{"ply"}) refuse("not a PLY file: no 'ply' first line");
  std::vector<PlyElement> elements;
  for (std::size_t i = 1; i + 1 < lines.size(); ++i) {
    const auto w = tokens(lines[i]);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format" && w.size() == 3) {
      format = w[1];
    } else if (w[0] == "element" && w.size() == 3) {
      elements.push_back({w[1], count(w[2], "element " + w[1] + " count"), 0, 0, {}});
    } else if (w[0] == "property") {
      plyProperty(w, elements);
    } else {
      refuse("PLY header line " + std::to_string(i + 1) + " not understood: '" + lines[i].substr(0, 40) + "'");
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    refuse("PLY format '" + format + "' is not ascii, binary_little_endian or binary_big_endian");
  return elements;
}

CloudFileCheck checkPly(const std::string& path, const CloudFileLimits& limits) {
  const Head h = readHead(path, limits.max_header_bytes);
  std::size_t offset = 0;
  std::string format;
  const std::vector<PlyElement> elements = parsePly(headerLines(h, "end_header", offset, "PLY"), format);
  const auto vertex = std::find_if(elements.begin(), elements.end(), [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex == elements.end()) refuse("PLY without a vertex element");
  for (const char* axis : {"x", "y", "z"})
    if (std::find(vertex->properties.begin(), vertex->properties.end(), axis) == vertex->properties.end())
      refuse(std::string("PLY vertex without property ") + axis + " (the pipeline needs x, y, z)");
  checkLimits(vertex->count, mul(vertex->count, add(vertex->fixed_bytes, 16)), limits);
  std::uint64_t needed = 0;
  for (const auto& e : elements)
    needed = add(needed, format == "ascii" ? asciiMinimum(mul(e.count, e.values)) : mul(e.count, e.fixed_bytes));
  checkDataSize(needed, h.size - offset, "the elements the header declares (" + std::to_string(vertex->count) + " vertices)");
  CloudFileCheck ok;
  ok.ok = true;
  ok.points = vertex->count;
  return ok;
}

}  // namespace

CloudFileCheck checkCloudFile(const std::string& path, const CloudFileLimits& limits) {
  try {
    if (endsWith(path, ".pcd")) return checkPcd(path, limits);
    if (endsWith(path, ".ply")) return checkPly(path, limits);
    refuse("not a .pcd or .ply file");
  } catch (const Refusal& r) {
    CloudFileCheck bad;
    bad.reason = r.what();
    return bad;
  }
}

}  // namespace orchard_pcp
