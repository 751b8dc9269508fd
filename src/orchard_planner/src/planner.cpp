#include "orchard_planner/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace orchard_planner
{
const char* toString(PlanStatus status)
{
  switch (status)
  {
    case PlanStatus::SUCCESS:
      return "SUCCESS";
    case PlanStatus::INVALID_REQUEST:
      return "INVALID_REQUEST";
    case PlanStatus::NO_MAP:
      return "NO_MAP";
    case PlanStatus::START_OUT_OF_BOUNDS:
      return "START_OUT_OF_BOUNDS";
    case PlanStatus::GOAL_OUT_OF_BOUNDS:
      return "GOAL_OUT_OF_BOUNDS";
    case PlanStatus::START_IN_COLLISION:
      return "START_IN_COLLISION";
    case PlanStatus::GOAL_IN_COLLISION:
      return "GOAL_IN_COLLISION";
    case PlanStatus::NO_SOLUTION_IN_TIME:
      return "NO_SOLUTION_IN_TIME";
    case PlanStatus::PATH_INVALID:
      return "PATH_INVALID";
  }
  return "UNKNOWN";
}

namespace
{
using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point since)
{
  return std::chrono::duration<double>(Clock::now() - since).count();
}

double distance(const Vec3& a, const Vec3& b)
{
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Vec3 lerp(const Vec3& a, const Vec3& b, double t)
{
  return Vec3{ a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.z + t * (b.z - a.z) };
}

Vec3 position(const Pose& p)
{
  return Vec3{ p.x, p.y, p.z };
}

Vec3 position(const ob::State* s)
{
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  return Vec3{ v[0], v[1], v[2] };
}

std::string point(const Vec3& p)
{
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << "(" << p.x << ", " << p.y << ", " << p.z << ")";
  return s.str();
}

double polylineLength(const std::vector<Vec3>& v)
{
  double l = 0.0;
  for (std::size_t i = 1; i < v.size(); ++i)
    l += distance(v[i - 1], v[i]);
  return l;
}

// pullTaut: pieces of 0.5 m, at most 4 rounds (measured on the orchard maps: most of the gain
// comes in the first two).
constexpr double kTautPiece = 0.5;
constexpr int kTautRounds = 4;
constexpr int kRelaxPasses = 8;

double wrapAngle(double a)
{
  return std::atan2(std::sin(a), std::cos(a));
}

/// What tracing a segment found.
struct Trace
{
  bool ok = false;
  double last_valid = 0.0;  ///< fraction of the segment proved free (from its start)
  double lowest = std::numeric_limits<double>::infinity();  ///< m, lower bound of the distance along the segment
  Vec3 stop;                ///< where it stopped when !ok
  bool crawling = false;    ///< stopped because the clearance left was too small to advance
};

/// Sphere-traced segment check shared by the motion validator, the direct connection and the
/// final re-check. At each point p it takes the distance d to the nearest obstacle cube (exact
/// when d < radius + step, else a lower bound) and moves on by d - radius: every point of the
/// segment in between is then farther than radius from every obstacle, so the answer holds for
/// the whole segment, not only at samples. Where d - radius is under a fifth of the step the
/// segment is refused rather than crawled along (it grazes an obstacle within millimetres).
class SegmentChecker
{
public:
  /// exact = false: the distance map's lower bound only, never the exact voxel test (cheaper near
  /// obstacles, conservative by up to a voxel's diagonal).
  SegmentChecker(const DistanceMap* map, double radius, double step, bool exact = true)
    : map_(map), radius_(radius), step_(step), min_advance_(0.2 * step), exact_(exact)
  {
  }

  bool check(const Vec3& a, const Vec3& b, double* last_valid = nullptr) const
  {
    const Trace t = trace(a, b);
    if (last_valid)
      *last_valid = t.last_valid;
    return t.ok;
  }

  Trace trace(const Vec3& a, const Vec3& b) const
  {
    Trace out;
    const double length = distance(a, b);
    double t = 0.0, previous_t = 0.0, previous_d = 0.0;
    for (int k = 0;; ++k)
    {
      const Vec3 p = length > 0.0 ? lerp(a, b, t / length) : b;
      const double d = exact_ ? map_->distanceWithin(p, radius_ + step_) : map_->clearance(p);
      // Between two points h apart with distances d0, d1, every point is at least
      // (d0 + d1 - h) / 2 from the obstacles (triangle inequality from both ends).
      out.lowest = std::min(out.lowest, k == 0 ? d : 0.5 * (previous_d + d - (t - previous_t)));
      previous_t = t;
      previous_d = d;
      const double margin = d - radius_;
      if (!(margin > 0.0) || (t < length && margin < min_advance_))
      {
        out.last_valid = length > 0.0 ? t / length : 0.0;
        out.stop = p;
        out.crawling = margin > 0.0;
        return out;
      }
      if (t >= length)
      {
        out.ok = true;
        out.last_valid = 1.0;
        return out;
      }
      t = std::min(length, t + margin);
    }
  }

private:
  const DistanceMap* map_;
  double radius_, step_, min_advance_;
  bool exact_;
};

class ValidityChecker : public ob::StateValidityChecker
{
public:
  ValidityChecker(const ob::SpaceInformationPtr& si, const DistanceMap* map, double radius)
    : ob::StateValidityChecker(si), map_(map), radius_(radius)
  {
    specs_.clearanceComputationType = ob::StateValidityCheckerSpecs::BOUNDED_APPROXIMATE;
  }
  bool isValid(const ob::State* state) const override
  {
    return si_->satisfiesBounds(state) && map_->isFree(position(state), radius_);
  }
  double clearance(const ob::State* state) const override
  {
    return map_->clearance(position(state)) - radius_;
  }

private:
  const DistanceMap* map_;
  double radius_;
};

class MotionValidator : public ob::MotionValidator
{
public:
  MotionValidator(const ob::SpaceInformationPtr& si, const SegmentChecker& checker)
    : ob::MotionValidator(si), checker_(checker)
  {
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override
  {
    if (!si_->satisfiesBounds(s2))
    {
      ++invalid_;
      return false;
    }
    const bool ok = checker_.check(position(s1), position(s2));
    ok ? ++valid_ : ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override
  {
    double fraction = 0.0;
    bool ok = si_->satisfiesBounds(s2) && checker_.check(position(s1), position(s2), &fraction);
    if (!si_->satisfiesBounds(s2))
      fraction = 0.0;
    if (!ok)
    {
      last_valid.second = fraction;
      if (last_valid.first != nullptr)
        si_->getStateSpace()->interpolate(s1, s2, fraction, last_valid.first);
      ++invalid_;
    }
    else
      ++valid_;
    return ok;
  }

private:
  SegmentChecker checker_;
};

/// Pulls a valid polyline taut: subdivide it into pieces of at most `piece`, then from each kept
/// vertex go straight to the farthest following vertex in sight (greedy line of sight); repeat
/// while it gets shorter (at most `rounds` times). Every kept segment is checked, so the result
/// is valid when the input was; it never gets longer.
std::vector<Vec3> pullTaut(const std::vector<Vec3>& input, const SegmentChecker& segment, double piece, int rounds)
{
  std::vector<Vec3> path = input;
  double best = polylineLength(path);
  for (int round = 0; round < rounds && path.size() > 2; ++round)
  {
    std::vector<Vec3> fine = { path.front() };
    for (std::size_t i = 1; i < path.size(); ++i)
    {
      const int n = std::max(1, static_cast<int>(std::ceil(distance(path[i - 1], path[i]) / piece)));
      for (int k = 1; k <= n; ++k)
        fine.push_back(lerp(path[i - 1], path[i], static_cast<double>(k) / n));
    }
    std::vector<Vec3> taut = { fine.front() };
    std::size_t i = 0;
    while (i + 1 < fine.size())
    {
      std::size_t j = i + 1;  // consecutive vertices of a valid path are in sight of each other
      while (j + 1 < fine.size() && segment.check(fine[i], fine[j + 1]))
        ++j;
      taut.push_back(fine[j]);
      i = j;
    }
    const double l = polylineLength(taut);
    if (l > best - 1e-6)
      break;
    best = l;
    path = taut;
  }
  return path;
}

/// Moves each interior vertex of a valid polyline towards the chord of its neighbours (the
/// closest point of that chord; bisection to the farthest move that keeps both of its segments
/// free), `passes` times: it slides the corners that pullTaut left on its 0.5 m pieces round the
/// obstacles until they touch the collision radius. Every accepted move is checked, so the result
/// is valid when the input was; no vertex move makes the path longer.
std::vector<Vec3> relaxCorners(std::vector<Vec3> path, const SegmentChecker& segment, int passes)
{
  constexpr int kBisections = 5;
  for (int pass = 0; pass < passes && path.size() > 2; ++pass)
  {
    double moved = 0.0;
    for (std::size_t i = 1; i + 1 < path.size(); ++i)
    {
      const Vec3 &prev = path[i - 1], &next = path[i + 1], here = path[i];
      const Vec3 chord{ next.x - prev.x, next.y - prev.y, next.z - prev.z };
      const double chord2 = chord.x * chord.x + chord.y * chord.y + chord.z * chord.z;
      if (chord2 < 1e-12)
        continue;
      const double u = std::min(1.0, std::max(0.0, ((here.x - prev.x) * chord.x + (here.y - prev.y) * chord.y +
                                                    (here.z - prev.z) * chord.z) / chord2));
      const Vec3 target = lerp(prev, next, u);
      double lo = 0.0, hi = 1.0;
      if (segment.check(prev, target) && segment.check(target, next))
        lo = 1.0;
      else
        for (int b = 0; b < kBisections; ++b)
        {
          const double t = 0.5 * (lo + hi);
          const Vec3 p = lerp(here, target, t);
          (segment.check(prev, p) && segment.check(p, next) ? lo : hi) = t;
        }
      if (lo > 0.0)
      {
        path[i] = lerp(here, target, lo);
        moved += lo * distance(here, target);
      }
    }
    if (moved < 1e-3)
      break;
  }
  return path;
}

/// Subdivides a polyline into pieces of at most `piece`.
std::vector<Vec3> subdivide(const std::vector<Vec3>& path, double piece)
{
  std::vector<Vec3> fine = { path.front() };
  for (std::size_t i = 1; i < path.size(); ++i)
  {
    const int n = std::max(1, static_cast<int>(std::ceil(distance(path[i - 1], path[i]) / piece)));
    for (int k = 1; k <= n; ++k)
      fine.push_back(lerp(path[i - 1], path[i], static_cast<double>(k) / n));
  }
  return fine;
}

ob::PlannerPtr allocatePlanner(const std::string& name, const ob::SpaceInformationPtr& si, double range)
{
  if (name == "RRTConnect")
  {
    auto p = std::make_shared<og::RRTConnect>(si);
    if (range > 0.0)
      p->setRange(range);
    return p;
  }
  if (name == "RRTstar")
  {
    auto p = std::make_shared<og::RRTstar>(si);
    if (range > 0.0)
      p->setRange(range);
    return p;
  }
  if (name == "InformedRRTstar")
  {
    auto p = std::make_shared<og::InformedRRTstar>(si);
    if (range > 0.0)
      p->setRange(range);
    return p;
  }
  if (name == "BITstar")
    return std::make_shared<og::BITstar>(si, "kBITstar");  // OMPL's default k-nearest BIT* (its name)
  return nullptr;
}
}  // namespace

struct Planner::Ompl
{
  std::shared_ptr<ob::RealVectorStateSpace> space;
  ob::SpaceInformationPtr si;
};

Planner::Planner(const PlannerConfig& config)
{
  const std::string error = config.validate();
  if (!error.empty())
    throw std::invalid_argument(error);
  config_ = config;
}

Planner::~Planner() = default;

std::string Planner::setConfig(const PlannerConfig& config)
{
  const std::string error = config.validate();
  if (!error.empty())
    return error;
  const bool rebuild_map = config.collisionRadius() != config_.collisionRadius() ||
                           config.unknown_as_occupied != config_.unknown_as_occupied ||
                           config.altitude_min != config_.altitude_min || config.altitude_max != config_.altitude_max ||
                           config.bounds_margin != config_.bounds_margin ||
                           config.max_distance_map_cells != config_.max_distance_map_cells ||
                           config.motion_check_fraction != config_.motion_check_fraction ||
                           config.grid_cell != config_.grid_cell;
  if (rebuild_map && !map_ && distance_.ready())
    return "the map was released (releaseMap): set it again before changing the collision model";
  config_ = config;
  if (rebuild_map && map_)
    return rebuild();
  return "";
}

std::string Planner::setMap(const octomap::OcTree& tree)
{
  return setMap(std::unique_ptr<octomap::OcTree>(new octomap::OcTree(tree)));
}

std::string Planner::setMap(std::unique_ptr<octomap::OcTree> tree)
{
  if (!tree || tree->size() == 0)
    return "the map is empty";
  map_ = std::move(tree);
  return rebuild();
}

double Planner::checkStep() const
{
  return config_.motion_check_fraction * (distance_.ready() ? distance_.resolution() : 0.05);
}

std::string Planner::rebuild()
{
  ompl_.reset();
  double x0, y0, z0, x1, y1, z1;
  map_->getMetricMin(x0, y0, z0);
  map_->getMetricMax(x1, y1, z1);
  bounds_.min = Vec3{ x0 - config_.bounds_margin, y0 - config_.bounds_margin, config_.altitude_min };
  bounds_.max = Vec3{ x1 + config_.bounds_margin, y1 + config_.bounds_margin, config_.altitude_max };
  DistanceMapOptions options;
  // The clearance grid's cells need the collision radius plus their margin inside the map.
  options.radius = config_.collisionRadius() + (config_.grid_cell > 0.0 ? ClearanceGrid::margin(config_.grid_cell) : 0.0);
  options.unknown_as_occupied = config_.unknown_as_occupied;
  options.max_cells = config_.max_distance_map_cells;
  const std::string error = distance_.build(*map_, bounds_, options);
  if (!error.empty())
  {
    grid_ = ClearanceGrid();
    return error;
  }
  const bool grid_current = grid_.ready() && grid_revision_ == distance_.revision() && grid_bounds_ == bounds_ &&
                            grid_.cell() == config_.grid_cell && grid_radius_ == config_.collisionRadius();
  if (config_.grid_cell <= 0.0)
    grid_ = ClearanceGrid();
  else if (!grid_current)
  {
    grid_.build(distance_, bounds_, config_.grid_cell, config_.collisionRadius());
    grid_revision_ = distance_.revision();
    grid_bounds_ = bounds_;
    grid_radius_ = config_.collisionRadius();
  }
  ompl_ = makeSpace(bounds_);
  return "";
}

std::unique_ptr<Planner::Ompl> Planner::makeSpace(const Box3& box) const
{
  std::unique_ptr<Ompl> ompl(new Ompl);
  ompl->space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds b(3);
  b.setLow(0, box.min.x), b.setHigh(0, box.max.x);
  b.setLow(1, box.min.y), b.setHigh(1, box.max.y);
  b.setLow(2, box.min.z), b.setHigh(2, box.max.z);
  ompl->space->setBounds(b);
  ompl->si = std::make_shared<ob::SpaceInformation>(ompl->space);
  const double radius = config_.collisionRadius();
  ompl->si->setStateValidityChecker(std::make_shared<ValidityChecker>(ompl->si, &distance_, radius));
  ompl->si->setMotionValidator(
      std::make_shared<MotionValidator>(ompl->si, SegmentChecker(&distance_, radius, checkStep())));
  // Used by OMPL only for its own discretisations (e.g. the B-spline smoother's checks go through
  // the motion validator above); keep it at the same step.
  ompl->si->setStateValidityCheckingResolution(
      std::min(1.0, checkStep() / std::max(ompl->space->getMaximumExtent(), 1e-9)));
  ompl->si->setup();
  return ompl;
}

bool Planner::isValid(const Vec3& p) const
{
  return distance_.ready() && bounds_.contains(p) && distance_.isFree(p, config_.collisionRadius());
}

bool Planner::checkPath(const std::vector<Pose>& path, std::string* why, double* min_clearance) const
{
  auto fail = [&](const Vec3& p, const std::string& what) {
    if (why)
      *why = "path point " + point(p) + " " + what;
    if (min_clearance)
      *min_clearance = distance_.ready() ? distance_.distanceWithin(p, config_.collisionRadius() + checkStep()) : 0.0;
    return false;
  };
  if (path.empty())
  {
    if (why)
      *why = "empty path";
    return false;
  }
  for (const Pose& pose : path)
  {
    const Vec3 p = position(pose);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return fail(p, "is not finite");
    if (!bounds_.contains(p))  // the bounds are a box: its segments stay inside when the vertices do
      return fail(p, "is outside the planning bounds");
  }
  const SegmentChecker segment(&distance_, config_.collisionRadius(), checkStep());
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i == 0 || i + 1 < path.size(); ++i)
  {
    const Trace t = segment.trace(position(path[i]), position(path[i + 1 < path.size() ? i + 1 : i]));
    if (!t.ok)
      return fail(t.stop, t.crawling ? "grazes an obstacle voxel (clearance beyond the collision radius under "
                                           "a fifth of the check step)" :
                                       "is within the collision radius of an obstacle voxel");
    lowest = std::min(lowest, t.lowest);
  }
  if (min_clearance)
    *min_clearance = std::min(lowest, distance_.maxDistance());
  return true;
}

double pathLength(const std::vector<Pose>& path)
{
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i)
    length += distance(position(path[i - 1]), position(path[i]));
  return length;
}

std::vector<Pose> interpolatePath(const std::vector<Vec3>& vertices, double step, double yaw_start, double yaw_goal)
{
  std::vector<Pose> out;
  if (vertices.empty())
    return out;
  double total = 0.0;
  for (std::size_t i = 1; i < vertices.size(); ++i)
    total += distance(vertices[i - 1], vertices[i]);
  const double turn = wrapAngle(yaw_goal - yaw_start);
  auto yawAt = [&](double s) { return wrapAngle(yaw_start + (total > 0.0 ? s / total : 1.0) * turn); };
  double travelled = 0.0;
  out.push_back(Pose{ vertices[0].x, vertices[0].y, vertices[0].z, wrapAngle(yaw_start) });
  for (std::size_t i = 1; i < vertices.size(); ++i)
  {
    const double length = distance(vertices[i - 1], vertices[i]);
    const int n = std::max(1, static_cast<int>(std::ceil(length / step - 1e-9)));
    for (int k = 1; k <= n; ++k)
    {
      const Vec3 p = lerp(vertices[i - 1], vertices[i], static_cast<double>(k) / n);
      out.push_back(Pose{ p.x, p.y, p.z, yawAt(travelled + length * k / n) });
    }
    travelled += length;
  }
  out.back().yaw = wrapAngle(yaw_goal);
  return out;
}

PlanStatus Planner::checkRequest(const Pose& start, const Pose& goal, const PlanOptions& options, std::string* name,
                                 double* time_limit, std::string* message) const
{
  *name = options.planner.empty() ? config_.planner : options.planner;
  const std::vector<std::string>& names = plannerNames();
  if (std::find(names.begin(), names.end(), *name) == names.end())
  {
    *message = "unknown planner '" + *name + "' (RRTConnect, RRTstar, InformedRRTstar, BITstar)";
    return PlanStatus::INVALID_REQUEST;
  }
  if (!std::isfinite(options.time_limit) || options.time_limit > 600.0)
  {
    *message = "time limit must be finite and <= 600 s";
    return PlanStatus::INVALID_REQUEST;
  }
  *time_limit = options.time_limit > 0.0 ? options.time_limit : config_.time_limit;
  if (!distance_.ready() || !ompl_)
  {
    *message = "no map yet";
    return PlanStatus::NO_MAP;
  }
  for (const double v : { start.x, start.y, start.z, start.yaw, goal.x, goal.y, goal.z, goal.yaw })
    if (!std::isfinite(v))
    {
      *message = "start and goal must be finite";
      return PlanStatus::INVALID_REQUEST;
    }
  const Vec3 a = position(start), b = position(goal);
  const double radius = config_.collisionRadius();
  std::ostringstream box;
  box.setf(std::ios::fixed);
  box.precision(2);
  box << "bounds x [" << bounds_.min.x << ", " << bounds_.max.x << "], y [" << bounds_.min.y << ", " << bounds_.max.y
      << "], z [" << bounds_.min.z << ", " << bounds_.max.z << "] m";
  std::ostringstream collision;
  collision.setf(std::ios::fixed);
  collision.precision(2);
  collision << "an obstacle voxel" << (config_.unknown_as_occupied ? " (occupied or unknown)" : "")
            << " lies within the collision radius " << radius << " m (drone " << config_.drone_radius
            << " + margin " << config_.safety_margin << ")";
  if (!bounds_.contains(a))
  {
    *message = "start " + point(a) + " outside the planning " + box.str();
    return PlanStatus::START_OUT_OF_BOUNDS;
  }
  if (!bounds_.contains(b))
  {
    *message = "goal " + point(b) + " outside the planning " + box.str();
    return PlanStatus::GOAL_OUT_OF_BOUNDS;
  }
  if (!distance_.isFree(a, radius))
  {
    *message = "start " + point(a) + " in collision: " + collision.str();
    return PlanStatus::START_IN_COLLISION;
  }
  if (!distance_.isFree(b, radius))
  {
    *message = "goal " + point(b) + " in collision: " + collision.str();
    return PlanStatus::GOAL_IN_COLLISION;
  }
  return PlanStatus::SUCCESS;
}

std::unique_ptr<Planner::Ompl> Planner::localSpace(const Vec3& a, const Vec3& b) const
{
  // Between long rows RRTConnect's two trees meet at the near or the far end of the rows about
  // equally often, and the simplifier cannot move a path round to the other end.
  Box3 window;
  window.min = Vec3{ std::max(bounds_.min.x, std::min(a.x, b.x) - config_.local_margin),
                     std::max(bounds_.min.y, std::min(a.y, b.y) - config_.local_margin), bounds_.min.z };
  window.max = Vec3{ std::min(bounds_.max.x, std::max(a.x, b.x) + config_.local_margin),
                     std::min(bounds_.max.y, std::max(a.y, b.y) + config_.local_margin), bounds_.max.z };
  const double full = (bounds_.max.x - bounds_.min.x) * (bounds_.max.y - bounds_.min.y);
  if ((window.max.x - window.min.x) * (window.max.y - window.min.y) < 0.8 * full)
    return makeSpace(window);
  return nullptr;
}

bool Planner::solveWithOmpl(const std::string& name, const Vec3& a, const Vec3& b, double time_limit,
                            std::chrono::steady_clock::time_point t0, PlanResult* result,
                            std::vector<std::vector<Vec3>>* candidates, std::string* failure) const
{
  const SegmentChecker segment(&distance_, config_.collisionRadius(), checkStep());
  std::unique_ptr<Ompl> local;
  if (name == "RRTConnect" && config_.local_margin > 0.0)
    local = localSpace(a, b);
  auto toVertices = [](const og::PathGeometric& path) {
    std::vector<Vec3> v;
    for (std::size_t i = 0; i < path.getStateCount(); ++i)
      v.push_back(position(path.getState(i)));
    return v;
  };
  // RRTConnect stops at its first solution: several runs (each simplified) pick the best
  // homotopy class. The optimising planners are anytime and get one run with all the time.
  const int attempts = name == "RRTConnect" ? config_.attempts : 1;
  const Clock::time_point deadline =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(time_limit));
  std::vector<std::vector<Vec3>> simplified, raw;
  ob::PlannerStatus last_status = ob::PlannerStatus::TIMEOUT;
  for (int attempt = 0; attempt < attempts; ++attempt)
  {
    const double remaining = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (attempt > 0 && remaining <= 0.0)
      break;
    const Ompl& space = (local && attempt % 2 == 0) ? *local : *ompl_;
    const ob::SpaceInformationPtr& si = space.si;
    ob::ScopedState<ob::RealVectorStateSpace> s(space.space), g(space.space);
    s[0] = a.x, s[1] = a.y, s[2] = a.z;
    g[0] = b.x, g[1] = b.y, g[2] = b.z;
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    pdef->setStartAndGoalStates(s, g);
    auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
    // Only the straight line itself would satisfy it: the optimising planners use all their time.
    objective->setCostThreshold(ob::Cost(distance(a, b) * (1.0 + 1e-9)));
    pdef->setOptimizationObjective(objective);
    ob::PlannerPtr planner = allocatePlanner(name, si, config_.range);
    planner->setProblemDefinition(pdef);
    planner->setup();
    const Clock::time_point solve_start = Clock::now();
    last_status = planner->solve(ob::timedPlannerTerminationCondition(std::max(remaining, 1e-3)));
    result->solve_time += seconds(solve_start);
    if (last_status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution())
      continue;
    const og::PathGeometric path(*pdef->getSolutionPath()->as<og::PathGeometric>());
    result->raw_vertices = std::max(result->raw_vertices, path.getStateCount());
    raw.push_back(toVertices(path));
    if (!config_.simplify)
      continue;
    og::PathGeometric shorter(path);
    og::PathSimplifier(si).simplify(shorter, config_.simplify_time);
    std::vector<Vec3> v = toVertices(shorter);
    if (v.size() >= 2 && distance(v.front(), a) < 1e-9 && distance(v.back(), b) < 1e-9)
      simplified.push_back(pullTaut(v, segment, kTautPiece, kTautRounds));
  }
  if (raw.empty())
  {
    std::ostringstream m;
    m.setf(std::ios::fixed);
    m.precision(2);
    m << "no solution found by " << name << " within " << time_limit << " s from " << point(a) << " to " << point(b)
      << " (" << last_status.asString() << ")";
    *failure = m.str();
    return false;
  }
  // Shortest first; the simplified paths before the raw ones (kept as fallbacks should a
  // simplified path fail the dense re-check).
  auto shortestFirst = [&](std::vector<std::vector<Vec3>>& v) {
    std::sort(v.begin(), v.end(), [&](const std::vector<Vec3>& p, const std::vector<Vec3>& q) {
      return polylineLength(p) < polylineLength(q);
    });
  };
  shortestFirst(simplified);
  shortestFirst(raw);
  candidates->insert(candidates->end(), simplified.begin(), simplified.end());
  candidates->insert(candidates->end(), raw.begin(), raw.end());
  return true;
}

bool Planner::acceptFirstValid(const std::vector<std::vector<Vec3>>& candidates, const Pose& start, const Pose& goal,
                               PlanResult* result, std::string* why) const
{
  const Vec3 a = position(start), b = position(goal);
  for (const std::vector<Vec3>& vertices : candidates)
  {
    std::vector<Pose> path = interpolatePath(vertices, config_.interpolation_step, start.yaw, goal.yaw);
    path.front() = Pose{ a.x, a.y, a.z, start.yaw };
    path.back() = Pose{ b.x, b.y, b.z, goal.yaw };
    double clearance = 0.0;
    if (!checkPath(path, why, &clearance))
      continue;
    result->path = std::move(path);
    result->length = pathLength(result->path);
    result->min_clearance = clearance;
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(3);
    s << "planned with " << result->planner << ": " << result->length << " m ("
      << (distance(a, b) > 0.0 ? result->length / distance(a, b) : 1.0) << "x the straight line), "
      << result->path.size() << " waypoints, min clearance " << clearance << " m";
    result->message = s.str();
    return true;
  }
  return false;
}

PlanResult Planner::plan(const Pose& start, const Pose& goal, const PlanOptions& options) const
{
  const Clock::time_point t0 = Clock::now();
  PlanResult result;
  auto finish = [&](PlanStatus status, const std::string& message) {
    result.status = status;
    if (!message.empty() || status != PlanStatus::SUCCESS)
      result.message = message;
    result.planning_time = seconds(t0);
    if (status != PlanStatus::SUCCESS)
    {
      result.path.clear();
      result.length = 0.0;
    }
    return result;
  };
  std::string name, message;
  double time_limit = 0.0;
  const PlanStatus request = checkRequest(start, goal, options, &name, &time_limit, &message);
  result.planner = name;
  if (request != PlanStatus::SUCCESS)
    return finish(request, message);

  const Vec3 a = position(start), b = position(goal);
  const SegmentChecker segment(&distance_, config_.collisionRadius(), checkStep());
  std::string why;
  if (distance(a, b) < 1e-9 || (config_.try_direct && segment.check(a, b)))
  {
    result.planner = "direct";
    result.raw_vertices = 2;
    return acceptFirstValid({ { a, b } }, start, goal, &result, &why) ?
               finish(PlanStatus::SUCCESS, "") :
               finish(PlanStatus::PATH_INVALID, "solution refused by the dense re-check: " + why);
  }
  // The grid search finds the shortest way round the rows at its resolution in milliseconds,
  // where RRTConnect picks one at random; OMPL stays the fallback.
  std::vector<Vec3> grid_path;
  if (name == "RRTConnect" && grid_.ready() &&
      grid_.search(a, b, [&](const Vec3& p, const Vec3& q) { return segment.check(p, q); }, &grid_path))
  {
    result.planner = "grid";
    result.raw_vertices = grid_path.size();
    // Pulled taut on the distance map's lower bound alone: the exact voxel test near the obstacles
    // would cost ten times more (measured) for a few millimetres of length.
    const SegmentChecker bound(&distance_, config_.collisionRadius(), checkStep(), false);
    const std::vector<Vec3> taut = pullTaut(grid_path, bound, kTautPiece, kTautRounds);
    const std::vector<Vec3> relaxed =
        pullTaut(relaxCorners(subdivide(taut, kTautPiece), bound, kRelaxPasses), bound, kTautPiece, 1);
    if (acceptFirstValid({ relaxed, taut, grid_path }, start, goal, &result, &why))
      return finish(PlanStatus::SUCCESS, "");
    result.raw_vertices = 0;
  }
  result.planner = name;
  std::vector<std::vector<Vec3>> candidates;
  if (!solveWithOmpl(name, a, b, time_limit, t0, &result, &candidates, &message))
    return finish(PlanStatus::NO_SOLUTION_IN_TIME, message);
  if (acceptFirstValid(candidates, start, goal, &result, &why))
    return finish(PlanStatus::SUCCESS, "");
  return finish(PlanStatus::PATH_INVALID, "solution refused by the dense re-check: " + why);
}

}  // namespace orchard_planner
