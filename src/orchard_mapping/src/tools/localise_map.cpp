// localise_map: trees and rows of a saved map (.bt / .ot), as tree_localisation_node finds them
// (paper section 4.3). No ROS needed.
//
//   localise_map MAP [--centre auto|top|stem|bbox] [--ground-threshold M] [--cluster-tolerance M]
//                    [--row-tolerance M] [--min-tree-separation M] [--csv]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include "orchard_mapping/map_queries.h"
#include "orchard_mapping/tree_localisation.h"

int main(int argc, char** argv)
{
  if (argc < 2 || std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help")
  {
    std::fprintf(stderr, "usage: localise_map MAP.bt|MAP.ot [--centre auto|top|stem|bbox] [--ground-threshold M]\n"
                         "                    [--cluster-tolerance M] [--row-tolerance M] [--min-tree-separation M]\n"
                         "                    [--stem-max-z M] [--stem-radius M] [--stem-min-height M] [--csv]\n");
    return argc < 2 ? 2 : 0;
  }
  const std::string file = argv[1];
  orchard_mapping::LocalisationConfig config;
  bool csv = false;
  for (int i = 2; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--csv")
    {
      csv = true;
      continue;
    }
    if (i + 1 >= argc)
    {
      std::fprintf(stderr, "localise_map: %s needs a value\n", a.c_str());
      return 2;
    }
    const std::string v = argv[++i];
    if (a == "--centre")
      config.centre_method = v;
    else if (a == "--ground-threshold")
      config.ground_threshold = std::atof(v.c_str());
    else if (a == "--cluster-tolerance")
      config.cluster_tolerance = std::atof(v.c_str());
    else if (a == "--row-tolerance")
      config.row_tolerance = std::atof(v.c_str());
    else if (a == "--min-tree-separation")
      config.min_tree_separation = std::atof(v.c_str());
    else if (a == "--stem-max-z")
      config.stem_max_z = std::atof(v.c_str());
    else if (a == "--stem-radius")
      config.stem_radius = std::atof(v.c_str());
    else if (a == "--stem-min-height")
      config.stem_min_height = std::atof(v.c_str());
    else
    {
      std::fprintf(stderr, "localise_map: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::unique_ptr<octomap::OcTree> tree;
  if (file.size() > 3 && file.compare(file.size() - 3, 3, ".bt") == 0)
  {
    tree.reset(new octomap::OcTree(0.1));
    if (!tree->readBinary(file))
    {
      std::fprintf(stderr, "localise_map: cannot read %s\n", file.c_str());
      return 1;
    }
  }
  else
  {
    tree.reset(dynamic_cast<octomap::OcTree*>(octomap::AbstractOcTree::read(file)));
    if (!tree)
    {
      std::fprintf(stderr, "localise_map: %s is not an OcTree .ot file\n", file.c_str());
      return 1;
    }
  }
  const auto centers = orchard_mapping::occupiedCenters(*tree, orchard_mapping::CenterOptions());
  orchard_mapping::Localisation loc;
  const std::string error = orchard_mapping::localiseTrees(centers, tree->getResolution(), config, &loc);
  if (!error.empty())
  {
    std::fprintf(stderr, "localise_map: %s\n", error.c_str());
    return 2;
  }
  if (!csv)
    std::printf("# %zu trees in %zu rows, row direction %.3f deg, from %zu occupied voxels at %.3f m (%zu clusters, "
                "%zu rejected, %zu split); centres: %s\n# id row x y height crown_width source bbox_x bbox_y top_x "
                "top_y stem_x stem_y\n",
                loc.trees.size(), loc.rows.size(), loc.row_direction * 180.0 / M_PI, centers.size(),
                tree->getResolution(), loc.clusters, loc.rejected_clusters, loc.split_clusters,
                config.centre_method.c_str());
  else
    std::printf("id,row,x,y,height,crown_width,source,bbox_x,bbox_y,top_x,top_y,stem_x,stem_y\n");
  for (const auto& t : loc.trees)
    std::printf(csv ? "%u,%d,%.4f,%.4f,%.3f,%.3f,%s,%.4f,%.4f,%.4f,%.4f,%s,%s\n"
                    : "%u %d %.4f %.4f %.3f %.3f %s %.4f %.4f %.4f %.4f %s %s\n",
                t.id, t.row, t.x, t.y, t.height, t.crown_width, t.centre_source.c_str(), t.bbox_x, t.bbox_y,
                t.top_x, t.top_y, t.has_stem ? std::to_string(t.stem_x).c_str() : "nan",
                t.has_stem ? std::to_string(t.stem_y).c_str() : "nan");
  return 0;
}
