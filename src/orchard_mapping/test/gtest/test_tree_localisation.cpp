// Tree and row localisation (paper sec. 4.3): clustering, splitting touching crowns, centres, row
// direction from the data (rotated orchards, missing trees, uneven spacing), waypoints.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "orchard_mapping/tree_localisation.h"

using namespace orchard_mapping;

namespace
{
const double kRes = 0.05;

struct SyntheticTree
{
  double x, y;          // stem
  double height;        // crown top above the ground
  double crown_radius;  // horizontal
  double top_dx = 0.0, top_dy = 0.0;  // crown offset from the stem
  bool trunk = false;   // trunk voxels mapped (seen from the side)
};

// Voxel centres (unique, on the kRes grid) of a crown ellipsoid's upper surface and, optionally, a
// trunk column; the crown is centred at the stem plus the offset.
void addTree(const SyntheticTree& t, std::set<std::tuple<long, long, long>>* voxels)
{
  const double rz = 0.35 * t.height, zc = t.height - rz;
  for (int i = 0; i < 20000; ++i)
  {
    const double u = (i + 0.5) / 20000.0;  // golden-angle spiral over the upper hemisphere
    const double polar = std::acos(1.0 - u), az = i * 2.399963;
    const double px = t.x + t.top_dx + t.crown_radius * std::sin(polar) * std::cos(az);
    const double py = t.y + t.top_dy + t.crown_radius * std::sin(polar) * std::sin(az);
    const double pz = zc + rz * std::cos(polar);
    voxels->emplace(std::floor(px / kRes), std::floor(py / kRes), std::floor(pz / kRes));
  }
  if (t.trunk)
    for (double z = 0.06; z < zc; z += kRes)
      voxels->emplace(std::floor(t.x / kRes), std::floor(t.y / kRes), std::floor(z / kRes));
}

std::vector<Point3> toCenters(const std::set<std::tuple<long, long, long>>& voxels)
{
  std::vector<Point3> out;
  for (const auto& v : voxels)
    out.push_back(Point3{ (std::get<0>(v) + 0.5) * kRes, (std::get<1>(v) + 0.5) * kRes, (std::get<2>(v) + 0.5) * kRes });
  return out;
}

// A rows x per_row orchard at angle (deg), with removed slots, ground voxels and vegetation.
std::vector<SyntheticTree> orchard(int rows, int per_row, double row_spacing, double tree_spacing, double angle_deg,
                                   const std::set<int>& missing, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> height(1.5, 3.0), radius(0.4, 0.6), jitter(-0.05, 0.05);
  const double a = angle_deg * M_PI / 180.0;
  std::vector<SyntheticTree> trees;
  for (int r = 0; r < rows; ++r)
    for (int j = 0; j < per_row; ++j)
    {
      const double h = height(rng), rad = radius(rng), jx = jitter(rng), jy = jitter(rng);
      if (missing.count(r * per_row + j))
        continue;
      const double u = j * tree_spacing, v = r * row_spacing;
      SyntheticTree t;
      t.x = u * std::cos(a) - v * std::sin(a) + jx;
      t.y = u * std::sin(a) + v * std::cos(a) + jy;
      t.height = h;
      t.crown_radius = rad;
      trees.push_back(t);
    }
  return trees;
}

std::vector<Point3> scene(const std::vector<SyntheticTree>& trees, bool ground)
{
  std::set<std::tuple<long, long, long>> voxels;
  for (const auto& t : trees)
    addTree(t, &voxels);
  std::vector<Point3> out = toCenters(voxels);
  if (ground)
  {
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (const auto& t : trees)
    {
      xmin = std::min(xmin, t.x);
      xmax = std::max(xmax, t.x);
      ymin = std::min(ymin, t.y);
      ymax = std::max(ymax, t.y);
    }
    for (double x = xmin - 2.0; x < xmax + 2.0; x += 2 * kRes)
      for (double y = ymin - 2.0; y < ymax + 2.0; y += 2 * kRes)
        out.push_back(Point3{ x, y, 0.025 });
    for (double x = 0.0; x < 0.4; x += kRes)  // a vegetation clump 0.4 m tall
      for (double z = 0.075; z < 0.4; z += kRes)
        out.push_back(Point3{ xmin + 0.75 + x, ymin + 2.0, z });
  }
  return out;
}

// Nearest estimate for each truth tree: max deviation, and whether the match is one to one.
double maxDeviation(const std::vector<SyntheticTree>& truth, const Localisation& loc, bool* one_to_one)
{
  std::set<std::size_t> used;
  double worst = 0.0;
  for (const auto& t : truth)
  {
    std::size_t best = 0;
    double best_d = 1e9;
    for (std::size_t k = 0; k < loc.trees.size(); ++k)
    {
      const double d = std::hypot(loc.trees[k].x - t.x, loc.trees[k].y - t.y);
      if (d < best_d)
      {
        best_d = d;
        best = k;
      }
    }
    used.insert(best);
    worst = std::max(worst, best_d);
  }
  *one_to_one = used.size() == truth.size() && loc.trees.size() == truth.size();
  return worst;
}
}  // namespace

TEST(Localisation, DefaultWorldFindsEveryTreeAndRow)
{
  const auto truth = orchard(3, 5, 4.0, 1.5, 0.0, {}, 1);
  Localisation loc;
  ASSERT_EQ(localiseTrees(scene(truth, true), kRes, LocalisationConfig(), &loc), "");
  bool one_to_one;
  EXPECT_LT(maxDeviation(truth, loc, &one_to_one), 0.03);
  EXPECT_TRUE(one_to_one);
  ASSERT_EQ(loc.rows.size(), 3u);
  // 6 m rows stacked over 8 m: the principal axis of the whole layout would be y; rows are along x.
  EXPECT_NEAR(loc.row_direction, 0.0, 0.02);
  for (const auto& t : loc.trees)
    EXPECT_EQ(t.row, static_cast<int>(std::lround(t.y / 4.0))) << "tree " << t.id;
  // Ids row by row, along the row.
  for (std::size_t k = 1; k < loc.trees.size(); ++k)
  {
    if (loc.trees[k].row == loc.trees[k - 1].row)
    {
      EXPECT_GT(loc.trees[k].x, loc.trees[k - 1].x);
    }
  }
  for (const auto& t : loc.trees)
  {
    EXPECT_GT(t.height, 1.4);
    EXPECT_LT(t.height, 3.1);
    EXPECT_GT(t.crown_width, 0.7);
    EXPECT_LT(t.crown_width, 1.4);
  }
}

TEST(Localisation, RotatedOrchardWithMissingTrees)
{
  // 6 rows x 12 trees at 30 deg, 2 missing (one pair adjacent: a 4.5 m gap in a row).
  const auto truth = orchard(6, 12, 4.0, 1.5, 30.0, { 17, 18, 50 }, 2);
  Localisation loc;
  ASSERT_EQ(localiseTrees(scene(truth, true), kRes, LocalisationConfig(), &loc), "");
  bool one_to_one;
  EXPECT_LT(maxDeviation(truth, loc, &one_to_one), 0.03);
  EXPECT_TRUE(one_to_one);
  EXPECT_EQ(loc.trees.size(), 69u);
  EXPECT_EQ(loc.rows.size(), 6u);
  EXPECT_NEAR(loc.row_direction, 30.0 * M_PI / 180.0, 0.01);
  const double a = 30.0 * M_PI / 180.0;
  for (const auto& t : loc.trees)
  {
    const double across = -t.x * std::sin(a) + t.y * std::cos(a);
    EXPECT_EQ(t.row, static_cast<int>(std::lround(across / 4.0)));
  }
}

TEST(Localisation, SteepAngleAndUnevenSpacing)
{
  std::vector<SyntheticTree> truth = orchard(3, 6, 3.5, 1.6, -70.0, {}, 3);
  // Uneven spacing: shift some trees along their row.
  const double a = -70.0 * M_PI / 180.0;
  for (std::size_t k = 0; k < truth.size(); k += 4)
  {
    truth[k].x += 0.3 * std::cos(a);
    truth[k].y += 0.3 * std::sin(a);
  }
  Localisation loc;
  ASSERT_EQ(localiseTrees(scene(truth, false), kRes, LocalisationConfig(), &loc), "");
  bool one_to_one;
  EXPECT_LT(maxDeviation(truth, loc, &one_to_one), 0.03);
  EXPECT_TRUE(one_to_one);
  EXPECT_EQ(loc.rows.size(), 3u);
  EXPECT_NEAR(loc.row_direction, a, 0.02);
}

TEST(Localisation, TouchingCrownsAreSplitByTheirTops)
{
  std::vector<SyntheticTree> truth(2);
  truth[0] = SyntheticTree{ 0.0, 0.0, 2.5, 0.75 };
  truth[1] = SyntheticTree{ 1.3, 0.05, 2.2, 0.75 };  // crowns overlap by 0.2 m
  Localisation loc;
  ASSERT_EQ(localiseTrees(scene(truth, false), kRes, LocalisationConfig(), &loc), "");
  EXPECT_EQ(loc.clusters, 1u);
  EXPECT_EQ(loc.split_clusters, 1u);
  bool one_to_one;
  EXPECT_LT(maxDeviation(truth, loc, &one_to_one), 0.03);
  EXPECT_TRUE(one_to_one);
}

TEST(Localisation, GroundVegetationAndNoiseAreNotTrees)
{
  std::vector<SyntheticTree> truth = orchard(1, 3, 4.0, 1.5, 0.0, {}, 4);
  std::vector<Point3> pts = scene(truth, true);
  for (int i = 0; i < 10; ++i)  // a small speckle cluster at crown height
    pts.push_back(Point3{ 10.0 + 0.05 * (i % 3), 10.0, 1.5 + 0.05 * (i / 3) });
  for (int i = 0; i < 60; ++i)  // a low bush 0.6-0.9 m tall: not a tree (min_tree_height)
    pts.push_back(Point3{ -3.0 + 0.05 * (i % 6), 2.0 + 0.05 * (i / 6 % 5), 0.625 + 0.05 * (i / 30) });
  Localisation loc;
  ASSERT_EQ(localiseTrees(pts, kRes, LocalisationConfig(), &loc), "");
  EXPECT_EQ(loc.trees.size(), 3u);
  EXPECT_EQ(loc.rejected_clusters, 2u);
  EXPECT_EQ(loc.rows.size(), 1u);
}

TEST(Localisation, CentreMethods)
{
  // Crown offset 0.15 m from the stem; the trunk is mapped.
  std::vector<SyntheticTree> truth(1);
  truth[0] = SyntheticTree{ 2.0, 3.0, 2.5, 0.6, 0.15, 0.0, true };
  std::set<std::tuple<long, long, long>> voxels;
  addTree(truth[0], &voxels);
  // An asymmetric branch widens the bounding box on one side only.
  for (double x = 0.0; x < 0.5; x += kRes)
    voxels.emplace(std::floor((2.0 + 0.75 + x) / kRes), std::floor(3.0 / kRes), std::floor(1.2 / kRes));
  const std::vector<Point3> pts = toCenters(voxels);
  LocalisationConfig c;
  Localisation loc;
  c.centre_method = "auto";
  ASSERT_EQ(localiseTrees(pts, kRes, c, &loc), "");
  ASSERT_EQ(loc.trees.size(), 1u);
  EXPECT_TRUE(loc.trees[0].has_stem);
  EXPECT_EQ(loc.trees[0].centre_source, "stem");
  EXPECT_NEAR(loc.trees[0].x, 2.0, 0.03);
  EXPECT_NEAR(loc.trees[0].y, 3.0, 0.03);
  c.centre_method = "top";
  ASSERT_EQ(localiseTrees(pts, kRes, c, &loc), "");
  EXPECT_NEAR(loc.trees[0].x, 2.15, 0.03);
  c.centre_method = "bbox";
  ASSERT_EQ(localiseTrees(pts, kRes, c, &loc), "");
  EXPECT_NEAR(loc.trees[0].x, 0.5 * ((2.15 - 0.6) + (2.75 + 0.45)), 0.06);
  // Without trunk voxels "auto" falls back to the top and "stem" too.
  truth[0].trunk = false;
  voxels.clear();
  addTree(truth[0], &voxels);
  c.centre_method = "stem";
  ASSERT_EQ(localiseTrees(toCenters(voxels), kRes, c, &loc), "");
  EXPECT_FALSE(loc.trees[0].has_stem);
  EXPECT_EQ(loc.trees[0].centre_source, "top");
}

TEST(Localisation, VoxelsHighInTheTrunkBandAreNotAStem)
{
  // Seen from the scouting altitude: branch-base voxels 0.45-0.9 m up under the crown, no base.
  std::vector<SyntheticTree> truth(1);
  truth[0] = SyntheticTree{ 1.0, 1.0, 2.5, 0.6 };
  std::set<std::tuple<long, long, long>> voxels;
  addTree(truth[0], &voxels);
  for (double z = 0.46; z < 0.9; z += kRes)
    voxels.emplace(std::floor(1.05 / kRes), std::floor(1.0 / kRes), std::floor(z / kRes));
  Localisation loc;
  ASSERT_EQ(localiseTrees(toCenters(voxels), kRes, LocalisationConfig(), &loc), "");
  ASSERT_EQ(loc.trees.size(), 1u);
  EXPECT_FALSE(loc.trees[0].has_stem);
  EXPECT_EQ(loc.trees[0].centre_source, "top");
}

TEST(Localisation, InvalidConfigNamesTheField)
{
  Localisation loc;
  LocalisationConfig c;
  c.cluster_tolerance = 0.0;
  EXPECT_NE(localiseTrees({}, kRes, c, &loc).find("cluster_tolerance"), std::string::npos);
  c = LocalisationConfig();
  c.centre_method = "middle";
  EXPECT_NE(localiseTrees({}, kRes, c, &loc).find("centre_method"), std::string::npos);
  c = LocalisationConfig();
  c.stem_max_z = c.stem_min_z;
  EXPECT_NE(localiseTrees({}, kRes, c, &loc).find("stem_max_z"), std::string::npos);
  EXPECT_NE(localiseTrees({}, 0.0, LocalisationConfig(), &loc).find("resolution"), std::string::npos);
  EXPECT_EQ(localiseTrees({}, kRes, LocalisationConfig(), &loc), "");  // empty map: no trees, no error
  EXPECT_TRUE(loc.trees.empty());
}

TEST(EstimateRows, SingleRowSingleTreeAndSquareGrid)
{
  double a;
  std::vector<int> rows;
  estimateRows({ 0.0 }, { 0.0 }, 1.0, &a, &rows);
  EXPECT_EQ(rows, std::vector<int>{ 0 });
  // One row at 45 deg with uneven gaps.
  estimateRows({ 0.0, 1.0, 2.2, 3.0, 4.5 }, { 0.0, 1.0, 2.2, 3.0, 4.5 }, 1.0, &a, &rows);
  EXPECT_NEAR(a, M_PI / 4.0, 1e-9);
  EXPECT_EQ(rows, std::vector<int>(5, 0));
  // Rows 4 m apart along y = const, 10 trees per row: rows along x.
  std::vector<double> x, y;
  for (int r = 0; r < 4; ++r)
    for (int j = 0; j < 10; ++j)
    {
      x.push_back(1.5 * j);
      y.push_back(4.0 * r + 0.02 * ((j * 7) % 3 - 1));
    }
  estimateRows(x, y, 1.0, &a, &rows);
  EXPECT_NEAR(a, 0.0, 0.01);
  for (std::size_t i = 0; i < rows.size(); ++i)
    EXPECT_EQ(rows[i], static_cast<int>(i / 10));
}

TEST(Waypoints, CollectionPosesFaceTheirTreesLaneByLane)
{
  const auto truth = orchard(3, 5, 4.0, 1.5, 0.0, {}, 5);
  Localisation loc;
  ASSERT_EQ(localiseTrees(scene(truth, false), kRes, LocalisationConfig(), &loc), "");
  std::vector<CollectionWaypoint> wps;
  CollectionConfig cc;
  ASSERT_EQ(collectionWaypoints(loc, cc, &wps), "");
  ASSERT_EQ(wps.size(), loc.trees.size());
  std::set<std::uint32_t> seen;
  int last_lane = -1;
  for (const auto& w : wps)
  {
    seen.insert(w.tree_id);
    const MapTree& t = loc.trees[w.tree_id];
    // Rows 0 and 1 from the lane between them, row 2 from its outer lane.
    EXPECT_EQ(w.side, t.row == 1 ? -1 : 1);
    const int lane = t.row + (w.side > 0 ? 1 : 0);
    EXPECT_GE(lane, last_lane);
    last_lane = lane;
    const double d = std::hypot(w.pose.x - t.x, w.pose.y - t.y);
    EXPECT_NEAR(d, w.stand_off, 1e-9);
    EXPECT_GE(d, 0.5 * t.crown_width + cc.drone_radius + cc.clearance - 1e-9);
    EXPECT_LE(d, cc.max_range - cc.range_margin + 1e-9);
    // Facing the tree, camera horizontal at half the tree's height.
    const double facing = std::atan2(t.y - w.pose.y, t.x - w.pose.x);
    EXPECT_NEAR(std::remainder(w.pose.yaw - facing, 2 * M_PI), 0.0, 1e-9);
    EXPECT_NEAR(w.pose.z, std::max(0.5 * t.height, cc.min_altitude), 1e-9);
    EXPECT_NEAR(w.pose.x, t.x, 0.03);  // straight across the row (rows along x)
    if (w.fits)
    {
      const double half_v = (0.5 * cc.vfov_deg - cc.fov_margin_deg) * M_PI / 180.0;
      EXPECT_LE(std::atan2(std::max(w.pose.z, t.height - w.pose.z), d), half_v + 1e-9);
    }
  }
  EXPECT_EQ(seen.size(), loc.trees.size());
  // Alternating along the lanes: row 0 forward (+x), row 1 backward.
  EXPECT_LT(wps[0].pose.x, wps[1].pose.x);
  EXPECT_GT(wps[5].pose.x, wps[6].pose.x);
  CollectionConfig bad;
  bad.vfov_deg = 180.0;
  EXPECT_NE(collectionWaypoints(loc, bad, &wps).find("vfov_deg"), std::string::npos);
}

// The poses are the drone's (base_link); the camera, mounted ahead of and below it, is where the
// FoV and range were computed for, and the body keeps the clearances.
TEST(Waypoints, CollectionPosesAreTheDronesWithTheCameraMounted)
{
  const auto truth = orchard(3, 5, 4.0, 1.5, 0.0, {}, 5);
  Localisation loc;
  ASSERT_EQ(localiseTrees(scene(truth, false), kRes, LocalisationConfig(), &loc), "");
  CollectionConfig bare, mounted;
  mounted.camera_mount_x = 0.1;
  mounted.camera_mount_z = -0.05;
  std::vector<CollectionWaypoint> a, b;
  ASSERT_EQ(collectionWaypoints(loc, bare, &a), "");
  ASSERT_EQ(collectionWaypoints(loc, mounted, &b), "");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < b.size(); ++i)
  {
    const MapTree& t = loc.trees[b[i].tree_id];
    const double cx = b[i].pose.x + 0.1 * std::cos(b[i].pose.yaw), cy = b[i].pose.y + 0.1 * std::sin(b[i].pose.yaw);
    EXPECT_NEAR(std::hypot(cx - t.x, cy - t.y), b[i].stand_off, 1e-9);       // the camera's stand-off
    EXPECT_NEAR(b[i].pose.z - 0.05, std::max(0.5 * t.height, mounted.min_altitude), 1e-9);  // camera height
    EXPECT_NEAR(std::hypot(b[i].pose.x - t.x, b[i].pose.y - t.y), b[i].stand_off + 0.1, 1e-9);
    EXPECT_GE(b[i].stand_off + 0.1, 0.5 * t.crown_width + mounted.drone_radius + mounted.clearance - 1e-9);
    if (b[i].fits && a[i].fits)
      EXPECT_NEAR(b[i].stand_off, a[i].stand_off, 1e-9);  // the view needs the same camera stand-off
  }
  CollectionConfig bad;
  bad.camera_mount_x = 2.0;
  EXPECT_NE(collectionWaypoints(loc, bad, &b).find("camera_mount_x"), std::string::npos);
}

TEST(Waypoints, LanePassFliesEveryLaneFacingEachRowFromBothSides)
{
  const auto truth = orchard(3, 5, 4.0, 1.5, 30.0, {}, 6);
  Localisation loc;
  ASSERT_EQ(localiseTrees(scene(truth, false), kRes, LocalisationConfig(), &loc), "");
  std::vector<Pose4> lane;
  LanePassConfig lc;
  ASSERT_EQ(lanePassWaypoints(loc, lc, &lane), "");
  ASSERT_EQ(lane.size(), 4u * 3u);  // two passes per row, two poses per pass
  const double a = loc.row_direction;
  std::vector<double> lanes;
  for (std::size_t k = 0; k < lane.size(); k += 2)
  {
    const double across0 = -lane[k].x * std::sin(a) + lane[k].y * std::cos(a);
    const double across1 = -lane[k + 1].x * std::sin(a) + lane[k + 1].y * std::cos(a);
    EXPECT_NEAR(across0, across1, 1e-9);  // parallel to the rows
    EXPECT_DOUBLE_EQ(lane[k].z, lc.altitude);
    lanes.push_back(across0);
    // Every lane is mid-way between rows (or half a spacing outside them): >= 1.9 m from any tree.
    for (const auto& t : loc.trees)
      EXPECT_GT(std::fabs(-t.x * std::sin(a) + t.y * std::cos(a) - across0), 1.9);
  }
  EXPECT_NEAR(lanes.front(), loc.rows[0].across - 2.0, 0.1);
  EXPECT_NEAR(lanes.back(), loc.rows[2].across + 2.0, 0.1);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
