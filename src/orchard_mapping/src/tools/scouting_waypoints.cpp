// scouting_waypoints: prints the scouting waypoints of eq. 1 (paper section 4.1) and their path
// length. No ROS needed.
//
//   scouting_waypoints --length M --width N --tallest H [--fov 87] [--gimbal 90] [--clearance 0.5]
//                      [--margin 0] [--origin-x 0] [--origin-y 0] [--yaw 0] [--csv]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <string>
#include <vector>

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

struct Options
{
  orchard_mapping::ScoutingField field;
  orchard_mapping::ScoutingConfig config;
  orchard_mapping::FieldPose pose;  // yaw in rad, from --yaw in degrees
  bool csv = false;
};

// The value a numeric option sets; null for an unknown option.
double* optionField(const std::string& a, Options* o, double* yaw_deg)
{
  if (a == "--length")
    return &o->field.length;
  if (a == "--width")
    return &o->field.width;
  if (a == "--tallest")
    return &o->field.tallest_tree;
  if (a == "--fov")
    return &o->config.fov_horizontal_deg;
  if (a == "--gimbal")
    return &o->config.gimbal_angle_deg;
  if (a == "--clearance")
    return &o->config.clearance;
  if (a == "--margin")
    return &o->config.margin;
  if (a == "--origin-x")
    return &o->pose.x;
  if (a == "--origin-y")
    return &o->pose.y;
  if (a == "--yaw")
    return yaw_deg;
  return nullptr;
}

// The exit code when the program ends here (help, a bad argument), else -1.
int parseArguments(int argc, char** argv, Options* options)
{
  double yaw_deg = 0.0;
  std::set<std::string> given;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--csv")
    {
      options->csv = true;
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
    double* field = optionField(a, options, &yaw_deg);
    if (field == nullptr)
    {
      std::fprintf(stderr, "scouting_waypoints: unknown option %s\n", a.c_str());
      usage();
      return 2;
    }
    *field = v;
    given.insert(a);
  }
  if (!given.count("--length") || !given.count("--width") || !given.count("--tallest"))
  {
    std::fprintf(stderr, "scouting_waypoints: --length, --width and --tallest are required\n");
    usage();
    return 2;
  }
  options->pose.yaw = yaw_deg * M_PI / 180.0;
  return -1;
}

void printWaypoints(const orchard_mapping::ScoutingPlan& plan, const std::vector<orchard_mapping::ScoutingWaypoint>& waypoints,
                    bool csv)
{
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
}
}  // namespace

int main(int argc, char** argv)
{
  Options options;
  const int exit_code = parseArguments(argc, argv, &options);
  if (exit_code >= 0)
    return exit_code;
  orchard_mapping::ScoutingPlan plan;
  const std::string error = orchard_mapping::planScouting(options.field, options.config, &plan);
  if (!error.empty())
  {
    std::fprintf(stderr, "scouting_waypoints: %s\n", error.c_str());
    return 2;
  }
  printWaypoints(plan, orchard_mapping::toMap(plan.waypoints, options.pose), options.csv);
  return 0;
}
