// bench_planner: the planners side by side on synthetic orchard maps (OMPL tests/geometric style:
// fixed maps, fixed random queries, success rate and statistics), and the data-collection tours
// of the default world (3 x 5 trees) and a large one (10 x 30 trees).
//
// Figures: per planner, success rate, planning time per query / segment (mean, median, 95th
// percentile), path length relative to the straight line (a lower bound) and to a reference
// path (A* on a 0.1 m grid of valid states, then shortcut: an upper bound of the shortest
// path); ratios against RRTConnect (the default) measured in the same run.
// Targets: median time per segment <= 50 ms, length / reference <= 1.10.
//
// Usage: bench_planner [--quick]   (--quick: fewer queries, no large world)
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

#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "orchard_planner/planner.h"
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

/// Reference path length: A* over a grid of valid states (26-connected), then shortcut with the
/// planner's own dense check. Returns NaN when no grid path exists.
class Reference
{
public:
  Reference(const Planner& planner, double cell) : planner_(planner), cell_(cell)
  {
    const Box3& b = planner.bounds();
    origin_ = b.min;
    n_[0] = static_cast<int>(std::floor((b.max.x - b.min.x) / cell)) + 1;
    n_[1] = static_cast<int>(std::floor((b.max.y - b.min.y) / cell)) + 1;
    n_[2] = static_cast<int>(std::floor((b.max.z - b.min.z) / cell)) + 1;
    valid_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], -1);
  }

  double length(const Vec3& a, const Vec3& b)
  {
    if (segmentOk(a, b))
      return dist(a, b);
    const long s = nearestValid(a), g = nearestValid(b);
    if (s < 0 || g < 0)
      return std::nan("");
    std::vector<Vec3> path;
    if (!astar(s, g, &path))
      return std::nan("");
    path.front() = a;
    path.back() = b;
    if (!segmentOk(a, centre(s)) || !segmentOk(centre(g), b))
    {
      path.insert(path.begin() + 1, centre(s));
      path.insert(path.end() - 1, centre(g));
    }
    // Shortcut: from each kept vertex, the farthest vertex reachable in a straight line.
    std::vector<Vec3> kept = { path.front() };
    std::size_t i = 0;
    while (i + 1 < path.size())
    {
      std::size_t j = i + 1;
      for (std::size_t k = path.size() - 1; k > i + 1; --k)
        if (segmentOk(path[i], path[k]))
        {
          j = k;
          break;
        }
      kept.push_back(path[j]);
      i = j;
    }
    double len = 0.0;
    for (std::size_t k = 1; k < kept.size(); ++k)
      len += dist(kept[k - 1], kept[k]);
    return len;
  }

private:
  bool segmentOk(const Vec3& a, const Vec3& b) const
  {
    return planner_.checkPath({ Pose{ a.x, a.y, a.z, 0.0 }, Pose{ b.x, b.y, b.z, 0.0 } }, nullptr);
  }
  long index(int i, int j, int k) const { return (static_cast<long>(k) * n_[1] + j) * n_[0] + i; }
  Vec3 centre(long id) const
  {
    const int i = static_cast<int>(id % n_[0]), j = static_cast<int>((id / n_[0]) % n_[1]),
              k = static_cast<int>(id / (static_cast<long>(n_[0]) * n_[1]));
    return Vec3{ origin_.x + i * cell_, origin_.y + j * cell_, origin_.z + k * cell_ };
  }
  bool valid(long id)
  {
    signed char& v = valid_[static_cast<std::size_t>(id)];
    if (v < 0)
      v = planner_.isValid(centre(id)) ? 1 : 0;
    return v == 1;
  }
  long nearestValid(const Vec3& p)
  {
    const int i0 = static_cast<int>(std::lround((p.x - origin_.x) / cell_));
    const int j0 = static_cast<int>(std::lround((p.y - origin_.y) / cell_));
    const int k0 = static_cast<int>(std::lround((p.z - origin_.z) / cell_));
    long best = -1;
    double best_d = 1e9;
    for (int di = -2; di <= 2; ++di)
      for (int dj = -2; dj <= 2; ++dj)
        for (int dk = -2; dk <= 2; ++dk)
        {
          const int i = i0 + di, j = j0 + dj, k = k0 + dk;
          if (i < 0 || j < 0 || k < 0 || i >= n_[0] || j >= n_[1] || k >= n_[2])
            continue;
          const long id = index(i, j, k);
          if (!valid(id))
            continue;
          const double d = dist(centre(id), p);
          if (d < best_d)
            best_d = d, best = id;
        }
    return best;
  }
  bool astar(long s, long g, std::vector<Vec3>* out)
  {
    // Dense arrays, reset through the list of touched cells after each search.
    if (cost_.empty())
    {
      cost_.assign(valid_.size(), std::numeric_limits<float>::infinity());
      parent_.assign(valid_.size(), -1);
    }
    struct Reset
    {
      std::vector<float>& cost;
      std::vector<long>& touched;
      ~Reset()
      {
        for (long v : touched)
          cost[static_cast<std::size_t>(v)] = std::numeric_limits<float>::infinity();
        touched.clear();
      }
    } reset{ cost_, touched_ };
    typedef std::pair<float, long> Item;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
    const Vec3 goal = centre(g);
    cost_[s] = 0.0f;
    touched_.push_back(s);
    open.push(Item(static_cast<float>(dist(centre(s), goal)), s));
    while (!open.empty())
    {
      const Item top = open.top();
      open.pop();
      const long u = top.second;
      const float cu = cost_[u];
      if (top.first > cu + static_cast<float>(dist(centre(u), goal)) + 1e-4f)
        continue;  // stale
      if (u == g)
      {
        for (long v = g;; v = parent_[v])
        {
          out->push_back(centre(v));
          if (v == s)
            break;
        }
        std::reverse(out->begin(), out->end());
        return true;
      }
      const int i = static_cast<int>(u % n_[0]), j = static_cast<int>((u / n_[0]) % n_[1]),
                k = static_cast<int>(u / (static_cast<long>(n_[0]) * n_[1]));
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          for (int dk = -1; dk <= 1; ++dk)
          {
            if (!di && !dj && !dk)
              continue;
            const int a = i + di, b = j + dj, c = k + dk;
            if (a < 0 || b < 0 || c < 0 || a >= n_[0] || b >= n_[1] || c >= n_[2])
              continue;
            const long v = index(a, b, c);
            if (!valid(v))
              continue;
            const float cv = cu + static_cast<float>(cell_ * std::sqrt(static_cast<double>(di * di + dj * dj + dk * dk)));
            if (cost_[v] <= cv)
              continue;
            if (std::isinf(cost_[v]))
              touched_.push_back(v);
            cost_[v] = cv;
            parent_[v] = u;
            open.push(Item(cv + static_cast<float>(dist(centre(v), goal)), v));
          }
    }
    return false;
  }

  const Planner& planner_;
  double cell_;
  Vec3 origin_;
  int n_[3];
  std::vector<signed char> valid_;
  std::vector<float> cost_;
  std::vector<long> parent_, touched_;
};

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
  Reference reference(planner, 0.1);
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

  Reference reference(planner, 0.1);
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
  bool quick = false;
  PlannerConfig config;  // the node's defaults (config/planner.yaml)
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "--quick") == 0)
      quick = true;
    else if (std::strcmp(argv[i], "--attempts") == 0 && i + 1 < argc)
      config.attempts = std::atoi(argv[++i]);
    else
    {
      std::printf("usage: bench_planner [--quick] [--attempts N]\n");
      return 2;
    }
  }
  ompl::RNG::setSeed(7);
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  const Clock::time_point t0 = Clock::now();
  std::printf("[bench_planner] planner config: %s\n", config.describe().c_str());

  OrchardSpec small;  // the default world of DESIGN.md / sim.launch: 3 rows x 5 trees, 4 m x 1.5 m
  World world = makeWorld("default", small, config);
  randomQueries(world, quick ? 6 : 20, 0.5);
  tours(world);

  if (!quick)
  {
    OrchardSpec large;
    large.rows = 10;
    large.trees_per_row = 30;
    large.seed = 2;
    World big = makeWorld("large", large, config);
    randomQueries(big, 20, 0.5);
    tours(big);
  }
  std::printf("\n[bench_planner] done in %.0f s\n", since(t0));
  return 0;
}
