// scouting_waypoints: prints the scouting waypoints of eq. 1 (paper section 4.1) and their path
// length. No ROS needed.
//
//   scouting_waypoints --length M --width N --tallest H [--fov 87] [--gimbal 90] [--clearance 0.5]
//                      [--margin 0] [--origin-x 0] [--origin-y 0] [--yaw 0] [--csv]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "orchard_mapping/scouting.h"

namespace
{
void usage()
{
  std::fprintf(stderr,
               "usage: scouting_waypoints --length M --width N --tallest H [--fov DEG] [--gimbal DEG]\n"
               "                          [--clearance M] [--margin M] [--origin-x M] [--origin-y M]\n"
               "                          [--yaw DEG] [--csv]\n"
               "  --length, --width  field size M x N (m)      --tallest  h_tree_max (m)\n"
               "  --fov       FoV_h of the depth camera (deg, default 87, the D435i)\n"
               "  --gimbal    camera angle to the horizontal (deg, default 90 = down)\n"
               "  --clearance h_d - h_tree_max (m, default 0.5)   --margin  border (m, default 0)\n"
               "  --origin-x/--origin-y/--yaw  pose of the field corner in the map (m, m, deg)\n"
               "  --csv       print 'x,y,z,yaw_deg,pitch_deg' lines only\n");
}

bool parseDouble(const char* text, double* out)
{
  char* end = nullptr;
  *out = std::strtod(text, &end);
  return end && *end == '\0' && end != text;
}
}  // namespace

int main(int argc, char** argv)
{
  orchard_mapping::ScoutingField field;
  orchard_mapping::ScoutingConfig config;
  orchard_mapping::FieldPose pose;
  double yaw_deg = 0.0;
  bool csv = false, have_length = false, have_width = false, have_tallest = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--csv")
    {
      csv = true;
      continue;
    }
    if (a == "-h" || a == "--help")
    {
      usage();
      return 0;
    }
    if (i + 1 >= argc)
    {
      std::fprintf(stderr, "scouting_waypoints: %s needs a value\n", a.c_str());
      usage();
      return 2;
    }
    double v;
    if (!parseDouble(argv[++i], &v))
    {
      std::fprintf(stderr, "scouting_waypoints: %s: '%s' is not a number\n", a.c_str(), argv[i]);
      return 2;
    }
    if (a == "--length") { field.length = v; have_length = true; }
    else if (a == "--width") { field.width = v; have_width = true; }
    else if (a == "--tallest") { field.tallest_tree = v; have_tallest = true; }
    else if (a == "--fov") config.fov_horizontal_deg = v;
    else if (a == "--gimbal") config.gimbal_angle_deg = v;
    else if (a == "--clearance") config.clearance = v;
    else if (a == "--margin") config.margin = v;
    else if (a == "--origin-x") pose.x = v;
    else if (a == "--origin-y") pose.y = v;
    else if (a == "--yaw") yaw_deg = v;
    else
    {
      std::fprintf(stderr, "scouting_waypoints: unknown option %s\n", a.c_str());
      usage();
      return 2;
    }
  }
  if (!have_length || !have_width || !have_tallest)
  {
    std::fprintf(stderr, "scouting_waypoints: --length, --width and --tallest are required\n");
    usage();
    return 2;
  }
  pose.yaw = yaw_deg * M_PI / 180.0;
  orchard_mapping::ScoutingPlan plan;
  const std::string error = orchard_mapping::planScouting(field, config, &plan);
  if (!error.empty())
  {
    std::fprintf(stderr, "scouting_waypoints: %s\n", error.c_str());
    return 2;
  }
  const auto waypoints = orchard_mapping::toMap(plan.waypoints, pose);
  if (!csv)
  {
    std::printf("# step length SL = %.4f m (eq. 1), altitude h_d = %.3f m, %zu lines x %zu = %zu waypoints, "
                "path length %.3f m\n",
                plan.step_length, plan.altitude, plan.lines, plan.per_line, waypoints.size(), plan.path_length);
    std::printf("# i x y z yaw_deg pitch_deg\n");
  }
  for (std::size_t i = 0; i < waypoints.size(); ++i)
  {
    const auto& w = waypoints[i];
    if (csv)
      std::printf("%.4f,%.4f,%.4f,%.3f,%.3f\n", w.x, w.y, w.z, w.yaw * 180.0 / M_PI, w.gimbal_pitch * 180.0 / M_PI);
    else
      std::printf("%zu %.4f %.4f %.4f %.3f %.3f\n", i, w.x, w.y, w.z, w.yaw * 180.0 / M_PI,
                  w.gimbal_pitch * 180.0 / M_PI);
  }
  return 0;
}
