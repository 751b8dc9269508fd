// Map (de)serialisation: round trips, and malformed messages rejected without crashing.
#include <cstdio>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "orchard_planner/map_io.h"
#include "orchard_planner/synthetic_map.h"

namespace orchard_planner
{
namespace
{
std::unique_ptr<octomap::OcTree> sample()
{
  std::unique_ptr<octomap::OcTree> tree(new octomap::OcTree(0.1));
  addBox(tree.get(), Vec3{ 0.0, 0.0, 0.0 }, Vec3{ 2.0, 2.0, 1.0 }, false);
  addCylinder(tree.get(), 1.0, 1.0, 0.3, 0.0, 1.0, true);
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
}  // namespace

TEST(MapIo, BinaryRoundTrip)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  std::vector<std::int8_t> data;
  octreeToBinaryData(*tree, &data);
  std::string error;
  std::unique_ptr<octomap::OcTree> back = octreeFromMessage(true, "OcTree", 0.1, data, &error);
  ASSERT_TRUE(back) << error;
  expectSameOccupancy(*tree, *back);
  // Any occupancy tree's binary stream reads the same (octomap_msgs::binaryMsgToMap).
  EXPECT_TRUE(octreeFromMessage(true, "ColorOcTree", 0.1, data, &error)) << error;
}

TEST(MapIo, FullRoundTrip)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  std::string error;
  std::unique_ptr<octomap::OcTree> back = octreeFromMessage(false, "OcTree", 0.1, fullData(*tree), &error);
  ASSERT_TRUE(back) << error;
  expectSameOccupancy(*tree, *back);
  EXPECT_FALSE(octreeFromMessage(false, "NoSuchTree", 0.1, fullData(*tree), &error));
  EXPECT_NE(error.find("NoSuchTree"), std::string::npos);
  EXPECT_FALSE(octreeFromMessage(false, "ColorOcTree", 0.1, fullData(*tree), &error));
}

TEST(MapIo, MalformedMessagesAreRejected)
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
  // Random bytes: rejected or read, never a crash.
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

TEST(MapIo, LoadMapFile)
{
  std::unique_ptr<octomap::OcTree> tree = sample();
  const std::string bt = testing::TempDir() + "orchard_planner_test.bt";
  const std::string ot = testing::TempDir() + "orchard_planner_test.ot";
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
  EXPECT_FALSE(loadMapFile("map.pcd", &error));
  EXPECT_NE(error.find(".bt"), std::string::npos);
  std::remove(bt.c_str());
  std::remove(ot.c_str());
}

}  // namespace orchard_planner
