// bench_pcp: the paper-order chain (PCL, as fig. 6) against the project's fast configuration on
// the same 1280x720 simulated frames, in one run on one core: per-stage ms, total FPS, the
// speed ratio, and whether both give the same accepted clusters with heights within 1 cm; then
// the fast configuration on the portable kernels against the SIMD ones (isa.h), as a ratio.
//
//   bench_pcp [FOLDER] [--repeat N] [--params FILE.yaml] [--json FILE]
//
// FOLDER: .pcd frames (subfolders leafy/ and leafless/ are read too). Without one, the fixed
// benchmark set is rendered once with the simulator core (render_frames --bench) into
// $ORCHARD_PCP_BENCH_FRAMES or /tmp/orchard_pcp_bench_frames_v2 and reused.
// Times are thread CPU time (robust when the machine is shared) and wall time.
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/PointField.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <orchard_plumbing/cloud_layout.h>

#include "orchard_pcp/cloud_io.h"
#include "orchard_pcp/config.h"
#include "orchard_pcp/isa.h"
#include "orchard_pcp/pipeline.h"
#include "orchard_pcp/ros/conversions.h"

using namespace orchard_pcp;

namespace {

bool exists(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0;
}

double threadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}

struct Frame {
  std::string name;
  Cloud::Ptr cloud;
};

struct Run {
  std::vector<std::string> stage_order;
  std::map<std::string, double> stage_cpu, stage_wall;  // sums over frames (one repeat each)
  double cpu = 0.0, wall = 0.0;
  std::vector<Result> results;  // first repeat of each frame
  int frames = 0;
};

Run runConfig(const Config& config, const std::vector<Frame>& frames, int repeat) {
  const Pipeline pipeline(config);
  Run run;
  pipeline.process(*frames.front().cloud);  // warm-up: allocations, page faults
  for (const auto& f : frames) {
    // The fastest of `repeat` runs of each frame (on a shared machine the others only add noise).
    int best = -1;
    std::vector<Result> runs;
    for (int k = 0; k < repeat; ++k) {
      runs.push_back(pipeline.process(*f.cloud));
      if (best < 0 || runs.back().total_cpu_ms < runs[best].total_cpu_ms) best = k;
    }
    for (int k = 0; k < repeat; ++k) {
      Result& r = runs[k];
      if (k == best) {
        for (const auto& s : r.stages) {
          if (!run.stage_cpu.count(s.name)) run.stage_order.push_back(s.name);
          run.stage_cpu[s.name] += s.cpu_ms;
          run.stage_wall[s.name] += s.ms;
        }
        run.cpu += r.total_cpu_ms;
        run.wall += r.total_ms;
      }
      if (k == 0) {
        r.objects.reset();  // keep the clusters' numbers only
        r.ground.reset();
        for (auto& c : r.clusters) c.indices.clear();
        run.results.push_back(std::move(r));
      }
    }
    ++run.frames;
  }
  return run;
}

struct Agreement {
  int frames_same = 0;
  int paper_trees = 0, fast_trees = 0, matched = 0;
  double max_dh = 0.0, sum_dh = 0.0;
  std::vector<std::string> differing;
};

// Accepted clusters matched by centroid (closest first, within 0.1 m), heights within 1 cm.
Agreement compare(const Run& a, const Run& b, const std::vector<Frame>& frames) {
  Agreement g;
  for (std::size_t i = 0; i < a.results.size(); ++i) {
    std::vector<const TreeCluster*> pa, pb;
    for (const auto& c : a.results[i].clusters)
      if (c.status == ClusterStatus::kAccepted) pa.push_back(&c);
    for (const auto& c : b.results[i].clusters)
      if (c.status == ClusterStatus::kAccepted) pb.push_back(&c);
    g.paper_trees += pa.size();
    g.fast_trees += pb.size();
    std::vector<bool> used(pb.size(), false);
    int matched = 0;
    bool same = pa.size() == pb.size();
    for (const auto* x : pa) {
      int best = -1;
      double bd = 0.1;
      for (std::size_t j = 0; j < pb.size(); ++j)
        if (!used[j] && (x->centroid - pb[j]->centroid).norm() < bd) {
          bd = (x->centroid - pb[j]->centroid).norm();
          best = static_cast<int>(j);
        }
      if (best < 0) {
        same = false;
        continue;
      }
      used[best] = true;
      ++matched;
      const double dh = std::fabs(x->height - pb[best]->height);
      g.max_dh = std::max(g.max_dh, dh);
      g.sum_dh += dh;
      if (dh > 0.01) same = false;
    }
    g.matched += matched;
    if (same)
      ++g.frames_same;
    else
      g.differing.push_back(frames[i].name);
  }
  return g;
}

template <typename T>
bool sameBits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// Frames whose results (points after each stage, ground plane, every cluster's status, size,
// height, widths, centroid) are the same to the bit in both runs.
int framesIdentical(const Run& a, const Run& b) {
  int same = 0;
  for (std::size_t i = 0; i < a.results.size(); ++i) {
    const Result &x = a.results[i], &y = b.results[i];
    bool eq = x.stages.size() == y.stages.size() && x.clusters.size() == y.clusters.size() &&
              sameBits(x.ground_plane, y.ground_plane);
    for (std::size_t s = 0; eq && s < x.stages.size(); ++s) eq = x.stages[s].points == y.stages[s].points;
    for (std::size_t c = 0; eq && c < x.clusters.size(); ++c) {
      const TreeCluster &p = x.clusters[c], &q = y.clusters[c];
      eq = p.status == q.status && p.point_count == q.point_count && sameBits(p.height, q.height) &&
           sameBits(p.width, q.width) && sameBits(p.trunk_diameter, q.trunk_diameter) &&
           sameBits(p.crown_width, q.crown_width) && sameBits(p.centroid, q.centroid);
    }
    same += eq;
  }
  return same;
}

std::string cpuName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

// The fast configuration on the portable kernels against `simd` (the same configuration on the
// active SIMD kernels): per-stage CPU ms, the speed-up, and the frames identical to the bit.
void comparePortable(const Config& fast, const std::vector<Frame>& frames, int repeat, const Run& simd,
                     std::ostream& json) {
  const Isa active = activeIsa();
  useIsa(Isa::kBaseline);
  const Run portable = runConfig(fast, frames, repeat);
  useIsa(active);
  const double n = static_cast<double>(frames.size());
  const int same = framesIdentical(portable, simd);
  std::cout << "\n[bench_pcp] fast configuration, portable kernels (baseline) against " << isaName(active)
            << " on " << cpuName() << " (thread CPU ms per frame)\n";
  std::cout << "  " << std::left << std::setw(11) << "stage" << std::right << std::setw(10) << "baseline"
            << std::setw(10) << isaName(active) << std::setw(9) << "ratio\n";
  for (const auto& st : simd.stage_order) {
    const double pb = portable.stage_cpu.at(st) / n, sb = simd.stage_cpu.at(st) / n;
    std::cout << "  " << std::left << std::setw(11) << st << std::right << std::setw(10) << pb << std::setw(10) << sb
              << std::setw(8) << (sb > 0 ? pb / sb : 0.0) << "\n";
  }
  std::cout << "  " << std::left << std::setw(11) << "total" << std::right << std::setw(10) << portable.cpu / n
            << std::setw(10) << simd.cpu / n << std::setw(8) << portable.cpu / simd.cpu << "\n";
  std::cout << "[bench_pcp] SIMD speed-up " << portable.cpu / simd.cpu << "x (CPU); " << same << "/" << frames.size()
            << " frames with results identical to the bit\n";
  json << ", \"portable\": {\"isa\": \"" << isaName(active) << "\", \"cpu\": \"" << cpuName()
       << "\", \"baseline_ms\": " << portable.cpu / n << ", \"simd_ms\": " << simd.cpu / n
       << ", \"ratio_cpu\": " << portable.cpu / simd.cpu << ", \"frames_identical\": " << same << "}";
}

std::vector<Frame> loadFrames(const std::string& folder) {
  std::vector<std::string> files;
  for (const std::string sub : {"", "/leafy", "/leafless"}) {
    if (!exists(folder + sub)) continue;
    for (const auto& f : listClouds(folder + sub))
      if (f != folder + sub) files.push_back(f);
  }
  std::vector<Frame> frames;
  for (const auto& f : files) frames.push_back({f.substr(folder.size() + 1), loadCloud(f)});
  return frames;
}

sensor_msgs::PointCloud2 simMessage(const Cloud& c) {
  // The simulator's /camera/depth/color/points layout: x y z rgb float32, point_step 16.
  sensor_msgs::PointCloud2 m = orchard_plumbing::xyzRgbCloud(c.width, c.height);
  for (std::size_t i = 0; i < c.size(); ++i) std::memcpy(&m.data[16 * i], c[i].data, 12);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  std::string folder, params, json;
  int repeat = 4;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--params" && i + 1 < argc) {
      params = argv[++i];
    } else if (a == "--json" && i + 1 < argc) {
      json = argv[++i];
    } else if (a == "-h" || a == "--help") {
      std::cout << "usage: bench_pcp [FOLDER] [--repeat N] [--params FILE.yaml] [--json FILE]\n";
      return 0;
    } else {
      folder = a;
    }
  }
  if (folder.empty()) {
    const char* env = std::getenv("ORCHARD_PCP_BENCH_FRAMES");
    folder = env ? env : "/tmp/orchard_pcp_bench_frames_v2";
    if (!exists(folder + "/leafless/frames.json")) {
      const std::string cmd = std::string("\"") + ORCHARD_PCP_PYTHON + "\" \"" + ORCHARD_PCP_RENDER_SCRIPT +
                              "\" --bench --out \"" + folder + "\"";
      std::cout << "[bench_pcp] rendering the benchmark frames: " << cmd << std::endl;
      if (std::system(cmd.c_str()) != 0) {
        std::cerr << "[bench_pcp] rendering failed\n";
        return 1;
      }
    }
  }
  std::vector<Frame> frames;
  try {
    frames = loadFrames(folder);
  } catch (const std::exception& e) {
    std::cerr << "[bench_pcp] " << e.what() << "\n";
    return 1;
  }
  if (frames.empty()) {
    std::cerr << "[bench_pcp] no .pcd / .ply frames in " << folder << "\n";
    return 1;
  }
  Config paper, fast = Config::fast();
  try {
    if (!params.empty()) {
      paper = loadConfigFile(params, paper);
      fast = loadConfigFile(params, fast);
    }
  } catch (const ConfigError& e) {
    std::cerr << "[bench_pcp] bad parameter " << e.what() << "\n";
    return 2;
  }
  std::cout << "[bench_pcp] fast stages' kernels: " << isaChoice() << "\n";
  std::cout << "[bench_pcp] " << frames.size() << " frames of " << frames.front().cloud->width << "x"
            << frames.front().cloud->height << " from " << folder << "; one thread; the fastest of " << repeat
            << " runs per frame (paper order: of " << std::max(1, repeat / 2) << ")\n";

  // The nodelet's input conversion of the simulator's PointCloud2 (not part of either chain).
  // Steady state: the nodelet reuses its cloud buffer from frame to frame.
  double convert_cpu = 0.0;
  Cloud converted;
  for (const auto& f : frames) {
    const auto msg = simMessage(*f.cloud);
    std::string why;
    conversions::toCloud(msg, converted, why);
    const double t = threadCpuMs();
    conversions::toCloud(msg, converted, why);
    convert_cpu += threadCpuMs() - t;
  }

  const Run a = runConfig(paper, frames, std::max(1, repeat / 2));
  const Run b = runConfig(fast, frames, repeat);
  const Agreement g = compare(a, b, frames);
  const double n = static_cast<double>(frames.size());

  std::cout << std::fixed << std::setprecision(2);
  std::cout << "\nper-stage mean ms per frame (thread CPU; wall in brackets; fastest run of each frame)\n";
  std::cout << "  paper order (PCL, fig. 6)            | fast configuration\n";
  const std::size_t rows = std::max(a.stage_order.size(), b.stage_order.size());
  for (std::size_t i = 0; i < rows; ++i) {
    std::ostringstream l, r;
    l << std::fixed << std::setprecision(2);
    r << std::fixed << std::setprecision(2);
    if (i < a.stage_order.size()) {
      const auto& s = a.stage_order[i];
      l << std::left << std::setw(11) << s << std::right << std::setw(9) << a.stage_cpu.at(s) / n << " ("
        << std::setw(8) << a.stage_wall.at(s) / n << ")";
    }
    if (i < b.stage_order.size()) {
      const auto& s = b.stage_order[i];
      r << std::left << std::setw(11) << s << std::right << std::setw(8) << b.stage_cpu.at(s) / n << " ("
        << std::setw(7) << b.stage_wall.at(s) / n << ")";
    }
    std::cout << "  " << std::left << std::setw(37) << l.str() << "| " << r.str() << "\n";
  }
  const double fa = 1000.0 * n / a.cpu, fb = 1000.0 * n / b.cpu;
  std::cout << "  " << std::left << std::setw(11) << "total" << std::right << std::setw(9) << a.cpu / n << " ("
            << std::setw(8) << a.wall / n << ")      | " << std::left << std::setw(11) << "total" << std::right
            << std::setw(8) << b.cpu / n << " (" << std::setw(7) << b.wall / n << ")\n";
  std::cout << "\n[bench_pcp] paper order: " << fa << " FPS (CPU), " << 1000.0 * n / a.wall << " FPS (wall)\n";
  std::cout << "[bench_pcp] fast:        " << fb << " FPS (CPU), " << 1000.0 * n / b.wall << " FPS (wall)"
            << (fb >= 30.0 ? "  - meets" : "  - below") << " the 30 FPS target\n";
  std::cout << "[bench_pcp] speed ratio: " << fb / fa << "x (CPU), " << a.wall / b.wall << "x (wall)\n";
  std::cout << "[bench_pcp] nodelet input conversion (PointCloud2 -> cloud): " << convert_cpu / n << " ms/frame\n";
  std::cout << "[bench_pcp] agreement: " << g.frames_same << "/" << frames.size()
            << " frames with the same accepted clusters and heights within 1 cm; accepted clusters paper "
            << g.paper_trees << ", fast " << g.fast_trees << ", matched " << g.matched << "; height difference max "
            << 100.0 * g.max_dh << " cm, mean " << (g.matched ? 100.0 * g.sum_dh / g.matched : 0.0) << " cm\n";
  for (const auto& d : g.differing) std::cout << "[bench_pcp]   differs: " << d << "\n";
  std::ostringstream portable_json;
  if (activeIsa() != Isa::kBaseline) comparePortable(fast, frames, repeat, b, portable_json);
  if (!json.empty()) {
    std::ofstream o(json);
    o << "{\"frames\": " << frames.size() << ", \"paper\": {\"fps_cpu\": " << fa << ", \"fps_wall\": "
      << 1000.0 * n / a.wall << ", \"stages_cpu_ms\": {";
    for (std::size_t i = 0; i < a.stage_order.size(); ++i)
      o << (i ? ", " : "") << "\"" << a.stage_order[i] << "\": " << a.stage_cpu.at(a.stage_order[i]) / n;
    o << "}}, \"fast\": {\"fps_cpu\": " << fb << ", \"fps_wall\": " << 1000.0 * n / b.wall << ", \"stages_cpu_ms\": {";
    for (std::size_t i = 0; i < b.stage_order.size(); ++i)
      o << (i ? ", " : "") << "\"" << b.stage_order[i] << "\": " << b.stage_cpu.at(b.stage_order[i]) / n;
    o << "}}, \"ratio_cpu\": " << fb / fa << ", \"frames_same\": " << g.frames_same << ", \"paper_trees\": "
      << g.paper_trees << ", \"fast_trees\": " << g.fast_trees << ", \"matched\": " << g.matched
      << ", \"max_height_difference_m\": " << g.max_dh << portable_json.str() << "}\n";
  }
  return 0;
}
