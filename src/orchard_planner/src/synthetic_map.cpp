#include "orchard_planner/synthetic_map.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace orchard_planner
{
namespace
{
template <typename Inside>
void fill(octomap::OcTree* tree, const Vec3& min, const Vec3& max, bool occupied, Inside inside)
{
  const octomap::OcTreeKey lo = tree->coordToKey(min.x, min.y, min.z);
  const octomap::OcTreeKey hi = tree->coordToKey(max.x, max.y, max.z);
  const float value = occupied ? tree->getClampingThresMaxLog() : tree->getClampingThresMinLog();
  for (unsigned i = lo[0]; i <= hi[0]; ++i)
    for (unsigned j = lo[1]; j <= hi[1]; ++j)
      for (unsigned k = lo[2]; k <= hi[2]; ++k)
      {
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(i), static_cast<octomap::key_type>(j),
                                     static_cast<octomap::key_type>(k));
        const octomap::point3d c = tree->keyToCoord(key);
        if (inside(c.x(), c.y(), c.z()))
          tree->setNodeValue(key, value, true);
      }
}

void finish(octomap::OcTree* tree)
{
  tree->updateInnerOccupancy();
  tree->prune();
}

void box(octomap::OcTree* tree, const Vec3& min, const Vec3& max, bool occupied)
{
  fill(tree, min, max, occupied, [&](double x, double y, double z) {
    return x >= min.x && x <= max.x && y >= min.y && y <= max.y && z >= min.z && z <= max.z;
  });
}

void cylinder(octomap::OcTree* tree, double cx, double cy, double r, double z0, double z1, bool occupied)
{
  fill(tree, Vec3{ cx - r, cy - r, z0 }, Vec3{ cx + r, cy + r, z1 }, occupied, [&](double x, double y, double z) {
    return (x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r && z >= z0 && z <= z1;
  });
}

void ellipsoid(octomap::OcTree* tree, const Vec3& c, double rxy, double rz, bool occupied)
{
  fill(tree, Vec3{ c.x - rxy, c.y - rxy, c.z - rz }, Vec3{ c.x + rxy, c.y + rxy, c.z + rz }, occupied,
       [&](double x, double y, double z) {
         const double u = ((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (rxy * rxy);
         const double w = (z - c.z) * (z - c.z) / (rz * rz);
         return u + w <= 1.0;
       });
}
}  // namespace

void addBox(octomap::OcTree* tree, const Vec3& min, const Vec3& max, bool occupied)
{
  box(tree, min, max, occupied);
  finish(tree);
}

void addCylinder(octomap::OcTree* tree, double cx, double cy, double radius, double z_min, double z_max, bool occupied)
{
  cylinder(tree, cx, cy, radius, z_min, z_max, occupied);
  finish(tree);
}

void addEllipsoid(octomap::OcTree* tree, const Vec3& centre, double radius_xy, double radius_z, bool occupied)
{
  ellipsoid(tree, centre, radius_xy, radius_z, occupied);
  finish(tree);
}

Orchard makeOrchard(const OrchardSpec& spec)
{
  Orchard orchard;
  orchard.tree.reset(new octomap::OcTree(spec.resolution));
  octomap::OcTree* tree = orchard.tree.get();
  const double a = spec.row_angle_deg * M_PI / 180.0;
  const double ux = std::cos(a), uy = std::sin(a);  // along the rows
  const double vx = -uy, vy = ux;                   // across
  auto at = [&](double along, double across) { return std::make_pair(along * ux + across * vx, along * uy + across * vy); };

  std::mt19937 rng(spec.seed);
  std::uniform_real_distribution<double> height(spec.height_min, spec.height_max);
  std::uniform_real_distribution<double> width(spec.crown_width_min, spec.crown_width_max);
  for (int r = 0; r < spec.rows; ++r)
    for (int t = 0; t < spec.trees_per_row; ++t)
    {
      SyntheticTree st;
      st.id = static_cast<int>(orchard.trees.size());
      st.row = r;
      const auto xy = at(t * spec.tree_spacing, r * spec.row_spacing);
      st.x = xy.first, st.y = xy.second;
      st.height = height(rng);
      st.crown_width = width(rng);
      orchard.trees.push_back(st);
    }

  // Ground: the bounding box of the rotated orchard rectangle, grown by the margin, one voxel thick.
  const double reach = 0.5 * spec.crown_width_max + spec.ground_margin;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (double along : { -reach, (spec.trees_per_row - 1) * spec.tree_spacing + reach })
    for (double across : { -reach, (spec.rows - 1) * spec.row_spacing + reach })
    {
      const auto xy = at(along, across);
      x0 = std::min(x0, xy.first), x1 = std::max(x1, xy.first);
      y0 = std::min(y0, xy.second), y1 = std::max(y1, xy.second);
    }
  if (spec.free_space)
    box(tree, Vec3{ x0, y0, 0.0 }, Vec3{ x1, y1, spec.height_max + 0.5 }, false);
  box(tree, Vec3{ x0, y0, -spec.resolution }, Vec3{ x1, y1, 0.0 }, true);
  for (const SyntheticTree& st : orchard.trees)
  {
    const double crown_centre = 0.5 * (spec.crown_base + st.height);
    cylinder(tree, st.x, st.y, spec.trunk_radius, 0.0, crown_centre, true);
    ellipsoid(tree, Vec3{ st.x, st.y, crown_centre }, 0.5 * st.crown_width, 0.5 * (st.height - spec.crown_base), true);
  }
  finish(tree);

  // Data-collection waypoints: rows 2k and 2k+1 from the lane between them (gap 2k+1); a last
  // even row from its outer lane. Gap g lies between rows g-1 and g.
  for (const SyntheticTree& st : orchard.trees)
  {
    const int lane = st.row % 2 == 0 ? st.row + 1 : st.row;
    const double across = (lane - 0.5) * spec.row_spacing;
    const double along = (st.id % spec.trees_per_row) * spec.tree_spacing;
    const auto xy = at(along, across);
    TourWaypoint w;
    w.id = st.id;
    w.lane = lane;
    w.pose.x = xy.first;
    w.pose.y = xy.second;
    w.pose.z = std::max(0.5 * st.height, 0.6);
    w.pose.yaw = std::atan2(st.y - w.pose.y, st.x - w.pose.x);
    orchard.collection.push_back(w);
  }
  const auto home = at(-2.0, -0.5 * spec.row_spacing);
  orchard.home = Pose{ home.first, home.second, 1.5, a };
  return orchard;
}

}  // namespace orchard_planner
