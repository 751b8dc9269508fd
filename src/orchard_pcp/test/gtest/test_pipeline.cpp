// The whole chain on small scenes with a known answer (paper sec. 6), the checks one by one, the
// options beyond the paper, and the fast configuration against the paper's.
#include <gtest/gtest.h>

#include "orchard_pcp/image_extent.h"
#include "orchard_pcp/pipeline.h"
#include "scenes.h"

using namespace orchard_pcp;

namespace {

constexpr float kCam = 1.0f;  // camera height above the ground (m): the ground is at optical y = 1

// Ground, two "trees" (cylinders 1.6 m and 2.0 m tall) 0.9 m apart at 2.5 m.
test::Scene twoTrees(double pitch_deg = 0.0) {
  test::Scene s;
  s.pitch_deg = pitch_deg;
  s.ground(kCam, -1.3f, 1.3f, 1.8f, 3.4f, 0.02f);
  s.cylinder(kCam, -0.45f, 2.5f, 0.12f, 1.6f, 0.015f);
  s.cylinder(kCam, 0.45f, 2.5f, 0.12f, 2.0f, 0.015f);
  s.finish();
  return s;
}

std::vector<const TreeCluster*> accepted(const Result& r) {
  std::vector<const TreeCluster*> out;
  for (const auto& c : r.clusters)
    if (c.status == ClusterStatus::kAccepted) out.push_back(&c);
  std::sort(out.begin(), out.end(), [](const TreeCluster* a, const TreeCluster* b) { return a->centroid.x() < b->centroid.x(); });
  return out;
}

}  // namespace

// A branch reaching 0.6 m from the stem toward the camera: the truth's crown width (twice the
// widest horizontal reach) is 1.2 m; across the view a side shows only the trunk's 0.24 m.
TEST(Pipeline, CrownWidthCountsTheReachTowardTheCamera) {
  test::Scene s = twoTrees();
  for (float t = 0.12f; t <= 0.6f; t += 0.015f)   // a 9 cm thick limb 1.2 m up, toward the camera
    for (float w = -0.045f; w <= 0.045f; w += 0.015f)
      for (float v = -0.045f; v <= 0.045f; v += 0.015f) s.add(0.45f + w, kCam - 1.2f + v, 2.5f - t);
  s.finish();
  Config horizontal;
  Config across;
  across.measure.crown_reach = CrownReach::kAcross;
  const Result ra = Pipeline{across}.process(s.cloud), rh = Pipeline{horizontal}.process(s.cloud);
  const auto a = accepted(ra), h = accepted(rh);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_LT(a[1]->crown_width, 0.35) << "across the view: the trunk's width";
  EXPECT_NEAR(h[1]->crown_width, 1.2, 0.08) << "horizontal (the default): the branch's reach";
  EXPECT_LT(h[0]->crown_width, 0.35) << "the other tree has no branch";
}

TEST(Pipeline, PlaneAndTwoCylinders) {
  const test::Scene s = twoTrees();
  const Pipeline p{Config()};
  const Result r = p.process(s.cloud);
  ASSERT_TRUE(r.ground_found);
  EXPECT_NEAR(r.ground_plane[3], kCam, 0.02);
  const auto trees = accepted(r);
  ASSERT_EQ(trees.size(), 2u);
  // Paper: extent (the ground's RANSAC band of 5 cm is lost at the base) + 0.30 m.
  EXPECT_NEAR(trees[0]->extent, 1.6 - 0.05, 0.04);
  EXPECT_NEAR(trees[1]->extent, 2.0 - 0.05, 0.04);
  EXPECT_NEAR(trees[0]->height, trees[0]->extent + 0.30, 1e-6);
  EXPECT_NEAR(trees[0]->stem.x(), -0.45, 0.05);
  EXPECT_NEAR(trees[1]->stem.x(), 0.45, 0.05);
  EXPECT_NEAR(trees[1]->stem.z(), 2.45, 0.08);
  EXPECT_NEAR(trees[1]->stem.y(), kCam, 0.02);  // stem at ground level
  EXPECT_NEAR(trees[1]->trunk_diameter, 0.24, 0.04);
  // A bare trunk's "crown": its width, within the stem axis' error (a few cm, from the visible front).
  EXPECT_NEAR(trees[1]->crown_width, 0.24, 0.08);
  EXPECT_NEAR(trees[1]->distance, 2.45, 0.1);
  // No ground point left in the trees.
  for (int i : trees[0]->indices) EXPECT_LT((*r.objects)[i].y, kCam - 0.03);
  // Stage timings, in the paper's order.
  std::vector<std::string> names;
  for (const auto& st : r.stages) names.push_back(st.name);
  EXPECT_EQ(names, (std::vector<std::string>{"nan", "voxel", "roi", "outliers", "mls", "ground", "clustering", "checks"}));
}

TEST(Pipeline, HeightAboveTheGround) {
  const test::Scene s = twoTrees();
  for (auto ref : {HeightReference::kPlane, HeightReference::kLocal}) {
    Config c;
    c.height.reference = ref;
    const Result r = Pipeline(c).process(s.cloud);
    const auto trees = accepted(r);
    ASSERT_EQ(trees.size(), 2u);
    EXPECT_NEAR(trees[0]->height, 1.6, 0.03);
    EXPECT_NEAR(trees[1]->height, 2.0, 0.03);
    EXPECT_NEAR(trees[1]->ground_level, -kCam, 0.02);  // along up = -y
  }
}

// Clutter along a row that RANSAC's 5 cm band keeps (a strip of grass 6-10 cm high touching both
// stems) joins the two trees into one cluster; ground/clearance removes it with the ground.
TEST(Pipeline, GroundClearanceSeparatesStemsJoinedByLowClutter) {
  test::Scene s = twoTrees();
  s.cloud.clear();
  s.ground(kCam, -1.3f, 1.3f, 1.8f, 3.4f, 0.02f);
  s.cylinder(kCam, -0.45f, 2.5f, 0.12f, 1.6f, 0.015f);
  s.cylinder(kCam, 0.45f, 2.5f, 0.12f, 2.0f, 0.015f);
  for (float x = -0.9f; x <= 0.9f; x += 0.02f)
    for (float h = 0.06f; h <= 0.10f; h += 0.02f)
      for (float z = 2.28f; z <= 2.34f; z += 0.02f) s.add(x, kCam - h, z);
  s.finish();
  Config c;   // the orchard configurations' choices: no outlier filter (it thins such a strip), plane heights
  c.outliers.enabled = false;
  c.height.reference = HeightReference::kPlane;
  const Result joined = Pipeline(c).process(s.cloud);
  const auto one_tree_of_two = accepted(joined);
  ASSERT_EQ(one_tree_of_two.size(), 1u);      // both stems and the strip: one "tree" 1.8 m wide
  EXPECT_GT(one_tree_of_two[0]->width, 1.5);
  EXPECT_EQ(joined.ground_clearance_removed, 0u);
  c.ground.clearance = 0.15;
  const Result r = Pipeline(c).process(s.cloud);
  const auto trees = accepted(r);
  ASSERT_EQ(trees.size(), 2u);
  EXPECT_GT(r.ground_clearance_removed, 200u);
  EXPECT_NEAR(trees[0]->height, 1.6, 0.03);   // the plane's height: nothing of the tree is lost
  EXPECT_NEAR(trees[1]->height, 2.0, 0.03);
  EXPECT_NEAR(trees[1]->trunk_diameter, 0.24, 0.04);
  for (const auto* t : trees)
    for (int i : t->indices) EXPECT_LT((*r.objects)[i].y, kCam - 0.15 + 0.01);
  // The 1.25 m check counts the cut: a 1.35 m tree (1.20 m left above the clearance) is still a tree.
  test::Scene low;
  low.ground(kCam, -1.3f, 1.3f, 1.8f, 3.4f, 0.02f);
  low.cylinder(kCam, 0.0f, 2.5f, 0.12f, 1.35f, 0.015f);
  low.finish();
  const auto one = accepted(Pipeline(c).process(low.cloud));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_NEAR(one[0]->height, 1.35, 0.03);
}

TEST(Pipeline, PartialClusterAtTheRoiBoundaryIsRejected) {
  test::Scene s;
  s.ground(kCam, -1.5f, 1.5f, 1.8f, 3.4f, 0.02f);
  s.cylinder(kCam, 0.0f, 2.5f, 0.12f, 1.8f, 0.015f);
  s.cylinder(kCam, 1.12f, 2.5f, 0.12f, 1.8f, 0.015f);  // the ROI's side is at 2.5 tan 25 = 1.166 m
  s.finish();
  const Result r = Pipeline(Config()).process(s.cloud);
  int partial = 0, ok = 0;
  for (const auto& c : r.clusters) {
    if (c.status == ClusterStatus::kPartial) {
      ++partial;
      EXPECT_GT(c.centroid.x(), 0.9);
      EXPECT_LT(c.min_boundary_distance, 0.05);
    }
    ok += c.status == ClusterStatus::kAccepted;
  }
  EXPECT_EQ(partial, 1);
  EXPECT_EQ(ok, 1);
}

TEST(Pipeline, ShortWideAndSmallClustersAreRejected) {
  test::Scene s;
  s.ground(kCam, -1.3f, 1.3f, 1.8f, 3.4f, 0.02f);
  s.cylinder(kCam, -0.8f, 2.4f, 0.12f, 1.0f, 0.015f);     // shorter than 1.25 m
  // Six touching columns in a zig-zag (no vertical plane): one cluster 1.5 m wide, 1.35 m tall.
  for (int k = 0; k < 6; ++k) s.cylinder(kCam, -0.35f + 0.25f * k, k % 2 ? 3.3f : 3.1f, 0.15f, 1.35f, 0.015f);
  s.cylinder(kCam, -0.2f, 2.2f, 0.06f, 0.3f, 0.015f);      // a few points only
  s.finish();
  const Result r = Pipeline(Config()).process(s.cloud);
  EXPECT_EQ(r.accepted(), 0u);
  bool short_seen = false, wide_seen = false, small_seen = false;
  for (const auto& c : r.clusters) {
    if (c.status == ClusterStatus::kTooShort && c.centroid.x() < -0.6) short_seen = true;
    if (c.status == ClusterStatus::kWiderThanTall && c.centroid.x() > 0.2) wide_seen = true;
    if (c.status == ClusterStatus::kTooFewPoints) small_seen = true;
  }
  EXPECT_TRUE(short_seen);
  EXPECT_TRUE(wide_seen);
  EXPECT_TRUE(small_seen);
  // The checks can be switched off one by one.
  Config c;
  c.checks.taller_than_wide = false;
  c.checks.min_height = 0.9;
  const Result r2 = Pipeline(c).process(s.cloud);
  EXPECT_EQ(r2.accepted(), 2u);
}

TEST(Pipeline, GravityAxisMeasuresTrueHeightWithATiltedCamera) {
  const double pitch = 20.0;
  const test::Scene s = twoTrees(pitch);
  Config c;
  c.roi.half_angle_y_deg = 50.0;
  c.height.reference = HeightReference::kPlane;
  c.height.axis = HeightAxis::kGravity;
  c.height.pitch_deg = pitch;
  const Result r = Pipeline(c).process(s.cloud);
  auto trees = accepted(r);
  ASSERT_EQ(trees.size(), 2u);
  EXPECT_NEAR(trees[0]->height, 1.6, 0.03);
  EXPECT_NEAR(trees[1]->height, 2.0, 0.03);
  // The same up vector given by the frame (as the nodelet does from tf).
  c.height.pitch_deg = 0.0;
  FrameInfo f;
  f.has_up = true;
  f.up = upFromPitch(pitch);
  const Result r2 = Pipeline(c).process(s.cloud, f);
  trees = accepted(r2);
  ASSERT_EQ(trees.size(), 2u);
  EXPECT_NEAR(trees[1]->height, 2.0, 0.03);
  // The paper's measure (extent along the camera's Y + 0.30 m): right with a level camera, off
  // with the tilted one; along gravity it is right again.
  Config paper;
  paper.roi.half_angle_y_deg = 50.0;
  // The Results stay alive: accepted() points into them.
  const Result r_level = Pipeline(paper).process(twoTrees().cloud), r_tilted = Pipeline(paper).process(s.cloud);
  paper.height.axis = HeightAxis::kGravity;
  paper.height.pitch_deg = pitch;
  const Result r_fixed = Pipeline(paper).process(s.cloud);
  const auto level = accepted(r_level), tilted = accepted(r_tilted), fixed = accepted(r_fixed);
  ASSERT_EQ(level.size(), 2u);
  ASSERT_EQ(tilted.size(), 2u);
  ASSERT_EQ(fixed.size(), 2u);
  EXPECT_GT(std::fabs(tilted[1]->height - level[1]->height), 0.05);
  EXPECT_NEAR(fixed[1]->height, level[1]->height, 0.02);
}

TEST(Pipeline, FastConfigurationGivesTheSameTrees) {
  const test::Scene s = twoTrees();
  const Result a = Pipeline(Config()).process(s.cloud);
  const Result b = Pipeline(Config::fast()).process(s.cloud);
  const auto ta = accepted(a), tb = accepted(b);
  ASSERT_EQ(ta.size(), 2u);
  ASSERT_EQ(tb.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT((ta[i]->centroid - tb[i]->centroid).norm(), 0.02);
    EXPECT_NEAR(ta[i]->height, tb[i]->height, 0.01);
  }
  EXPECT_EQ(b.stages.front().name, "nan_roi");
}

TEST(Pipeline, EveryStageCanBeSwitchedOffAndEmptyInputIsFine) {
  const test::Scene s = twoTrees();
  Config c;
  c.voxel.enabled = c.outliers.enabled = c.mls.enabled = c.ground.enabled = false;
  const Result r = Pipeline(c).process(s.cloud);
  EXPECT_FALSE(r.ground_found);
  EXPECT_EQ(r.stages.size(), 5u);  // nan, roi, ground (nothing removed), clustering, checks
  Cloud empty;
  for (const Config& cfg : {Config(), Config::fast()}) {
    const Result e = Pipeline(cfg).process(empty);
    EXPECT_EQ(e.clusters.size(), 0u);
  }
}

TEST(Pipeline, SaturatedDepthIsDroppedBeforeTheVoxelGridWithAWarning) {
  // A real D435i frame holds pixels at the 16-bit maximum (65.535 m): without the range gate the
  // voxel grid over a 65 m extent overflowed and passed every point through to MLS.
  const test::Scene s = twoTrees();
  Cloud noisy = s.cloud;
  for (int k = 0; k < 20000; ++k) {
    const float u = static_cast<float>(k % 200) / 200.0f - 0.5f, v = static_cast<float>(k / 200) / 100.0f - 0.5f;
    noisy.push_back(Point(65.535f * u, 65.535f * v, 65.535f));
  }
  for (const Config& c : {Config(), Config::fast()}) {
    const Pipeline p{c};
    const Result clean = p.process(s.cloud), saturated = p.process(noisy);
    EXPECT_TRUE(clean.warnings.empty());
    ASSERT_EQ(accepted(saturated).size(), accepted(clean).size());
    for (std::size_t i = 0; i < accepted(clean).size(); ++i)
      EXPECT_FLOAT_EQ(accepted(saturated)[i]->height, accepted(clean)[i]->height);
    if (c.order == Order::kPaper) {   // crop_first's ROI drops them first: nothing to say
      ASSERT_EQ(saturated.warnings.size(), 1u);
      EXPECT_NE(saturated.warnings[0].find("20000 points farther than range_max 10 m"), std::string::npos)
          << saturated.warnings[0];
    }
  }
}

TEST(Pipeline, AVoxelGridTooLargeForItsIndexIsRefusedWithAWarning) {
  Config c;
  c.range_max = 1000.0;
  test::Scene s = twoTrees();
  Cloud wide = s.cloud;
  wide.push_back(Point(-500.0f, -400.0f, 600.0f));   // within range_max, 1000 m apart
  wide.push_back(Point(500.0f, 400.0f, 10.0f));
  const Result r = Pipeline{c}.process(wide);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].find("frame not processed: a voxel grid of 0.02 m"), 0u) << r.warnings[0];
  EXPECT_TRUE(r.clusters.empty());
}

TEST(Pipeline, TrunkDiameterFromTheSilhouetteOfTheRawPixels) {
  // A 6 cm stem 2.2 m away seen by a 640 x 480 depth camera at 1 m: its trunk is 0.3 m above the
  // ground. Voxel centroids sit inside the silhouette, depth noise spreads points across it, and
  // flying pixels at its edges reach towards the wall: the silhouette's bearings see none of that.
  for (const bool flying : {false, true}) {
    const Cloud cloud = test::rayCastStem(kCam, 0.1f, 2.2f, 0.03f, 1.7f, 6.0f, flying);
    for (const Config& c : {Config(), Config::fast()}) {
      const Result r = Pipeline{c}.process(cloud);
      const auto trees = accepted(r);
      ASSERT_EQ(trees.size(), 1u) << "flying " << flying;
      EXPECT_NEAR(trees[0]->trunk_diameter, 0.06, 0.005) << "flying " << flying;
    }
  }
}

// An organized 640 x 480 image (NaN where a ray meets nothing within 8 m) of a level camera 1.2 m
// above flat ground, a 0.3 m wide, 2.4 m tall column 2.6 m ahead: vertical FOV vfov_deg.
Cloud organizedColumn(double vfov_deg) {
  const int w = 640, h = 480;
  const float f = static_cast<float>(0.5 * h / std::tan(vfov_deg * M_PI / 360.0)), cam = 1.2f;
  Cloud cloud;
  cloud.width = w;
  cloud.height = h;
  cloud.is_dense = false;
  cloud.points.resize(static_cast<std::size_t>(w) * h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float dx = (u - 0.5f * (w - 1)) / f, dy = (v - 0.5f * (h - 1)) / f;
      float z = std::numeric_limits<float>::quiet_NaN();
      if (dy > 0.0f && cam / dy < 8.0f) z = cam / dy;                       // the ground, y = cam
      const float zc = 2.45f;                                               // the column's front face
      if (std::fabs(dx * zc) <= 0.15f && cam - zc * dy <= 2.4f && dy * zc <= cam) z = zc;
      cloud.points[static_cast<std::size_t>(v) * w + u] = Point(dx * z, dy * z, z);
    }
  return cloud;
}

TEST(Pipeline, AnImageNarrowerThanTheRoiCutsTreesThatArePartial) {
  // The depth stream's 58 deg sees the 2.4 m column whole; the colour camera's 42 deg (the depth
  // aligned to colour) cuts its top inside the configured +-29 deg frustum: partial, no height.
  const ImageExtent wide = imageExtent(organizedColumn(58.0)), narrow = imageExtent(organizedColumn(42.0));
  ASSERT_TRUE(wide.known && narrow.known);
  EXPECT_NEAR(std::atan(narrow.tan_y) * 180.0 / M_PI, 21.0, 0.05);
  EXPECT_NEAR(std::atan(narrow.tan_x) * 180.0 / M_PI, std::atan(640.0 / 480.0 * std::tan(21.0 * M_PI / 180.0)) * 180.0 / M_PI, 0.05);
  const RoiConfig roi;
  EXPECT_EQ(fitRoiToImage(roi, wide).half_angle_y_deg, roi.half_angle_y_deg);   // as wide as the ROI: unchanged
  EXPECT_NEAR(fitRoiToImage(roi, narrow).half_angle_y_deg, 21.0, 0.05);
  EXPECT_FALSE(imageExtent(test::rayCastStem(kCam, 0.1f, 2.2f, 0.03f, 1.7f, 6.0f, false)).known);  // unorganized
  Config c;
  c.height.reference = HeightReference::kPlane;
  const Result seen = Pipeline{c}.process(organizedColumn(58.0));
  const auto whole = accepted(seen);
  ASSERT_EQ(whole.size(), 1u);
  EXPECT_NEAR(whole[0]->height, 2.4, 0.08);   // voxel and MLS round the top
  const Result cut = Pipeline{c}.process(organizedColumn(42.0));
  EXPECT_TRUE(accepted(cut).empty());
  bool partial = false;
  for (const TreeCluster& tc : cut.clusters) partial = partial || tc.status == ClusterStatus::kPartial;
  EXPECT_TRUE(partial);
}

TEST(Pipeline, APlaneFarFromUpIsNoGround) {
  // The ground out of view, a wall of crowns ahead: RANSAC's largest plane is the wall. It is not
  // removed as ground (the trees in front of it would lose their faces), and the frame says why.
  test::Scene s;
  for (float x = -1.0f; x <= 1.0f; x += 0.02f)
    for (float y = -1.0f; y <= 0.5f; y += 0.02f) s.add(x, y, 2.9f);
  s.cylinder(kCam, 0.0f, 2.2f, 0.12f, 1.6f, 0.01f);
  const Result r = Pipeline{Config()}.process(s.cloud);
  EXPECT_FALSE(r.ground_found);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.back().find("deg from up"), std::string::npos) << r.warnings.back();
  Config loose;
  loose.ground.max_tilt_deg = 90.0;   // the paper's RANSAC: any plane is the ground
  EXPECT_TRUE(Pipeline{loose}.process(s.cloud).ground_found);
}

TEST(Pipeline, AStemSeenCloseWithoutItsCrownIsMeasuredAsAStemView) {
  // A 6 cm stem 1.2 m from a camera 0.6 m high: the stem leaves the view at the top, so the tree is
  // not whole (no height), but its base and the bands from 0.3 m up are in view: the diameter is
  // measured, marked as a stem view. Flying pixels at its edges as a real D435i gives them.
  const Cloud cloud = test::rayCastStem(0.6f, 0.1f, 1.2f, 0.03f, 2.5f, 6.0f, true);
  for (const Config& base : {Config(), Config::fast()}) {
    const Result r = Pipeline{base}.process(cloud);
    EXPECT_TRUE(accepted(r).empty());
    const TreeCluster* stem = nullptr;
    for (const TreeCluster& tc : r.clusters)
      if (tc.trunk_view) stem = &tc;
    ASSERT_NE(stem, nullptr);
    EXPECT_NEAR(stem->trunk_diameter, 0.06, 0.005);
    Config off = base;
    off.measure.trunk_views = false;
    for (const TreeCluster& tc : Pipeline{off}.process(cloud).clusters) {
      EXPECT_FALSE(tc.trunk_view);
      EXPECT_TRUE(std::isnan(tc.trunk_diameter));
    }
  }
  // A stem whose base is out of view (the camera looks over it) gives no stem view.
  const Cloud high = test::rayCastStem(2.2f, 0.1f, 1.2f, 0.03f, 2.5f, 6.0f, true);
  for (const TreeCluster& tc : Pipeline{Config()}.process(high).clusters) EXPECT_FALSE(tc.trunk_view);
  // A clump of grass 0.45 m high and 0.24 m wide is no stem: it ends below the highest band.
  const Cloud clump = test::rayCastStem(0.6f, 0.1f, 1.2f, 0.12f, 0.45f, 6.0f, true);
  for (const TreeCluster& tc : Pipeline{Config()}.process(clump).clusters) EXPECT_FALSE(tc.trunk_view);
}

TEST(Pipeline, KeepsStageCloudsOnRequest) {
  const test::Scene s = twoTrees();
  const Result r = Pipeline(Config()).process(s.cloud, FrameInfo(), true);
  for (const char* name : {"voxel", "roi", "outliers", "mls"}) EXPECT_TRUE(r.stage_clouds.count(name)) << name;
  const Result r2 = Pipeline(Config()).process(s.cloud);
  EXPECT_TRUE(r2.stage_clouds.empty());
}
