// OctoMap streams and files: round trips, and malformed ones refused without crashing.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "orchard_plumbing/octree_io.h"

namespace orchard_plumbing
{
namespace
{
// A free 2 x 2 x 1 m box at 0.1 m with an occupied 0.6 m wide column in it.
std::unique_ptr<octomap::OcTree> sample()
{
  std::unique_ptr<octomap::OcTree> tree(new octomap::OcTree(0.1));
  for (double x = 0.05; x < 2.0; x += 0.1)
    for (double y = 0.05; y < 2.0; y += 0.1)
      for (double z = 0.05; z < 1.0; z += 0.1)
        tree->updateNode(octomap::point3d(x, y, z), std::hypot(x - 1.0, y - 1.0) < 0.3, true);
  tree->updateInnerOccupancy();
  return tree;
}

void expectSameOccupancy(const octomap::OcTree& a, const octomap::OcTree& b)
{
  std::size_t checked = 0;
  for (auto it = a.begin_leafs(), end = a.end_leafs(); it != end; ++it, ++checked)
  {
    const octomap::OcTreeNode* n = b.search(it.getCoordinate());
    ASSERT_NE(n, nullptr);
    EXPECT_EQ(a.isNodeOccupied(*it), b.isNodeOccupied(n));
  }
  EXPECT_GT(checked, 10u);
  EXPECT_DOUBLE_EQ(a.getResolution(), b.getResolution());
}

std::vector<std::int8_t> fullData(const octomap::OcTree& tree)
{
  std::stringstream s;
  tree.writeData(s);
  const std::string bytes = s.str();
  return std::vector<std::int8_t>(bytes.begin(), bytes.end());
}

std::string writeFile(const std::string& name, const std::string& bytes)
{
  const std::string path = testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

const char kBinaryHeader[] = "# Octomap OcTree binary file\nid OcTree\nsize 1\nres 0.05\ndata\n";
}  // namespace

TEST(OctreeIo, BinaryRoundTrip)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  std::vector<std::int8_t> data;
  octreeToBinaryData(*tree, &data);
  std::string error;
  OctreeStreamInfo info;
  std::unique_ptr<octomap::OcTree> back = octreeFromMessage(true, "OcTree", 0.1, data, &error, &info);
  ASSERT_TRUE(back) << error;
  expectSameOccupancy(*tree, *back);
  std::uint64_t occupied = 0;
  for (auto it = back->begin_leafs(), end = back->end_leafs(); it != end; ++it)
    if (back->isNodeOccupied(*it))
      occupied += std::uint64_t(1) << (3 * (16 - it.getDepth()));
  EXPECT_GT(occupied, 0u);
  EXPECT_EQ(info.occupied_voxels, occupied);
  // Any occupancy tree's binary stream reads the same (octomap_msgs::binaryMsgToMap).
  EXPECT_TRUE(octreeFromMessage(true, "ColorOcTree", 0.1, data, &error)) << error;
}

TEST(OctreeIo, FullRoundTrip)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  std::string error;
  OctreeStreamInfo info;
  std::unique_ptr<octomap::OcTree> back = octreeFromMessage(false, "OcTree", 0.1, fullData(*tree), &error, &info);
  ASSERT_TRUE(back) << error;
  expectSameOccupancy(*tree, *back);
  EXPECT_GT(info.occupied_voxels, 0u);
  EXPECT_FALSE(octreeFromMessage(false, "NoSuchTree", 0.1, fullData(*tree), &error));
  EXPECT_NE(error.find("NoSuchTree"), std::string::npos);
  EXPECT_FALSE(octreeFromMessage(false, "ColorOcTree", 0.1, fullData(*tree), &error));
}

TEST(OctreeIo, MalformedMessagesAreRefused)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  std::vector<std::int8_t> data;
  octreeToBinaryData(*tree, &data);
  std::string error;
  EXPECT_FALSE(octreeFromMessage(true, "OcTree", 0.1, {}, &error));
  EXPECT_NE(error.find("empty"), std::string::npos);
  EXPECT_FALSE(octreeFromMessage(true, "OcTree", 0.0, data, &error));
  EXPECT_NE(error.find("resolution"), std::string::npos);
  EXPECT_FALSE(octreeFromMessage(true, "OcTree", std::nan(""), data, &error));
  EXPECT_FALSE(octreeFromMessage(true, "Pointcloud", 0.1, data, &error));
  std::vector<std::int8_t> truncated(data.begin(), data.begin() + data.size() / 2);
  EXPECT_FALSE(octreeFromMessage(true, "OcTree", 0.1, truncated, &error));
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
  std::vector<std::int8_t> trailing = data;
  trailing.push_back(0);
  EXPECT_FALSE(octreeFromMessage(true, "OcTree", 0.1, trailing, &error));
  std::vector<std::int8_t> full_truncated = fullData(*tree);
  full_truncated.resize(full_truncated.size() - 3);
  EXPECT_FALSE(octreeFromMessage(false, "OcTree", 0.1, full_truncated, &error));
  // Every node claiming children, deeper than the tree's 16 levels.
  std::vector<std::int8_t> deep(2 * 40, static_cast<std::int8_t>(0xFF));
  EXPECT_FALSE(octreeFromMessage(true, "OcTree", 0.1, deep, &error));
  EXPECT_NE(error.find("deeper"), std::string::npos) << error;
  // Random bytes: refused or read, never a crash.
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> byte(-128, 127);
  for (int trial = 0; trial < 200; ++trial)
  {
    std::vector<std::int8_t> noise(1 + trial * 7);
    for (std::int8_t& b : noise)
      b = static_cast<std::int8_t>(byte(rng));
    octreeFromMessage(trial % 2 == 0, "OcTree", 0.05, noise, &error);
  }
}

TEST(OctreeIo, OneLeafNearTheRootCountsAllItsVoxels)
{
  // Root with one occupied child leaf (bit 1 alone): half the tree's extent a side, 8^15 voxels.
  const std::vector<std::int8_t> data = { 0x02, 0x00 };
  OctreeStreamInfo info;
  ASSERT_EQ(checkOctomapMessage(true, "OcTree", 0.05, data, &info), "");
  EXPECT_EQ(info.occupied_leaves, 1u);
  EXPECT_EQ(info.occupied_voxels, std::uint64_t(1) << 45);
}

TEST(OctreeIo, LoadMapFile)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  const std::string bt = testing::TempDir() + "orchard_plumbing_test.bt";
  const std::string ot = testing::TempDir() + "orchard_plumbing_test.ot";
  ASSERT_TRUE(tree->writeBinaryConst(bt));
  ASSERT_TRUE(tree->write(ot));
  std::string error;
  std::unique_ptr<octomap::OcTree> a = loadMapFile(bt, &error);
  ASSERT_TRUE(a) << error;
  expectSameOccupancy(*tree, *a);
  std::unique_ptr<octomap::OcTree> b = loadMapFile(ot, &error);
  ASSERT_TRUE(b) << error;
  expectSameOccupancy(*tree, *b);
  EXPECT_FALSE(loadMapFile(testing::TempDir() + "does_not_exist.bt", &error));
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
  EXPECT_FALSE(loadMapFile("map.pcd", &error));
  EXPECT_NE(error.find(".bt"), std::string::npos);
  std::remove(bt.c_str());
  std::remove(ot.c_str());
}

TEST(OctreeIo, SaveMapFileWritesWhatLoadMapFileReads)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  std::string error;
  for (const std::string ext : {".bt", ".ot"})
  {
    const std::string path = testing::TempDir() + "orchard_plumbing_saved" + ext;
    ASSERT_TRUE(saveMapFile(*tree, path, &error)) << error;
    std::unique_ptr<octomap::OcTree> back = loadMapFile(path, &error);
    ASSERT_TRUE(back) << error;
    expectSameOccupancy(*tree, *back);
    std::remove(path.c_str());
  }
  EXPECT_FALSE(saveMapFile(*tree, testing::TempDir() + "no_such_folder/map.bt", &error));
  EXPECT_NE(error.find("cannot create a temp file beside it"), std::string::npos) << error;
  EXPECT_FALSE(saveMapFile(*tree, testing::TempDir() + "map.pcd", &error));
  EXPECT_NE(error.find("must end in .bt"), std::string::npos) << error;
}

TEST(OctreeIo, BadMapFilesAreRefusedByName)
{
  std::string error;
  const std::string empty = writeFile("empty.bt", "");
  EXPECT_FALSE(loadMapFile(empty, &error));
  EXPECT_NE(error.find("empty.bt"), std::string::npos) << error;
  EXPECT_NE(error.find("0 bytes"), std::string::npos) << error;
  EXPECT_FALSE(loadMapFile(writeFile("noise.bt", "\x7f" "ELF random bytes\n\x01\x02"), &error));
  EXPECT_NE(error.find("first line"), std::string::npos) << error;
  EXPECT_FALSE(loadMapFile(writeFile("nodata.bt", "# Octomap OcTree binary file\nid OcTree\nres 0.1\n"), &error));
  EXPECT_NE(error.find("data"), std::string::npos) << error;
  EXPECT_FALSE(loadMapFile(writeFile("nores.bt", "# Octomap OcTree binary file\nid OcTree\ndata\n\x02"), &error));
  EXPECT_NE(error.find("res"), std::string::npos) << error;
  // A header then half a node record.
  EXPECT_FALSE(loadMapFile(writeFile("cut.bt", std::string(kBinaryHeader) + "\x03"), &error));
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
  // A .ot of another tree type.
  EXPECT_FALSE(loadMapFile(
      writeFile("color.ot", std::string("# Octomap OcTree file\nid ColorOcTree\nsize 1\nres 0.1\ndata\n") +
                                std::string(5, '\0')),
      &error));
  EXPECT_NE(error.find("ColorOcTree"), std::string::npos) << error;
  // Every truncation of a valid file is refused or read; none crashes.
  std::unique_ptr<octomap::OcTree> tree = sample();
  std::stringstream whole;
  tree->writeBinaryConst(whole);
  const std::string bytes = whole.str();
  for (std::size_t cut = 0; cut < bytes.size(); cut += 1 + bytes.size() / 97)
    loadMapFile(writeFile("cut_n.bt", bytes.substr(0, cut)), &error);
}

// A few hundred generated bad .bt / .ot files: each is read or refused with the file named; none
// crashes, throws or expands past the voxel limit.
namespace
{
std::vector<std::pair<std::string, std::string>> fuzzedMapFiles(const std::string& whole, const std::string& ext)
{
  std::vector<std::pair<std::string, std::string>> out;
  std::mt19937 rng(11);
  const std::size_t data_at = whole.find("data\n") + 5;
  for (std::size_t cut = 0; cut < whole.size(); cut += 1 + whole.size() / 90)
    out.emplace_back("cut" + ext, whole.substr(0, cut));
  for (std::size_t cut = data_at - 8; cut < data_at + 8 && cut < whole.size(); ++cut)
    out.emplace_back("cut_header" + ext, whole.substr(0, cut));
  for (int k = 0; k < 120; ++k)
  {
    std::string b = whole;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int f = 0; f < flips; ++f)
      b[rng() % b.size()] = static_cast<char>(rng() % 256);
    out.emplace_back("flipped" + ext, b);
  }
  for (int k = 0; k < 40; ++k)
  {
    std::string b(1 + rng() % 3000, '\0');
    for (char& c : b)
      c = static_cast<char>(rng() % 256);
    out.emplace_back("random" + ext, k % 2 ? whole.substr(0, data_at) + b : b);
  }
  const std::string body = whole.substr(data_at);
  const std::string first = whole.substr(0, whole.find('\n') + 1);
  for (const char* header : {"id OcTree\nsize 99999999999999\nres 0.1\ndata\n", "id OcTree\nsize 1\nres 0\ndata\n",
                             "id OcTree\nsize 1\nres -0.1\ndata\n", "id OcTree\nsize 1\nres nan\ndata\n",
                             "id OcTree\nsize 1\nres 1e-300\ndata\n", "id OcTree\nsize 1\nres 1e300\ndata\n",
                             "id OcTree\nsize -5\nres 0.1\ndata\n", "id \nsize 1\nres 0.1\ndata\n",
                             "id OcTree\nres 0.1\nres 0.2\ndata\ndata\n", "id OcTree\nsize 1\nres 0.1x\ndata\n"})
    out.emplace_back("header" + ext, first + header + body);
  return out;
}
}  // namespace

TEST(OctreeIo, FuzzedMapFilesAreReadOrRefusedByName)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  std::stringstream bt, ot;
  tree->writeBinaryConst(bt);
  tree->write(ot);
  std::size_t cases = 0, refused = 0;
  for (const auto& form : {std::make_pair(bt.str(), std::string(".bt")), std::make_pair(ot.str(), std::string(".ot"))})
  {
    for (const auto& c : fuzzedMapFiles(form.first, form.second))
    {
      const std::string path = writeFile("fuzz_" + c.first, c.second);
      std::string error;
      std::unique_ptr<octomap::OcTree> read;
      ASSERT_NO_THROW(read = loadMapFile(path, &error)) << c.first;
      ++cases;
      if (!read)
      {
        ++refused;
        EXPECT_NE(error.find(path), std::string::npos) << c.first << ": " << error;
        continue;
      }
      EXPECT_GT(read->getResolution(), 0.0) << c.first;
      EXPECT_TRUE(std::isfinite(read->getResolution())) << c.first;
      std::remove(path.c_str());
    }
  }
  EXPECT_GT(cases, 400u);
  EXPECT_GT(refused, cases / 2);
}

}  // namespace orchard_plumbing
