// bench_planner: the planners side by side on synthetic orchard maps (OMPL tests/geometric style:
// fixed maps, fixed random queries, success rate and statistics), and the data-collection tours
// of the default world (3 x 5 trees) and a large one (10 x 30 trees).
//
// Figures: lane changes (waypoints one lane apart, straight line blocked) with the default
// pipeline (clearance grid), the previous default (grid_cell 0: OMPL RRTConnect x attempts),
// plain OMPL RRTConnect + simplifySolution and BIT* for 1 s, length against the shortest path
// found for each pair; per planner, success rate, planning time per query / segment (mean,
// median, 95th percentile), path length relative to the straight line (a lower bound) and to a
// reference path (reference_path.h: A* on a 0.1 m grid, then shortcut: a valid path, an upper
// bound of the shortest); time ratios against a baseline measured in the same run.
// Targets: lane changes <= 10 ms median and <= 1.05 x the shortest found.
//
// Usage: bench_planner [--quick] [--lanes]   (--quick: fewer queries, no large world; --lanes:
// the lane changes only)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "orchard_planner/planner.h"
#include "orchard_planner/reference_path.h"
#include "orchard_planner/synthetic_map.h"
#include "orchard_planner/tour.h"

using namespace orchard_planner;

namespace
{
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0)
{
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// CPU time of this (single-threaded) process: unlike the wall time, not inflated when other
/// processes share the cores.
double cpuSeconds()
{
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

double dist(const Vec3& a, const Vec3& b)
{
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

Vec3 pos(const Pose& p)
{
  return Vec3{ p.x, p.y, p.z };
}

double percentile(std::vector<double> v, double q)
{
  if (v.empty())
    return std::nan("");
  std::sort(v.begin(), v.end());
  const double idx = q * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(idx)), hi = static_cast<std::size_t>(std::ceil(idx));
  return v[lo] + (idx - lo) * (v[hi] - v[lo]);
}

double mean(const std::vector<double>& v)
{
  if (v.empty())
    return std::nan("");
  double s = 0.0;
  for (double x : v)
    s += x;
  return s / v.size();
}

struct Stats
{
  int tried = 0, solved = 0;
  std::vector<double> time, cpu, length, vs_straight, vs_reference;
};

void printHeader(const char* what)
{
  std::printf("\n%s\n", what);
  std::printf("  %-16s %8s %9s %9s %9s %9s %9s %10s %10s %10s\n", "planner", "success", "mean_ms", "median_ms",
              "p95_ms", "cpu_ms", "length_m", "/straight", "/reference", "time/base");
}

void printRow(const std::string& name, const Stats& s, double base_time)
{
  const double m = mean(s.time) * 1e3;
  std::printf("  %-16s %7.0f%% %9.2f %9.2f %9.2f %9.2f %9.2f %10.3f %10.3f %10.2f\n", name.c_str(),
              s.tried ? 100.0 * s.solved / s.tried : 0.0, m, percentile(s.time, 0.5) * 1e3,
              percentile(s.time, 0.95) * 1e3, mean(s.cpu) * 1e3, mean(s.length), mean(s.vs_straight),
              mean(s.vs_reference), base_time > 0 ? m / (base_time * 1e3) : 1.0);
}

struct World
{
  std::string name;
  Orchard orchard;
  std::unique_ptr<Planner> planner;
};

World makeWorld(const std::string& name, const OrchardSpec& spec, const PlannerConfig& config)
{
  World w;
  w.name = name;
  Clock::time_point t0 = Clock::now();
  w.orchard = makeOrchard(spec);
  const double t_map = since(t0);
  w.planner.reset(new Planner(config));
  const std::string error = w.planner->setMap(*w.orchard.tree);
  if (!error.empty())
  {
    std::printf("[bench_planner] %s: setMap failed: %s\n", name.c_str(), error.c_str());
    std::exit(1);
  }
  const Box3& b = w.planner->bounds();
  const DistanceMap& d = w.planner->distanceMap();
  std::printf("[bench_planner] world %s: %d x %d trees, %zu octree nodes at %.2f m (built in %.1f s); bounds %.1f x "
              "%.1f x %.1f m; distance map %.1f M cells at %.2f m (coarsening %d) in %.2f s\n",
              name.c_str(), spec.rows, spec.trees_per_row, w.orchard.tree->size(), spec.resolution, t_map,
              b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z, d.cells() / 1e6, d.resolution(),
              d.coarsening(), d.buildSeconds());
  return w;
}

void randomQueries(World& w, int n, double time_limit)
{
  Planner& planner = *w.planner;
  std::mt19937 rng(2024);
  const Box3& b = planner.bounds();
  std::uniform_real_distribution<double> ux(b.min.x, b.max.x), uy(b.min.y, b.max.y), uz(0.6, 2.0);
  auto sample = [&]() {
    for (;;)
    {
      const Pose p{ ux(rng), uy(rng), uz(rng), 0.0 };
      if (planner.isValid(pos(p)))
        return p;
    }
  };
  // Pairs whose straight segment is blocked: every one needs a planner.
  std::vector<std::pair<Pose, Pose>> queries;
  while (static_cast<int>(queries.size()) < n)
  {
    const Pose a = sample(), c = sample();
    if (dist(pos(a), pos(c)) > 3.0 && !planner.checkPath({ a, c }, nullptr))
      queries.emplace_back(a, c);
  }
  ReferencePath reference(planner, 0.1);
  std::vector<double> ref;
  for (const auto& q : queries)
    ref.push_back(reference.length(pos(q.first), pos(q.second)));

  PlannerConfig config = planner.config();
  config.try_direct = false;
  planner.setConfig(config);
  char title[200];
  std::snprintf(title, sizeof(title),
                "[bench_planner] %s: %d random queries between the rows (z 0.6-2.0 m, straight line blocked), "
                "try_direct off, time limit %.2f s",
                w.name.c_str(), n, time_limit);
  printHeader(title);
  double base = 0.0;
  for (const std::string& name : plannerNames())
  {
    Stats s;
    PlanOptions options;
    options.planner = name;
    options.time_limit = time_limit;
    for (std::size_t i = 0; i < queries.size(); ++i)
    {
      const double c0 = cpuSeconds();
      const PlanResult r = planner.plan(queries[i].first, queries[i].second, options);
      s.cpu.push_back(cpuSeconds() - c0);
      ++s.tried;
      s.time.push_back(r.planning_time);
      if (!r.ok())
        continue;
      ++s.solved;
      s.length.push_back(r.length);
      s.vs_straight.push_back(r.length / dist(pos(queries[i].first), pos(queries[i].second)));
      if (std::isfinite(ref[i]))
        s.vs_reference.push_back(r.length / ref[i]);
    }
    if (name == "RRTConnect")
      base = mean(s.time);
    printRow(name, s, base);
  }
  config.try_direct = true;
  planner.setConfig(config);
}

/// Plain OMPL, the way a first try looks: RRTConnect through SimpleSetup with the planner's
/// state validity (discrete motion checks at the planner's step), one run, simplifySolution().
PlanResult plainRrtConnect(const Planner& planner, const Pose& a, const Pose& b, double time_limit)
{
  namespace ob = ompl::base;
  namespace og = ompl::geometric;
  const Clock::time_point t0 = Clock::now();
  auto space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds bounds(3);
  const Box3& box = planner.bounds();
  bounds.setLow(0, box.min.x), bounds.setHigh(0, box.max.x);
  bounds.setLow(1, box.min.y), bounds.setHigh(1, box.max.y);
  bounds.setLow(2, box.min.z), bounds.setHigh(2, box.max.z);
  space->setBounds(bounds);
  og::SimpleSetup setup(space);
  setup.setStateValidityChecker([&](const ob::State* s) {
    const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    return planner.isValid(Vec3{ v[0], v[1], v[2] });
  });
  setup.getSpaceInformation()->setStateValidityCheckingResolution(planner.checkStep() / space->getMaximumExtent());
  setup.setPlanner(std::make_shared<og::RRTConnect>(setup.getSpaceInformation()));
  ob::ScopedState<ob::RealVectorStateSpace> s(space), g(space);
  s[0] = a.x, s[1] = a.y, s[2] = a.z;
  g[0] = b.x, g[1] = b.y, g[2] = b.z;
  setup.setStartAndGoalStates(s, g);
  PlanResult r;
  r.planner = "plain RRTConnect";
  if (setup.solve(time_limit) != ob::PlannerStatus::EXACT_SOLUTION)
  {
    r.status = PlanStatus::NO_SOLUTION_IN_TIME;
    r.planning_time = since(t0);
    return r;
  }
  setup.simplifySolution();
  const og::PathGeometric& path = setup.getSolutionPath();
  std::vector<Vec3> v;
  for (std::size_t i = 0; i < path.getStateCount(); ++i)
  {
    const double* x = path.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
    v.push_back(Vec3{ x[0], x[1], x[2] });
  }
  r.planning_time = since(t0);
  r.path = interpolatePath(v, planner.config().interpolation_step, a.yaw, b.yaw);
  r.length = pathLength(r.path);
  // Discrete checks can miss a graze between samples: the same dense re-check as the planner's.
  r.status = planner.checkPath(r.path, nullptr) ? PlanStatus::SUCCESS : PlanStatus::PATH_INVALID;
  return r;
}

/// A new map message in the node: setMap with the same obstacles (the distance transform is kept)
/// and with one more occupied voxel (rebuilt), wall and CPU time of each.
void mapUpdates(World& w)
{
  Planner& planner = *w.planner;
  std::printf("\n[bench_planner] %s: map updates (Planner::setMap, as the node on a new map message)\n", w.name.c_str());
  for (int changed = 0; changed < 2; ++changed)
  {
    std::unique_ptr<octomap::OcTree> copy(new octomap::OcTree(*w.orchard.tree));
    if (changed)
      copy->updateNode(octomap::point3d(1.0f, 2.0f, 3.0f), true);
    const double c0 = cpuSeconds();
    const Clock::time_point t0 = Clock::now();
    planner.setMap(std::move(copy));
    std::printf("  %-34s %7.3f s wall, %7.3f s CPU (distance map %s, %.3f s)\n",
                changed ? "one voxel more:" : "same obstacles:", since(t0), cpuSeconds() - c0,
                planner.distanceMap().lastBuildReused() ? "kept" : "rebuilt", planner.distanceMap().buildSeconds());
  }
  planner.setMap(*w.orchard.tree);
}

/// Lane changes: pairs of data-collection waypoints in different lanes whose straight line is
/// blocked (the hops of a tour that need a planner), `n` of them drawn at random. Methods: the
/// default pipeline (clearance grid), the previous default (grid_cell 0: RRTConnect x attempts,
/// simplified, pulled taut), plain OMPL RRTConnect + simplifySolution, BIT* for 1 s; length
/// ratios against the shortest path any of them (or the A* reference) found for that pair.
void laneChanges(World& w, int n)
{
  Planner& planner = *w.planner;
  const std::vector<TourWaypoint>& wp = w.orchard.collection;
  std::vector<std::pair<Pose, Pose>> pairs;
  for (std::size_t i = 0; i < wp.size(); ++i)
    for (std::size_t j = 0; j < wp.size(); ++j)
      if (std::abs(wp[i].lane - wp[j].lane) == 2 && !planner.checkPath({ wp[i].pose, wp[j].pose }, nullptr))
        pairs.emplace_back(wp[i].pose, wp[j].pose);
  std::mt19937 rng(11);
  std::shuffle(pairs.begin(), pairs.end(), rng);
  if (static_cast<int>(pairs.size()) > n)
    pairs.resize(static_cast<std::size_t>(n));
  ReferencePath reference(planner, 0.1);
  const PlannerConfig base = planner.config();
  struct Method
  {
    std::string name;
    std::function<PlanResult(const Pose&, const Pose&)> plan;
    std::vector<PlanResult> results;
  };
  PlannerConfig previous = base;
  previous.grid_cell = 0.0;
  Planner old_planner(previous);
  old_planner.setMap(*w.orchard.tree);
  PlanOptions bit;
  bit.planner = "BITstar";
  bit.time_limit = 1.0;
  std::vector<Method> methods = {
    { "grid (default)", [&](const Pose& a, const Pose& b) { return planner.plan(a, b); }, {} },
    { "previous", [&](const Pose& a, const Pose& b) { return old_planner.plan(a, b); }, {} },
    { "plain RRTConnect", [&](const Pose& a, const Pose& b) { return plainRrtConnect(planner, a, b, 1.0); }, {} },
    { "BITstar 1 s", [&](const Pose& a, const Pose& b) { return planner.plan(a, b, bit); }, {} },
  };
  std::vector<double> cpu(methods.size(), 0.0);
  std::vector<double> best(pairs.size());
  for (std::size_t q = 0; q < pairs.size(); ++q)
  {
    best[q] = reference.length(pos(pairs[q].first), pos(pairs[q].second));
    for (std::size_t m = 0; m < methods.size(); ++m)
    {
      const double c0 = cpuSeconds();
      methods[m].results.push_back(methods[m].plan(pairs[q].first, pairs[q].second));
      cpu[m] += cpuSeconds() - c0;
      const PlanResult& r = methods[m].results.back();
      if (r.ok() && !(r.length >= best[q]))
        best[q] = r.length;
    }
  }
  std::printf("\n[bench_planner] %s: %zu lane changes (waypoints one lane apart, straight line blocked); length "
              "/ best = / the shortest path any method (or the 0.1 m A* reference) found for the pair\n",
              w.name.c_str(), pairs.size());
  std::printf("  %-18s %8s %9s %9s %9s %9s %10s %10s %10s\n", "method", "success", "median_ms", "p95_ms", "cpu_ms",
              "length_m", "/best", "max /best", "time/grid");
  double base_median = 0.0;
  for (std::size_t m = 0; m < methods.size(); ++m)
  {
    std::vector<double> time, ratio, length;
    int ok = 0;
    for (std::size_t q = 0; q < pairs.size(); ++q)
    {
      const PlanResult& r = methods[m].results[q];
      time.push_back(r.planning_time);
      if (!r.ok())
        continue;
      ++ok;
      length.push_back(r.length);
      ratio.push_back(r.length / best[q]);
    }
    const double median = percentile(time, 0.5);
    if (m == 0)
      base_median = median;
    std::printf("  %-18s %7.0f%% %9.2f %9.2f %9.2f %9.2f %10.3f %10.3f %10.1f\n", methods[m].name.c_str(),
                100.0 * ok / std::max<std::size_t>(1, pairs.size()), median * 1e3, percentile(time, 0.95) * 1e3,
                cpu[m] / std::max<std::size_t>(1, pairs.size()) * 1e3, mean(length), mean(ratio),
                ratio.empty() ? std::nan("") : *std::max_element(ratio.begin(), ratio.end()), median / base_median);
  }
  std::size_t from_grid = 0;
  for (const PlanResult& r : methods[0].results)
    from_grid += r.planner == "grid";
  std::printf("  default pipeline: %zu/%zu from the grid (%.2f M free cells of %.2f M at %.2f m)\n", from_grid,
              pairs.size(), planner.clearanceGrid().freeCells() / 1e6, planner.clearanceGrid().cells() / 1e6,
              planner.clearanceGrid().cell());
}

void tours(World& w)
{
  Planner& planner = *w.planner;
  const std::vector<TourWaypoint>& waypoints = w.orchard.collection;
  const Pose& home = w.orchard.home;
  TourConfig snake;
  TourConfig tsp;
  tsp.ordering = "tsp";
  std::vector<std::size_t> order_snake, order_tsp;
  orderWaypoints(waypoints, pos(home), snake, &order_snake);
  orderWaypoints(waypoints, pos(home), tsp, &order_tsp);
  std::printf("\n[bench_planner] %s tour: %zu data-collection waypoints; straight-line tour length: snake %.1f m, "
              "nearest neighbour + 2-opt %.1f m\n",
              w.name.c_str(), waypoints.size(), straightTourLength(waypoints, pos(home), order_snake, false),
              straightTourLength(waypoints, pos(home), order_tsp, false));

  ReferencePath reference(planner, 0.1);
  std::vector<double> seg_ref;  // reference per segment of the snake order from home
  {
    Pose here = home;
    for (std::size_t i : order_snake)
    {
      seg_ref.push_back(reference.length(pos(here), pos(waypoints[i].pose)));
      here = waypoints[i].pose;
    }
  }
  double ref_total = 0.0;
  for (double r : seg_ref)
    ref_total += r;

  char title[200];
  std::snprintf(title, sizeof(title),
                "[bench_planner] %s tour, snake order, default pipeline (direct segment first), time limit %.1f s; "
                "rows: per segment",
                w.name.c_str(), planner.config().time_limit);
  printHeader(title);
  double base = 0.0;
  for (const std::string& name : plannerNames())
  {
    PlanOptions options;
    options.planner = name;
    const double c0 = cpuSeconds();
    const TourResult tour = planTour(planner, home, waypoints, snake, options);
    Stats s;
    s.cpu.push_back((cpuSeconds() - c0) / std::max<std::size_t>(1, tour.segments.size()));
    int planned = 0;
    for (std::size_t k = 0; k < tour.segments.size(); ++k)
    {
      const TourSegment& seg = tour.segments[k];
      ++s.tried;
      s.time.push_back(seg.result.planning_time);
      if (!seg.result.ok())
        continue;
      ++s.solved;
      if (seg.result.planner != "direct")
        ++planned;
      s.length.push_back(seg.result.length);
      const double straight = seg.result.path.empty() ? 0.0 :
                                  dist(pos(seg.result.path.front()), pos(seg.result.path.back()));
      if (straight > 1e-6)
        s.vs_straight.push_back(seg.result.length / straight);
      if (tour.skipped.empty() && std::isfinite(seg_ref[k]) && seg_ref[k] > 1e-6)
        s.vs_reference.push_back(seg.result.length / seg_ref[k]);
    }
    if (name == "RRTConnect")
      base = mean(s.time);
    printRow(name, s, base);
    std::printf("  %-16s tour: %zu/%zu segments (%d needed the planner), %zu skipped, total %.1f m = %.3f x "
                "straight, %.3f x reference (%.1f m), planning %.2f s\n",
                "", tour.succeeded, tour.segments.size(), planned, tour.skipped.size(), tour.total_length,
                tour.total_length / tour.straight_length, tour.total_length / ref_total, ref_total,
                tour.total_planning_time);
  }
}
}  // namespace

int main(int argc, char** argv)
{
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress shows when piped
  bool quick = false, lanes_only = false;
  PlannerConfig config;  // the node's defaults (config/planner.yaml)
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "--quick") == 0)
      quick = true;
    else if (std::strcmp(argv[i], "--lanes") == 0)
      lanes_only = true;
    else if (std::strcmp(argv[i], "--attempts") == 0 && i + 1 < argc)
      config.attempts = std::atoi(argv[++i]);
    else
    {
      std::printf("usage: bench_planner [--quick] [--lanes] [--attempts N]\n");
      return 2;
    }
  }
  ompl::RNG::setSeed(7);
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  const Clock::time_point t0 = Clock::now();
  std::printf("[bench_planner] planner config: %s\n", config.describe().c_str());

  OrchardSpec small;  // the default world of DESIGN.md / sim.launch: 3 rows x 5 trees, 4 m x 1.5 m
  World world = makeWorld("default", small, config);
  mapUpdates(world);
  laneChanges(world, quick ? 8 : 30);
  if (!lanes_only)
  {
    randomQueries(world, quick ? 6 : 20, 0.5);
    tours(world);
  }

  if (!quick)
  {
    OrchardSpec large;
    large.rows = 10;
    large.trees_per_row = 30;
    large.seed = 2;
    World big = makeWorld("large", large, config);
    mapUpdates(big);
    laneChanges(big, 20);
    if (!lanes_only)
    {
      randomQueries(big, 20, 0.5);
      tours(big);
    }
  }
  std::printf("\n[bench_planner] done in %.0f s\n", since(t0));
  return 0;
}
