// bench_insertion: ms per cloud and points/s of the mapping nodelet's scan insertion (ScanInserter)
// against octomap_server's per-ray insertion of the same clouds, at 640x480 and 1280x720 and at
// 0.05 m and 0.1 m, plus the agreement of the occupied voxels (paper section 4.2).
//
// The clouds: an analytic 15-tree orchard (ground, trunks, crown spheres) seen by a D435i-like
// depth camera (depth noise sigma = 0.005 z^2 and nothing beyond 3 m, as the simulator publishes),
// from the scouting altitude looking down and from a lane looking sideways. Each method maps the
// same sequence of clouds into its own fresh tree; the fast method's time includes the conversion
// from a sensor_msgs/PointCloud2 to the map frame, as in the nodelet.
//
//   bench_insertion [--frames N] [--only-fast]
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <unordered_set>
#include <vector>

#include <sensor_msgs/point_cloud2_iterator.h>
#include <orchard_plumbing/cloud_check.h>
#include <orchard_plumbing/cloud_layout.h>

#include "orchard_mapping/cloud_conversion.h"
#include "orchard_mapping/map_queries.h"
#include "orchard_mapping/scan_insertion.h"

using namespace orchard_mapping;

namespace
{
struct Sphere
{
  double x, y, z, r;
};
struct Tree
{
  double x, y, h, trunk_r, bound_r;
  std::vector<Sphere> crown;
};

std::vector<Tree> makeOrchard(unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<Tree> trees;
  for (int r = 0; r < 3; ++r)
    for (int j = 0; j < 5; ++j)
    {
      Tree t;
      t.x = 1.5 * j + 0.05 * (U(rng) - 0.5);
      t.y = 4.0 * r + 0.05 * (U(rng) - 0.5);
      t.h = 1.5 + 1.5 * U(rng);
      t.trunk_r = 0.02 + 0.02 * U(rng);
      t.bound_r = 0.0;
      const int n = 10;
      for (int k = 0; k < n; ++k)
      {
        const double z = t.h * (0.35 + 0.5 * U(rng)), az = 2.4 * k + U(rng), reach = 0.5 * (1.0 - z / t.h) + 0.15 * U(rng);
        Sphere s{ t.x + reach * std::cos(az), t.y + reach * std::sin(az), z, 0.15 + 0.12 * U(rng) };
        t.crown.push_back(s);
      }
      t.crown.push_back(Sphere{ t.x, t.y, t.h - 0.2, 0.2 });
      for (const auto& s : t.crown)
        t.bound_r = std::max(t.bound_r, std::hypot(s.x - t.x, s.y - t.y) + s.r);
      trees.push_back(t);
    }
  return trees;
}

// First hit along o + t d (t > 0), or +inf.
double castScene(const std::vector<Tree>& trees, const double o[3], const double d[3])
{
  double best = std::numeric_limits<double>::infinity();
  if (d[2] < 0.0)
    best = -o[2] / d[2];  // ground z = 0
  const double dxy2 = d[0] * d[0] + d[1] * d[1];
  for (const Tree& t : trees)
  {
    // 2D distance of the ray's line to the tree axis: quick reject against the bounding cylinder.
    if (dxy2 > 1e-12)
    {
      const double px = t.x - o[0], py = t.y - o[1];
      const double tc = (px * d[0] + py * d[1]) / dxy2;
      const double qx = px - tc * d[0], qy = py - tc * d[1];
      if (qx * qx + qy * qy > t.bound_r * t.bound_r)
        continue;
    }
    else if (std::hypot(o[0] - t.x, o[1] - t.y) > t.bound_r)
      continue;
    for (const Sphere& s : t.crown)
    {
      const double ox = o[0] - s.x, oy = o[1] - s.y, oz = o[2] - s.z;
      const double a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      const double b = ox * d[0] + oy * d[1] + oz * d[2];
      const double c = ox * ox + oy * oy + oz * oz - s.r * s.r;
      const double disc = b * b - a * c;
      if (disc < 0.0)
        continue;
      const double th = (-b - std::sqrt(disc)) / a;
      if (th > 1e-6 && th < best)
        best = th;
    }
    // Trunk: vertical cylinder from z = 0 to 0.4 h.
    if (dxy2 > 1e-12)
    {
      const double ox = o[0] - t.x, oy = o[1] - t.y;
      const double b = ox * d[0] + oy * d[1], c = ox * ox + oy * oy - t.trunk_r * t.trunk_r;
      const double disc = b * b - dxy2 * c;
      if (disc >= 0.0)
      {
        const double th = (-b - std::sqrt(disc)) / dxy2;
        const double z = o[2] + th * d[2];
        if (th > 1e-6 && th < best && z >= 0.0 && z <= 0.4 * t.h)
          best = th;
      }
    }
  }
  return best;
}

struct Camera
{
  int width, height;
  double hfov_deg, vfov_deg;
};

struct Frame
{
  sensor_msgs::PointCloud2 msg;
  RigidTransform T_map_optical;
  octomap::Pointcloud map_points;  // for the per-ray baseline (conversion not timed there)
  std::size_t valid = 0;
};

// Columns of R_map_optical: optical x (right), y (down), z (forward) in the map.
Frame render(const std::vector<Tree>& trees, const Camera& cam, const double pos[3], const double right[3],
             const double down[3], const double fwd[3], std::mt19937& rng)
{
  Frame f;
  sensor_msgs::PointCloud2& c = f.msg;
  c = orchard_plumbing::xyzRgbCloud(cam.width, cam.height);  // the simulator's layout
  c.header.frame_id = "camera_depth_optical_frame";
  c.is_dense = false;
  for (int i = 0; i < 3; ++i)
  {
    f.T_map_optical.r[3 * i + 0] = static_cast<float>(right[i]);
    f.T_map_optical.r[3 * i + 1] = static_cast<float>(down[i]);
    f.T_map_optical.r[3 * i + 2] = static_cast<float>(fwd[i]);
    f.T_map_optical.t[i] = static_cast<float>(pos[i]);
  }
  const double fx = 0.5 * cam.width / std::tan(0.5 * cam.hfov_deg * M_PI / 180.0);
  const double fy = 0.5 * cam.height / std::tan(0.5 * cam.vfov_deg * M_PI / 180.0);
  std::normal_distribution<double> N(0.0, 1.0);
  sensor_msgs::PointCloud2Iterator<float> X(c, "x"), Y(c, "y"), Z(c, "z");
  for (int r = 0; r < cam.height; ++r)
    for (int col = 0; col < cam.width; ++col, ++X, ++Y, ++Z)
    {
      const double u = (col - 0.5 * (cam.width - 1)) / fx, v = (r - 0.5 * (cam.height - 1)) / fy;
      const double d[3] = { u * right[0] + v * down[0] + fwd[0], u * right[1] + v * down[1] + fwd[1],
                            u * right[2] + v * down[2] + fwd[2] };
      double z = castScene(trees, pos, d);  // t along a ray with optical z = 1 is the depth
      if (!(z < 3.0) || z < 0.28)
      {
        *X = *Y = *Z = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      z += 0.005 * z * z * N(rng);  // the simulator's D435i error model: sigma = 0.005 z^2
      *X = static_cast<float>(u * z);
      *Y = static_cast<float>(v * z);
      *Z = static_cast<float>(z);
      f.map_points.push_back(static_cast<float>(pos[0] + z * d[0]), static_cast<float>(pos[1] + z * d[1]),
                             static_cast<float>(pos[2] + z * d[2]));
      ++f.valid;
    }
  return f;
}

enum View
{
  kScouting,  // the mission's mapping view: 3.5 m up (0.5 m above the tallest tree), straight down
  kLane,      // 1 m up in the lane between rows 0 and 1, looking horizontally at row 1
  kDense,     // 2.5 m up, straight down: every pixel sees the ground within 3 m (the worst case)
};
const char* kViewNames[3] = { "scouting", "lane", "dense" };

std::vector<Frame> sequence(const std::vector<Tree>& trees, const Camera& cam, View view, int frames)
{
  std::mt19937 rng(11 + view);
  std::vector<Frame> out;
  for (int k = 0; k < frames; ++k)
  {
    // Moving along the rows at 1.5 m/s, 15 Hz: 0.1 m between clouds.
    if (view == kLane)
    {
      const double pos[3] = { 0.5 + 0.1 * k, 2.0, 1.0 };
      const double right[3] = { 1, 0, 0 }, down[3] = { 0, 0, -1 }, fwd[3] = { 0, 1, 0 };
      out.push_back(render(trees, cam, pos, right, down, fwd, rng));
    }
    else
    {
      const double pos[3] = { 0.5 + 0.1 * k, 4.0 + 0.3 * std::sin(0.4 * k), view == kScouting ? 3.5 : 2.5 };
      const double right[3] = { 0, -1, 0 }, down[3] = { -1, 0, 0 }, fwd[3] = { 0, 0, -1 };
      out.push_back(render(trees, cam, pos, right, down, fwd, rng));
    }
  }
  return out;
}

std::unordered_set<std::uint64_t> occupied(const octomap::OcTree& tree)
{
  std::unordered_set<std::uint64_t> out;
  octomap::OcTreeKey k;
  for (const Point3& p : occupiedCenters(tree, CenterOptions()))
    if (tree.coordToKeyChecked(octomap::point3d(p.x, p.y, p.z), k))
      out.insert(KeySet::pack(k));
  return out;
}

double cpuSeconds()
{
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b)
{
  return std::chrono::duration<double>(b - a).count();
}
}  // namespace

int main(int argc, char** argv)
{
  int frames = 6;
  bool only_fast = false;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc)
      frames = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--only-fast"))
      only_fast = true;
    else
    {
      std::fprintf(stderr, "usage: bench_insertion [--frames N] [--only-fast]\n");
      return 2;
    }
  }
  const std::vector<Tree> trees = makeOrchard(5);
  const Camera cams[2] = { { 640, 480, 71.2, 58.0 }, { 1280, 720, 87.0, 58.0 } };
  std::printf("bench_insertion: %d clouds per view and camera into a fresh map, max range 3 m, one core\n", frames);
  std::printf("%-8s %-9s %4s %6s | %7s %7s %7s | %8s %8s %7s | %6s | %8s %8s %7s %7s | %5s %5s %5s %6s %6s\n",
              "view", "camera", "res", "valid", "cpu ms", "wall ms", "Mpts/s", "ray cpu", "ray wall", "Mpts/s",
              "ratio", "occ fast", "occ ray", "ray in", "fast in", "keys", "rays", "upd", "ends", "free");
  for (int v = 0; v < 3; ++v)
    for (const Camera& cam : cams)
    {
      const std::vector<Frame> clouds = sequence(trees, cam, static_cast<View>(v), frames);
      std::size_t valid = 0;
      for (const Frame& f : clouds)
        valid += f.valid;
      const double valid_fraction = valid / (static_cast<double>(clouds.size()) * cam.width * cam.height);
      for (double res : { 0.05, 0.1 })
      {
        octomap::OcTree fast_tree(res), ray_tree(res);
        ScanInserter inserter;
        double wall_fast = 0.0, cpu_fast = 0.0, wall_ray = 0.0, cpu_ray = 0.0;
        double t_keys = 0.0, t_rays = 0.0, t_update = 0.0;
        std::size_t free_keys = 0, end_voxels = 0;
        for (const Frame& f : clouds)
        {
          // As the nodelet: check the message, read the floats in place, transform on the fly.
          const auto a = std::chrono::steady_clock::now();
          const double ca = cpuSeconds();
          const float* data = nullptr;
          std::size_t stride = 0;
          if (!orchard_plumbing::checkCloud(f.msg).empty() || !denseFloatXYZ(f.msg, &data, &stride))
          {
            std::fprintf(stderr, "bench_insertion: bad cloud\n");
            return 1;
          }
          const InsertionStats is = inserter.insert(fast_tree, data, std::size_t(f.msg.width) * f.msg.height, stride,
                                                    f.T_map_optical, -1e30f, 1e30f);
          cpu_fast += cpuSeconds() - ca;
          wall_fast += seconds(a, std::chrono::steady_clock::now());
          t_keys += is.seconds_keys;
          t_rays += is.seconds_rays;
          t_update += is.seconds_update;
          free_keys += is.free_keys;
          end_voxels += is.end_voxels;
        }
        if (!only_fast)
          for (const Frame& f : clouds)
          {
            const auto a = std::chrono::steady_clock::now();
            const double ca = cpuSeconds();
            insertPerRay(ray_tree, f.map_points,
                         octomap::point3d(f.T_map_optical.t[0], f.T_map_optical.t[1], f.T_map_optical.t[2]),
                         inserter.config());
            cpu_ray += cpuSeconds() - ca;
            wall_ray += seconds(a, std::chrono::steady_clock::now());
          }
        const double n = static_cast<double>(clouds.size());
        const auto A = occupied(fast_tree);
        char name[32];
        std::snprintf(name, sizeof(name), "%dx%d", cam.width, cam.height);
        std::printf("%-8s %-9s %4.2f %5.0f%% | %7.2f %7.2f %7.1f |", kViewNames[v], name, res,
                    100.0 * valid_fraction, 1e3 * cpu_fast / n, 1e3 * wall_fast / n, valid / cpu_fast / 1e6);
        if (!only_fast)
        {
          const auto B = occupied(ray_tree);
          std::size_t common = 0;
          for (auto k : A)
            common += B.count(k);
          // Agreement both ways: per-ray voxels also in the fast map, fast voxels also in the per-ray map.
          const double in_fast = B.empty() ? 100.0 : 100.0 * common / B.size();
          const double in_ray = A.empty() ? 100.0 : 100.0 * common / A.size();
          std::printf(" %8.1f %8.1f %7.2f | %5.1fx | %8zu %8zu %6.2f%% %6.2f%% |", 1e3 * cpu_ray / n,
                      1e3 * wall_ray / n, valid / cpu_ray / 1e6, cpu_ray / cpu_fast, A.size(), B.size(), in_fast,
                      in_ray);
        }
        std::printf(" %5.2f %5.2f %5.2f %6.0f %6.0f\n", 1e3 * t_keys / n, 1e3 * t_rays / n, 1e3 * t_update / n,
                    end_voxels / n, free_keys / n);
        std::fflush(stdout);
      }
    }
  std::printf("fast = the nodelet's path: checkCloud + ScanInserter on the PointCloud2's floats (transform, end "
              "voxels, one ray per end voxel, one batch update); ms per cloud, CPU time of this thread (wall time "
              "beside it: the machine may be shared); Mpts/s = valid points per CPU second.\n"
              "per-ray = octomap_server's insertScan (a free and an occupied KeySet, one updateNode per key) on "
              "the same points in the map frame; ratio = per-ray CPU / fast CPU; after the whole sequence, occ = "
              "occupied voxels of each map, 'ray in' = share of the per-ray map's occupied voxels occupied in the "
              "fast map, 'fast in' = the converse. keys/rays/upd = fast method's phases (ms, "
              "wall); ends = distinct end voxels, free = free voxels updated, per cloud.\n");
  return 0;
}
