// The fast stages give the same bits on every instruction set (isa.h): each kernel on random
// inputs of every tail length, each fast stage and the whole fast pipeline on synthetic scenes,
// portable against AVX2. On a CPU without AVX2 only the choice tests run (the others skip).
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>

#include "kernels.h"
#include "orchard_pcp/config.h"
#include "orchard_pcp/isa.h"
#include "orchard_pcp/pipeline.h"
#include "orchard_pcp/stages.h"
#include "scenes.h"

using namespace orchard_pcp;
using stages::fast::kernels;

namespace {

// Runs f with the fast stages on `isa`, then restores the active one.
template <typename F>
auto on(Isa isa, F f) {
  const Isa saved = activeIsa();
  EXPECT_TRUE(useIsa(isa));
  auto out = f();
  useIsa(saved);
  return out;
}

#define REQUIRE_SIMD() \
  if (!isaAvailable(Isa::kAvx2)) GTEST_SKIP() << "no AVX2 + FMA on this CPU or build: the portable path only"

template <typename T>
bool sameBits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// How many points differ in any bit of x, y, z (sizes must match).
int differingPoints(const Cloud& a, const Cloud& b) {
  int d = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d += !(sameBits(a[i].x, b[i].x) && sameBits(a[i].y, b[i].y) && sameBits(a[i].z, b[i].z));
  return d;
}

// A tree scene large enough for the grid paths (> 1024 points): ground, two trunks with crowns.
Cloud treeScene() {
  test::Scene s;
  s.noise = 0.004f;
  s.ground(1.0f, -1.3f, 1.3f, 1.8f, 3.4f, 0.02f);
  s.cylinder(1.0f, -0.45f, 2.5f, 0.05f, 1.0f, 0.012f);
  s.cylinder(1.0f, 0.45f, 2.5f, 0.06f, 1.2f, 0.012f);
  s.blob(-0.45f, -0.4f, 2.45f, 0.35f, 4000);
  s.blob(0.45f, -0.6f, 2.45f, 0.4f, 5000);
  s.finish();
  return s.cloud;
}

struct Soa {
  std::vector<float> x, y, z;
};

Soa randomSoa(std::mt19937& rng, int n, float extent) {
  std::uniform_real_distribution<float> u(-extent, extent);
  Soa s;
  for (int i = 0; i < n + 8; ++i) {  // + 8: the kernels may read up to a block past the end
    s.x.push_back(u(rng));
    s.y.push_back(u(rng));
    s.z.push_back(u(rng));
  }
  return s;
}

}  // namespace

TEST(Isa, ChoiceFollowsTheEnvironment) {
  std::string why;
  EXPECT_EQ(chooseIsa(nullptr, Isa::kAvx2, why), Isa::kAvx2);
  EXPECT_NE(why.find("best"), std::string::npos) << why;
  EXPECT_EQ(chooseIsa("baseline", Isa::kAvx2, why), Isa::kBaseline);
  EXPECT_EQ(why, "baseline (ORCHARD_PCP_ISA=baseline)");
  EXPECT_EQ(chooseIsa("avx2", Isa::kBaseline, why), Isa::kBaseline);  // no AVX2: refused, said why
  EXPECT_NE(why.find("no AVX2"), std::string::npos) << why;
  EXPECT_EQ(chooseIsa("avx512", Isa::kAvx2, why), Isa::kAvx2);
  EXPECT_NE(why.find("ignored"), std::string::npos) << why;
  EXPECT_EQ(chooseIsa("", Isa::kBaseline, why), Isa::kBaseline);
  Isa isa;
  EXPECT_FALSE(parseIsa("AVX2", isa));
  EXPECT_TRUE(parseIsa("avx2", isa));
  EXPECT_EQ(isa, Isa::kAvx2);
}

TEST(Isa, ActiveOneIsTheChoiceAtStart) {
  const char* env = std::getenv("ORCHARD_PCP_ISA");
  std::string why;
  const Isa best = isaAvailable(Isa::kAvx2) ? Isa::kAvx2 : Isa::kBaseline;
  const Isa chosen = chooseIsa(env, best, why);
  EXPECT_EQ(activeIsa(), chosen);
  EXPECT_EQ(isaChoice(), why);
  EXPECT_STREQ(kernels().name, isaName(activeIsa()));
  EXPECT_TRUE(isaAvailable(Isa::kBaseline));
  EXPECT_TRUE(useIsa(Isa::kBaseline));
  EXPECT_EQ(activeIsa(), Isa::kBaseline);
  EXPECT_STREQ(kernels().name, "baseline");
  EXPECT_EQ(useIsa(Isa::kAvx2), isaAvailable(Isa::kAvx2));
  useIsa(chosen);
}

// test_pcp_core_portable runs the whole binary with ORCHARD_PCP_ISA=baseline: every stage test
// then checks the portable path; without it, the start picks the best the CPU has.
TEST(Isa, EnvironmentForcesThePortablePath) {
  const char* env = std::getenv("ORCHARD_PCP_ISA");
  if (env != nullptr && std::string(env) == "baseline") {
    EXPECT_EQ(activeIsa(), Isa::kBaseline);
    EXPECT_STREQ(kernels().name, "baseline");
  } else if (env == nullptr) {
    EXPECT_EQ(activeIsa(), isaAvailable(Isa::kAvx2) ? Isa::kAvx2 : Isa::kBaseline);
  }
}

TEST(IsaKernels, DistanceSelectionAndSumsSameBits) {
  REQUIRE_SIMD();
  std::mt19937 rng(7);
  for (int n : {0, 1, 3, 7, 8, 9, 15, 16, 17, 31, 47, 64, 100, 613}) {
    const Soa c = randomSoa(rng, n, 0.1f);
    auto run = [&] {
      std::vector<float> d2(n + 8), packed(n + 8, -1.0f);
      kernels().squared_distances(c.x.data(), c.y.data(), c.z.data(), n, 0.01f, -0.02f, 0.005f, d2.data());
      const float t = n ? d2[n / 2] : 0.01f;  // a value present: ties at the threshold
      const int below = kernels().count_below(d2.data(), n, t);
      const int kept = kernels().compact_below(d2.data(), n, t, packed.data());
      packed.resize(kept);
      d2.resize(n);
      return std::make_tuple(d2, below, packed, kernels().sum_sqrt(d2.data(), n));
    };
    const auto a = on(Isa::kBaseline, run), b = on(Isa::kAvx2, run);
    EXPECT_EQ(std::memcmp(std::get<0>(a).data(), std::get<0>(b).data(), n * sizeof(float)), 0) << n;
    EXPECT_EQ(std::get<1>(a), std::get<1>(b)) << n;
    EXPECT_EQ(std::get<2>(a), std::get<2>(b)) << n;
    EXPECT_EQ(static_cast<int>(std::get<2>(a).size()), std::get<1>(a)) << n;
    EXPECT_TRUE(sameBits(std::get<3>(a), std::get<3>(b))) << n << ": " << std::get<3>(a) << " vs " << std::get<3>(b);
  }
}

TEST(IsaKernels, MlsSumsSameBits) {
  REQUIRE_SIMD();
  std::mt19937 rng(11);
  const float frame[12] = {0.6f, 0.8f, 0.0f, -0.8f, 0.6f, 0.0f, 0.0f, 0.0f, 1.0f, 0.001f, -0.002f, 0.0005f};
  for (int n : {0, 1, 3, 5, 6, 8, 9, 13, 16, 23, 47, 90}) {
    const Soa c = randomSoa(rng, n, 0.05f);
    auto run = [&] {
      std::vector<float> ox(n + 8), oy(n + 8), oz(n + 8);
      const int k = kernels().neighbours_within(c.x.data(), c.y.data(), c.z.data(), n, 0.0f, 0.01f, 0.0f, 0.0025f,
                                                ox.data(), oy.data(), oz.data());
      ox.resize(k);
      oy.resize(k);
      oz.resize(k);
      std::array<double, 9> m{};
      kernels().raw_moments(c.x.data(), c.y.data(), c.z.data(), n, m.data());
      stages::fast::QuadSums q;
      kernels().quad_sums(c.x.data(), c.y.data(), c.z.data(), n, frame, 0.0025f, q);
      std::vector<double> sums(m.begin(), m.end());
      sums.insert(sums.end(), q.mono, q.mono + 15);
      sums.insert(sums.end(), q.b, q.b + 6);
      return std::make_tuple(ox, oy, oz, sums);
    };
    const auto a = on(Isa::kBaseline, run), b = on(Isa::kAvx2, run);
    EXPECT_EQ(std::get<0>(a), std::get<0>(b)) << n;
    EXPECT_EQ(std::get<1>(a), std::get<1>(b)) << n;
    EXPECT_EQ(std::get<2>(a), std::get<2>(b)) << n;
    const auto& sa = std::get<3>(a);
    const auto& sb = std::get<3>(b);
    for (std::size_t i = 0; i < sa.size(); ++i)
      EXPECT_TRUE(sameBits(sa[i], sb[i])) << "n " << n << " sum " << i << ": " << sa[i] << " vs " << sb[i];
  }
}

TEST(IsaKernels, PlaneCountSame) {
  REQUIRE_SIMD();
  std::mt19937 rng(3);
  const float plane[4] = {0.01f, 0.99995f, 0.0f, -0.02f};
  for (int n : {0, 5, 8, 29, 1000}) {
    const Soa c = randomSoa(rng, n, 0.1f);
    auto run = [&] { return kernels().count_plane(c.x.data(), c.y.data(), c.z.data(), n, plane, 0.05f); };
    EXPECT_EQ(on(Isa::kBaseline, run), on(Isa::kAvx2, run)) << n;
  }
}

TEST(IsaStages, OutliersAndMlsSameBits) {
  REQUIRE_SIMD();
  const Cloud scene = treeScene();
  Cloud voxels;
  stages::voxelGrid(scene, 0.01, voxels);
  ASSERT_GT(voxels.size(), 4000u);  // the voxel hash path, not the brute force of small clouds
  auto knn = [&] {
    std::vector<float> d;
    stages::meanKnnDistances(voxels, 50, d, 0.01);
    return d;
  };
  const auto da = on(Isa::kBaseline, knn), db = on(Isa::kAvx2, knn);
  ASSERT_EQ(da.size(), db.size());
  EXPECT_EQ(std::memcmp(da.data(), db.data(), da.size() * sizeof(float)), 0);
  for (int order : {0, 1, 2}) {
    auto mls = [&] {
      Cloud out;
      stages::mlsGrid(voxels, 0.05, order, out);
      return out;
    };
    const Cloud a = on(Isa::kBaseline, mls), b = on(Isa::kAvx2, mls);
    ASSERT_EQ(a.size(), b.size()) << order;
    EXPECT_EQ(differingPoints(a, b), 0) << "order " << order;
  }
}

TEST(IsaStages, GroundSame) {
  REQUIRE_SIMD();
  const Cloud::Ptr scene(new Cloud(treeScene()));
  auto ground = [&] {
    Eigen::Vector4f plane;
    std::vector<int> inliers;
    const bool found = stages::groundPlaneFast(scene, GroundConfig(), -Eigen::Vector3f::UnitY(), plane, inliers);
    return std::make_tuple(found, plane, inliers);
  };
  const auto a = on(Isa::kBaseline, ground), b = on(Isa::kAvx2, ground);
  ASSERT_TRUE(std::get<0>(a));
  EXPECT_EQ(std::get<0>(a), std::get<0>(b));
  EXPECT_TRUE(sameBits(std::get<1>(a), std::get<1>(b)));
  EXPECT_EQ(std::get<2>(a), std::get<2>(b));
}

// The whole fast chain (and the orchard overlays over it) on a scene of two trees.
TEST(IsaPipeline, FastConfigurationsSameResults) {
  REQUIRE_SIMD();
  const Cloud scene = treeScene();
  std::vector<Config> configs{Config::fast()};
#ifdef ORCHARD_PCP_CONFIG_DIR
  for (const char* overlay : {"/pcp_leafy.yaml", "/pcp_leafless.yaml"})
    configs.push_back(loadConfigFile(std::string(ORCHARD_PCP_CONFIG_DIR) + overlay, Config::fast()));
#endif
  for (std::size_t c = 0; c < configs.size(); ++c) {
    const Pipeline pipeline(configs[c]);
    const Result a = on(Isa::kBaseline, [&] { return pipeline.process(scene); });
    const Result b = on(Isa::kAvx2, [&] { return pipeline.process(scene); });
    ASSERT_EQ(a.stages.size(), b.stages.size());
    for (std::size_t s = 0; s < a.stages.size(); ++s) EXPECT_EQ(a.stages[s].points, b.stages[s].points) << c;
    EXPECT_TRUE(sameBits(a.ground_plane, b.ground_plane)) << c;
    ASSERT_EQ(a.clusters.size(), b.clusters.size()) << c;
    int accepted = 0;
    for (std::size_t i = 0; i < a.clusters.size(); ++i) {
      const TreeCluster &x = a.clusters[i], &y = b.clusters[i];
      EXPECT_EQ(x.status, y.status);
      EXPECT_EQ(x.indices, y.indices);
      EXPECT_TRUE(sameBits(x.height, y.height)) << x.height << " vs " << y.height;
      EXPECT_TRUE(sameBits(x.centroid, y.centroid));
      EXPECT_TRUE(sameBits(x.trunk_diameter, y.trunk_diameter));
      EXPECT_TRUE(sameBits(x.crown_width, y.crown_width));
      accepted += x.status == ClusterStatus::kAccepted;
    }
    EXPECT_GE(accepted, 1) << "config " << c << ": the scene has trees to find";
    EXPECT_EQ(differingPoints(*a.objects, *b.objects), 0) << c;
  }
}
