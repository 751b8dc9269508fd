// localise_map: trees and rows of a saved map (.bt / .ot), as tree_localisation_node finds them
// (paper section 4.3). No ROS needed.
//
//   localise_map MAP [--centre auto|top|stem|bbox] [--ground-threshold M] [--cluster-tolerance M]
//                    [--row-tolerance M] [--min-tree-separation M] [--csv]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <octomap/OcTree.h>
#include <orchard_plumbing/octree_io.h>

#include "orchard_mapping/map_queries.h"
#include "orchard_mapping/tree_localisation.h"

namespace
{
struct Options
{
  std::string file;
  orchard_mapping::LocalisationConfig config;
  bool csv = false;
};

void usage()
{
  std::fprintf(stderr, "usage: localise_map MAP.bt|MAP.ot [--centre auto|top|stem|bbox] [--ground-threshold M]\n"
                       "                    [--cluster-tolerance M] [--row-tolerance M] [--min-tree-separation M]\n"
                       "                    [--stem-max-z M] [--stem-radius M] [--stem-min-height M] [--csv]\n");
}

// Sets the config field of one option with a value: "" or what is wrong (an unknown option, a
// value that is not a finite number).
std::string setOption(const std::string& option, const std::string& value, orchard_mapping::LocalisationConfig* config)
{
  if (option == "--centre")
  {
    config->centre_method = value;
    return "";
  }
  double* field = nullptr;
  if (option == "--ground-threshold")
    field = &config->ground_threshold;
  else if (option == "--cluster-tolerance")
    field = &config->cluster_tolerance;
  else if (option == "--row-tolerance")
    field = &config->row_tolerance;
  else if (option == "--min-tree-separation")
    field = &config->min_tree_separation;
  else if (option == "--stem-max-z")
    field = &config->stem_max_z;
  else if (option == "--stem-radius")
    field = &config->stem_radius;
  else if (option == "--stem-min-height")
    field = &config->stem_min_height;
  if (field == nullptr)
    return "unknown option " + option;
  char* end = nullptr;
  const double number = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || !std::isfinite(number))
    return option + " needs a number, got '" + value + "'";
  *field = number;
  return "";
}

// The exit code when the program ends here (help, a bad argument), else -1.
int parseArguments(int argc, char** argv, Options* options)
{
  if (argc < 2 || std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help")
  {
    usage();
    return argc < 2 ? 2 : 0;
  }
  options->file = argv[1];
  for (int i = 2; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--csv")
    {
      options->csv = true;
      continue;
    }
    if (i + 1 >= argc)
    {
      std::fprintf(stderr, "localise_map: %s needs a value\n", a.c_str());
      return 2;
    }
    const std::string error = setOption(a, argv[++i], &options->config);
    if (!error.empty())
    {
      std::fprintf(stderr, "localise_map: %s\n", error.c_str());
      return 2;
    }
  }
  return -1;
}

// The map of a .bt or .ot file, its stream checked first; null (and the reason printed) when it
// cannot be used.
std::unique_ptr<octomap::OcTree> readMap(const std::string& file)
{
  std::string why;
  orchard_plumbing::OctreeStreamInfo info;
  std::unique_ptr<octomap::OcTree> tree = orchard_plumbing::loadMapFile(file, &why, &info);
  if (!tree)
    std::fprintf(stderr, "localise_map: %s\n", why.c_str());
  return tree;
}

void printTrees(const orchard_mapping::Localisation& loc, const Options& options, std::size_t voxels,
                double resolution)
{
  if (!options.csv)
    std::printf("# %zu trees in %zu rows, row direction %.3f deg, from %zu occupied voxels at %.3f m (%zu clusters, "
                "%zu rejected, %zu split); centres: %s\n# id row x y height crown_width source bbox_x bbox_y top_x "
                "top_y stem_x stem_y\n",
                loc.trees.size(), loc.rows.size(), loc.row_direction * 180.0 / M_PI, voxels, resolution, loc.clusters,
                loc.rejected_clusters, loc.split_clusters, options.config.centre_method.c_str());
  else
    std::printf("id,row,x,y,height,crown_width,source,bbox_x,bbox_y,top_x,top_y,stem_x,stem_y\n");
  for (const auto& t : loc.trees)
    std::printf(options.csv ? "%u,%d,%.4f,%.4f,%.3f,%.3f,%s,%.4f,%.4f,%.4f,%.4f,%s,%s\n"
                            : "%u %d %.4f %.4f %.3f %.3f %s %.4f %.4f %.4f %.4f %s %s\n",
                t.id, t.row, t.x, t.y, t.height, t.crown_width, t.centre_source.c_str(), t.bbox_x, t.bbox_y,
                t.top_x, t.top_y, t.has_stem ? std::to_string(t.stem_x).c_str() : "nan",
                t.has_stem ? std::to_string(t.stem_y).c_str() : "nan");
}
}  // namespace

int main(int argc, char** argv)
{
  Options options;
  const int exit_code = parseArguments(argc, argv, &options);
  if (exit_code >= 0)
    return exit_code;
  const std::unique_ptr<octomap::OcTree> tree = readMap(options.file);
  if (!tree)
    return 2;
  std::vector<orchard_mapping::Point3> centers;
  try
  {
    centers = orchard_mapping::occupiedCenters(*tree, orchard_mapping::CenterOptions());
  }
  catch (const std::length_error& e)
  {
    std::fprintf(stderr, "localise_map: %s: %s\n", options.file.c_str(), e.what());
    return 2;
  }
  orchard_mapping::Localisation loc;
  const std::string error = orchard_mapping::localiseTrees(centers, tree->getResolution(), options.config, &loc);
  if (!error.empty())
  {
    std::fprintf(stderr, "localise_map: %s\n", error.c_str());
    return 2;
  }
  printTrees(loc, options, centers.size(), tree->getResolution());
  return 0;
}
