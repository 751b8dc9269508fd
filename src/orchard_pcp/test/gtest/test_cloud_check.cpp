// The .pcd / .ply pre-check (cloud_check.h) on generated files: valid ones pass and load; empty,
// truncated (at every byte), random, huge-count and degenerate ones are refused with a reason,
// and loadCloud never crashes on any of them.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "orchard_pcp/cloud_check.h"
#include "orchard_pcp/cloud_io.h"

using namespace orchard_pcp;

namespace {

class CloudCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // PCL's own errors on the bad files
    char tmpl[] = "/tmp/pcp_cloud_check_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { std::system(("rm -rf '" + dir_ + "'").c_str()); }

  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  std::string write(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary) << bytes;
    return path(name);
  }
  static std::string read(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  // A small valid cloud saved by PCL in `kind` (ascii, binary, binary_compressed, ply_ascii, ply_binary).
  std::string valid(const std::string& kind) const {
    Cloud c;
    for (int i = 0; i < 12; ++i) c.push_back(Point(0.1f * i, -0.2f * i, 1.0f + 0.05f * i));
    c.width = 12;
    c.height = 1;
    const std::string ext = kind.rfind("ply", 0) == 0 ? ".ply" : ".pcd";
    const std::string f = path("valid_" + kind + ext);
    if (kind == "ascii") pcl::io::savePCDFileASCII(f, c);
    if (kind == "binary") pcl::io::savePCDFileBinary(f, c);
    if (kind == "binary_compressed") pcl::io::savePCDFileBinaryCompressed(f, c);
    if (kind == "ply_ascii") pcl::io::savePLYFileASCII(f, c);
    if (kind == "ply_binary") pcl::io::savePLYFileBinary(f, c);
    return f;
  }
  // Refused by the check, with a reason containing `word`, and loadCloud says so naming the file.
  void expectRefused(const std::string& f, const std::string& word) const {
    const CloudFileCheck r = checkCloudFile(f);
    EXPECT_FALSE(r.ok) << f;
    EXPECT_NE(r.reason.find(word), std::string::npos) << f << ": '" << r.reason << "' lacks '" << word << "'";
    try {
      loadCloud(f);
      ADD_FAILURE() << f << " loaded";
    } catch (const CloudFileRefused& e) {
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    }
  }
  // loadCloud either loads, or throws (refused or unreadable): it must not crash.
  static void loadsOrThrows(const std::string& f) {
    try {
      loadCloud(f);
    } catch (const std::exception&) {
    }
  }
  std::string dir_;
};

const char* kKinds[] = {"ascii", "binary", "binary_compressed", "ply_ascii", "ply_binary"};

}  // namespace

TEST_F(CloudCheck, ValidFilesPassAndLoad) {
  for (const char* kind : kKinds) {
    const std::string f = valid(kind);
    const CloudFileCheck r = checkCloudFile(f);
    EXPECT_TRUE(r.ok) << kind << ": " << r.reason;
    EXPECT_EQ(r.points, 12u) << kind;
    EXPECT_EQ(loadCloud(f)->size(), 12u) << kind;
  }
}

TEST_F(CloudCheck, EmptyFileRefused) {
  expectRefused(write("empty.pcd", ""), "empty");
  expectRefused(write("empty.ply", ""), "empty");
  expectRefused(path("missing.pcd"), "cannot be opened");
  expectRefused(write("cloud.xyz", "1 2 3\n"), "not a .pcd or .ply");
}

// Every prefix of every valid file: binary data cut anywhere is refused; an ascii file may lose
// only its last characters and still pass, then PCL reads or refuses it without crashing.
TEST_F(CloudCheck, TruncatedAtEveryByteRefusedOrHarmless) {
  for (const char* kind : kKinds) {
    const std::string whole = read(valid(kind));
    const std::string f = path(std::string("cut_") + kind + (std::string(kind).rfind("ply", 0) == 0 ? ".ply" : ".pcd"));
    const bool ascii = std::string(kind).find("ascii") != std::string::npos;
    const std::size_t data = whole.find(std::string(kind).rfind("ply", 0) == 0 ? "end_header\n" : "\nDATA ");
    ASSERT_NE(data, std::string::npos) << kind;
    for (std::size_t n = 0; n < whole.size(); ++n) {
      std::ofstream(f, std::ios::binary | std::ios::trunc) << whole.substr(0, n);
      const CloudFileCheck r = checkCloudFile(f);
      if (n <= data || !ascii) {
        EXPECT_FALSE(r.ok) << kind << " cut at " << n << " of " << whole.size();
      }
      if (!r.ok) {
        EXPECT_FALSE(r.reason.empty());
      }
      loadsOrThrows(f);
    }
  }
}

TEST_F(CloudCheck, RandomBytesRefused) {
  std::mt19937 rng(5);
  for (int i = 0; i < 200; ++i) {
    std::string bytes(1 + rng() % 4096, '\0');
    for (auto& b : bytes) b = static_cast<char>(rng());
    for (const char* ext : {".pcd", ".ply"}) {
      const std::string f = write("random" + std::to_string(i) + ext, bytes);
      const CloudFileCheck r = checkCloudFile(f);
      EXPECT_FALSE(r.ok) << f;
      EXPECT_FALSE(r.reason.empty());
      loadsOrThrows(f);
    }
  }
}

// A valid header over random data: the sizes agree, so it passes; PCL reads garbage, no crash.
TEST_F(CloudCheck, ValidHeaderRandomDataDoesNotCrash) {
  std::mt19937 rng(9);
  for (const char* kind : {"binary", "binary_compressed"}) {
    std::string bytes = read(valid(kind));
    const std::size_t data = bytes.find("\n", bytes.find("\nDATA ") + 1) + 1;
    for (int i = 0; i < 50; ++i) {
      for (std::size_t b = data + (std::string(kind) == "binary" ? 0 : 8); b < bytes.size(); ++b)
        bytes[b] = static_cast<char>(rng());
      loadsOrThrows(write(std::string("noise_") + kind + ".pcd", bytes));
    }
  }
}

TEST_F(CloudCheck, HugeDeclaredCountsRefusedAtOnce) {
  // 187 bytes of ascii PCD that declare two billion points.
  std::string ascii = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2000000000\nHEIGHT 1\n"
                      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2000000000\nDATA ascii\n0 0 0\n1 1 1\n";
  expectRefused(write("huge_ascii.pcd", ascii), "2000000000 points");
  CloudFileLimits roomy;
  roomy.max_points = 4000000000ull;
  roomy.max_bytes = ~0ull;
  const CloudFileCheck r = checkCloudFile(path("huge_ascii.pcd"), roomy);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("truncated"), std::string::npos) << r.reason;  // the bytes are not there either
  std::string binary = ascii;
  binary.replace(binary.find("ascii"), 5, "binary");
  expectRefused(write("huge_binary.pcd", binary), "points");
  std::string overflow = ascii;
  overflow.replace(overflow.find("WIDTH 2000000000"), 16, "WIDTH 999999999999999999");
  expectRefused(write("overflow.pcd", overflow), "WIDTH x HEIGHT");
  CloudFileLimits tight;
  tight.max_bytes = 100;
  EXPECT_NE(checkCloudFile(valid("binary"), tight).reason.find("MiB"), std::string::npos);
  expectRefused(write("huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\n"
                                  "property float x\nproperty float y\nproperty float z\nend_header\n"),
                "points");
  expectRefused(write("faces.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                   "property float z\nelement face 100000000\nproperty list uchar int vertex_indices\n"
                                   "end_header\n0 0 0\n"),
                "truncated");
}

TEST_F(CloudCheck, DegenerateHeadersRefused) {
  const std::string xyz = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  auto pcd = [&](const std::string& head, const std::string& rest) {
    return "VERSION 0.7\n" + head + rest + "0 0 0\n";
  };
  const std::string one = "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n";
  expectRefused(write("zero.pcd", pcd(xyz, "WIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n")), "no points");
  expectRefused(write("no_z.pcd", pcd("FIELDS x y\nSIZE 4 4\nTYPE F F\n", one)), "no field z");
  expectRefused(write("double_x.pcd", pcd("FIELDS x y z\nSIZE 8 4 4\nTYPE F F F\n", one)), "float32");
  expectRefused(write("size3.pcd", pcd("FIELDS x y z i\nSIZE 4 4 4 3\nTYPE F F F U\n", one)), "not a PCD type");
  expectRefused(write("mismatch.pcd", pcd("FIELDS x y z\nSIZE 4 4\nTYPE F F F\n", one)), "SIZE");
  expectRefused(write("wxh.pcd", pcd(xyz, "WIDTH 2\nHEIGHT 1\nPOINTS 1\nDATA ascii\n")), "WIDTH x HEIGHT");
  expectRefused(write("data.pcd", pcd(xyz, "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA lzma\n")), "DATA 'lzma'");
  expectRefused(write("no_points.pcd", pcd(xyz, "WIDTH 1\nHEIGHT 1\nDATA ascii\n")), "without POINTS");
  expectRefused(write("count.pcd", pcd(xyz, "WIDTH one\nHEIGHT 1\nPOINTS 1\nDATA ascii\n")), "not a count");
  expectRefused(write("long.pcd", std::string(1 << 17, '#') + "\n" + pcd(xyz, one)), "no 'DATA' line");
  const std::string vertex = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n";
  expectRefused(write("no_vertex.ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n"), "vertex");
  expectRefused(write("no_z.ply", vertex + "end_header\n0 0\n"), "property z");
  expectRefused(write("zero.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                  "property float z\nend_header\n"),
                "no points");
  expectRefused(write("format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"), "format");
  expectRefused(write("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n"),
                "float128");
  expectRefused(write("not.ply", "plyx\nend_header\n"), "no 'ply'");
}
