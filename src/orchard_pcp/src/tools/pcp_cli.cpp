// pcp_cli: the point cloud pipeline on .pcd / .ply files or a folder of them, printing JSON.
//
//   rosrun orchard_pcp pcp_cli FILE.pcd|FILE.ply|FOLDER [--params FILE.yaml] [--set key=value]...
//        [--fast] [--pitch DEG] [--all-clusters] [--dump-clusters DIR] [--indent N]
//
// One file: one JSON object (stages with ms and points, ground plane, clusters with their check
// result, height, width, trunk diameter, crown width, centroid, stem, box). A folder: a JSON
// object {"frames": [...], "summary": {...}}. Exit status 2 on a bad parameter, 1 on a bad file.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "orchard_pcp/cloud_io.h"
#include "orchard_pcp/config.h"
#include "orchard_pcp/pipeline.h"

namespace {

void usage() {
  std::cerr << "usage: pcp_cli FILE.pcd|FILE.ply|FOLDER [--params FILE.yaml] [--set key=value]... [--fast]\n"
               "               [--pitch DEG] [--all-clusters] [--dump-clusters DIR] [--indent N]\n"
               "  --params FILE   parameters (config/pcp.yaml layout); defaults are the paper's\n"
               "  --set k=v       one parameter, e.g. --set outliers/mean_k=30 (after --params)\n"
               "  --fast          start from the project's fast configuration instead of the paper's\n"
               "  --pitch DEG     camera pitch (+ = down) for height/axis gravity\n"
               "  --all-clusters  also list clusters rejected for too few points\n"
               "  --dump-clusters DIR  write DIR/<frame>_clusters.bin (float32 x, y, z, cluster id)\n"
               "  --list-params   print every parameter with its type, range and meaning\n";
}

std::string baseName(const std::string& path) {
  std::string b = path.substr(path.find_last_of('/') + 1);
  const auto dot = b.find_last_of('.');
  return dot == std::string::npos ? b : b.substr(0, dot);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace orchard_pcp;
  std::string input, params, dump;
  std::vector<std::pair<std::string, std::string>> sets;
  bool fast = false, all = false;
  bool have_pitch = false;
  double pitch = 0.0;
  int indent = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&](const char* what) -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "pcp_cli: " << a << " needs " << what << "\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--params") {
      params = next("a file");
    } else if (a == "--set") {
      const std::string kv = next("key=value");
      const auto eq = kv.find('=');
      if (eq == std::string::npos) {
        std::cerr << "pcp_cli: --set needs key=value, got '" << kv << "'\n";
        return 2;
      }
      sets.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (a == "--fast") {
      fast = true;
    } else if (a == "--pitch") {
      pitch = std::atof(next("degrees").c_str());
      have_pitch = true;
    } else if (a == "--all-clusters") {
      all = true;
    } else if (a == "--dump-clusters") {
      dump = next("a folder");
    } else if (a == "--indent") {
      indent = std::atoi(next("a number").c_str());
    } else if (a == "--list-params") {
      for (const auto& p : parameterTable())
        std::cout << p.name << " (" << p.type << ", " << p.range << "): " << p.doc << "\n";
      return 0;
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "pcp_cli: unknown option " << a << "\n";
      usage();
      return 2;
    } else if (input.empty()) {
      input = a;
    } else {
      std::cerr << "pcp_cli: one input only (a file or a folder)\n";
      return 2;
    }
  }
  if (input.empty()) {
    usage();
    return 2;
  }

  Config config = fast ? Config::fast() : Config();
  try {
    if (!params.empty()) config = loadConfigFile(params, config);
    std::map<std::string, std::string> kv(sets.begin(), sets.end());
    if (have_pitch) kv["height/pitch_deg"] = std::to_string(pitch);
    applyParams(config, kv);
  } catch (const ConfigError& e) {
    std::cerr << "pcp_cli: bad parameter " << e.what() << "\n";
    return 2;
  }
  const Pipeline pipeline(config);

  std::vector<std::string> files;
  try {
    files = listClouds(input);
  } catch (const std::exception& e) {
    std::cerr << "pcp_cli: " << e.what() << "\n";
    return 1;
  }
  const bool folder = files.size() != 1 || files[0] != input;
  JsonOptions opt;
  opt.all_clusters = all;
  opt.indent = folder ? 0 : indent;
  int failed = 0;
  double total_ms = 0.0, total_cpu_ms = 0.0;
  std::size_t detections = 0, processed = 0;
  std::map<std::string, double> stage_ms, stage_cpu_ms;
  std::vector<std::string> stage_order;
  if (folder) std::cout << "{\"frames\": [\n";
  bool first = true;
  for (const auto& f : files) {
    Cloud::Ptr cloud;
    try {
      cloud = loadCloud(f);
    } catch (const std::exception& e) {
      std::cerr << "pcp_cli: " << e.what() << "\n";
      ++failed;
      continue;
    }
    const Result r = pipeline.process(*cloud);
    ++processed;
    total_ms += r.total_ms;
    total_cpu_ms += r.total_cpu_ms;
    detections += r.accepted();
    for (const auto& s : r.stages) {
      if (!stage_ms.count(s.name)) stage_order.push_back(s.name);
      stage_ms[s.name] += s.ms;
      stage_cpu_ms[s.name] += s.cpu_ms;
    }
    if (!dump.empty()) {
      try {
        writeClusterPoints(r, dump + "/" + baseName(f) + "_clusters.bin",
                           all ? 1 : static_cast<std::size_t>(config.checks.min_points));
      } catch (const std::exception& e) {
        std::cerr << "pcp_cli: " << e.what() << "\n";
        return 1;
      }
    }
    if (folder) std::cout << (first ? "" : ",\n");
    std::cout << resultToJson(r, f, opt);
    if (!folder) std::cout << "\n";
    std::cout.flush();
    first = false;
  }
  if (folder) {
    std::ostringstream s;
    s << "\n], \"summary\": {\"files\": " << files.size() << ", \"processed\": " << processed
      << ", \"failed\": " << failed << ", \"detections\": " << detections << ", \"mean_ms\": "
      << (processed ? total_ms / processed : 0.0) << ", \"mean_cpu_ms\": "
      << (processed ? total_cpu_ms / processed : 0.0) << ", \"fps\": "
      << (total_ms > 0 ? 1000.0 * processed / total_ms : 0.0) << ", \"fps_cpu\": "
      << (total_cpu_ms > 0 ? 1000.0 * processed / total_cpu_ms : 0.0) << ", \"stage_mean_ms\": {";
    for (std::size_t i = 0; i < stage_order.size(); ++i)
      s << (i ? ", " : "") << "\"" << stage_order[i] << "\": " << stage_ms[stage_order[i]] / std::max<std::size_t>(1, processed);
    s << "}, \"stage_mean_cpu_ms\": {";
    for (std::size_t i = 0; i < stage_order.size(); ++i)
      s << (i ? ", " : "") << "\"" << stage_order[i]
        << "\": " << stage_cpu_ms[stage_order[i]] / std::max<std::size_t>(1, processed);
    s << "}}}\n";
    std::cout << s.str();
  }
  return failed ? 1 : 0;
}
