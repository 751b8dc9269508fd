// pcp_cli: the point cloud pipeline on .pcd / .ply files or a folder of them, printing JSON.
//
//   rosrun orchard_pcp pcp_cli FILE.pcd|FILE.ply|FOLDER [--params FILE.yaml] [--set key=value]...
//        [--fast] [--pitch DEG] [--all-clusters] [--dump-clusters DIR] [--indent N]
//
// One file: one JSON object (stages with ms and points, ground plane, clusters with their check
// result, height, width, trunk diameter, crown width, centroid, stem, box). A folder: a JSON
// object {"frames": [...], "summary": {...}}; a file refused by the pre-check (cloud_check.h)
// is listed in the summary and the others still processed. Exit status 0; 2 on a bad argument or
// parameter, a refused file or a folder without clouds; 1 when a file that passed the check
// cannot be read, or the output cannot be written.
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "orchard_pcp/cloud_io.h"
#include "orchard_pcp/config.h"
#include "orchard_pcp/isa.h"
#include "orchard_pcp/pipeline.h"

namespace {

using namespace orchard_pcp;

void usage() {
  std::cerr << "usage: pcp_cli FILE.pcd|FILE.ply|FOLDER [--params FILE.yaml] [--set key=value]... [--fast]\n"
               "               [--pitch DEG] [--all-clusters] [--dump-clusters DIR] [--indent N]\n"
               "  --params FILE   parameters (config/pcp.yaml layout); defaults are the paper's\n"
               "  --set k=v       one parameter, e.g. --set outliers/mean_k=30 (after --params)\n"
               "  --fast          start from the project's fast configuration instead of the paper's\n"
               "  --pitch DEG     camera pitch (+ = down) for height/axis gravity, in [-90, 90]\n"
               "  --all-clusters  also list clusters rejected for too few points\n"
               "  --dump-clusters DIR  write DIR/<frame>_clusters.bin (float32 x, y, z, cluster id)\n"
               "  --indent N      indent a single file's JSON by N spaces (0..16)\n"
               "  --list-params   print every parameter with its type, range and meaning\n";
}

// Thrown with the exit status and the message for stderr.
struct Exit {
  int status;
  std::string message;
};

struct Options {
  std::string input, params, dump;
  std::vector<std::pair<std::string, std::string>> sets;
  bool fast = false, all = false, have_pitch = false;
  double pitch = 0.0;
  int indent = 0;
};

// The whole text as a finite number in [lo, hi], or exit 2 naming the option.
double strictNumber(const std::string& option, const std::string& text, double lo, double hi) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream os;
    os << option << " needs a number in [" << lo << ", " << hi << "], got '" << text << "'";
    throw Exit{2, os.str()};
  }
  return v;
}

// Returns false when the option was handled completely (--help, --list-params).
bool parseArgs(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&](const char* what) -> std::string {
      if (i + 1 >= argc) throw Exit{2, a + " needs " + what};
      return argv[++i];
    };
    if (a == "--params") {
      o.params = next("a file");
    } else if (a == "--set") {
      const std::string kv = next("key=value");
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw Exit{2, "--set needs key=value, got '" + kv + "'"};
      o.sets.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (a == "--fast") {
      o.fast = true;
    } else if (a == "--pitch") {
      o.pitch = strictNumber(a, next("degrees"), -90.0, 90.0);
      o.have_pitch = true;
    } else if (a == "--all-clusters") {
      o.all = true;
    } else if (a == "--dump-clusters") {
      o.dump = next("a folder");
    } else if (a == "--indent") {
      const double n = strictNumber(a, next("a number"), 0, 16);
      if (n != std::floor(n)) throw Exit{2, "--indent needs a whole number, got '" + std::string(argv[i]) + "'"};
      o.indent = static_cast<int>(n);
    } else if (a == "--list-params") {
      for (const auto& p : parameterTable())
        std::cout << p.name << " (" << p.type << ", " << p.range << "): " << p.doc << "\n";
      return false;
    } else if (a == "-h" || a == "--help") {
      usage();
      return false;
    } else if (!a.empty() && a[0] == '-') {
      usage();
      throw Exit{2, "unknown option " + a};
    } else if (o.input.empty()) {
      o.input = a;
    } else {
      throw Exit{2, "one input only (a file or a folder)"};
    }
  }
  if (o.input.empty()) {
    usage();
    throw Exit{2, "no input"};
  }
  return true;
}

Config makeConfig(const Options& o) {
  Config config = o.fast ? Config::fast() : Config();
  try {
    if (!o.params.empty()) config = loadConfigFile(o.params, config);
    std::map<std::string, std::string> kv(o.sets.begin(), o.sets.end());
    if (o.have_pitch) kv["height/pitch_deg"] = std::to_string(o.pitch);
    applyParams(config, kv);
  } catch (const ConfigError& e) {
    throw Exit{2, std::string("bad parameter ") + e.what()};
  }
  return config;
}

// Writes to standard output now; a full disk or a closed pipe ends the run, said.
void emit(const std::string& text) {
  std::cout << text;
  std::cout.flush();
  if (!std::cout) throw Exit{1, "cannot write the results to standard output (" + std::string(std::strerror(errno)) + ")"};
}

std::string baseName(const std::string& path) {
  std::string b = path.substr(path.find_last_of('/') + 1);
  const auto dot = b.find_last_of('.');
  return dot == std::string::npos ? b : b.substr(0, dot);
}

// Running totals of a folder.
struct Batch {
  std::size_t processed = 0, detections = 0;
  double total_ms = 0.0, total_cpu_ms = 0.0;
  std::map<std::string, double> stage_ms, stage_cpu_ms;
  std::vector<std::string> stage_order;
  std::vector<std::pair<std::string, std::string>> refused, failed;  // file, reason

  void add(const Result& r) {
    ++processed;
    total_ms += r.total_ms;
    total_cpu_ms += r.total_cpu_ms;
    detections += r.accepted();
    for (const auto& s : r.stages) {
      if (!stage_ms.count(s.name)) stage_order.push_back(s.name);
      stage_ms[s.name] += s.ms;
      stage_cpu_ms[s.name] += s.cpu_ms;
    }
  }
};

std::string problemsJson(const std::vector<std::pair<std::string, std::string>>& list) {
  std::string s = "[";
  for (std::size_t i = 0; i < list.size(); ++i)
    s += (i ? ", " : "") + std::string("{\"file\": \"") + jsonEscape(list[i].first) + "\", \"reason\": \"" +
         jsonEscape(list[i].second) + "\"}";
  return s + "]";
}

std::string summaryJson(const Batch& b, std::size_t files) {
  const double n = static_cast<double>(std::max<std::size_t>(1, b.processed));
  std::ostringstream s;
  s << "\n], \"summary\": {\"files\": " << files << ", \"processed\": " << b.processed
    << ", \"failed\": " << b.failed.size() << ", \"refused\": " << b.refused.size()
    << ", \"refused_files\": " << problemsJson(b.refused) << ", \"failed_files\": " << problemsJson(b.failed)
    << ", \"detections\": " << b.detections << ", \"mean_ms\": " << b.total_ms / n
    << ", \"mean_cpu_ms\": " << b.total_cpu_ms / n
    << ", \"fps\": " << (b.total_ms > 0 ? 1000.0 * b.processed / b.total_ms : 0.0)
    << ", \"fps_cpu\": " << (b.total_cpu_ms > 0 ? 1000.0 * b.processed / b.total_cpu_ms : 0.0)
    << ", \"isa\": \"" << isaName(activeIsa()) << "\", \"stage_mean_ms\": {";
  for (std::size_t i = 0; i < b.stage_order.size(); ++i)
    s << (i ? ", " : "") << "\"" << b.stage_order[i] << "\": " << b.stage_ms.at(b.stage_order[i]) / n;
  s << "}, \"stage_mean_cpu_ms\": {";
  for (std::size_t i = 0; i < b.stage_order.size(); ++i)
    s << (i ? ", " : "") << "\"" << b.stage_order[i] << "\": " << b.stage_cpu_ms.at(b.stage_order[i]) / n;
  s << "}}}\n";
  return s.str();
}

// One file through the pipeline: its JSON, or a refusal / failure noted in `batch`.
bool runFile(const std::string& f, const Pipeline& pipeline, const Options& o, const Config& config, Batch& batch,
             std::string& json) {
  Cloud::Ptr cloud;
  try {
    cloud = loadCloud(f);
  } catch (const CloudFileRefused& e) {
    std::cerr << "pcp_cli: " << e.what() << "\n";
    batch.refused.emplace_back(f, e.reason());
    return false;
  } catch (const std::exception& e) {
    std::cerr << "pcp_cli: " << e.what() << "\n";
    batch.failed.emplace_back(f, e.what());
    return false;
  }
  const Result r = pipeline.process(*cloud);
  batch.add(r);
  if (!o.dump.empty()) {
    try {
      writeClusterPoints(r, o.dump + "/" + baseName(f) + "_clusters.bin",
                         o.all ? 1 : static_cast<std::size_t>(config.checks.min_points));
    } catch (const std::exception& e) {
      throw Exit{1, e.what()};
    }
  }
  JsonOptions opt;
  opt.all_clusters = o.all;
  opt.indent = o.indent;
  json = resultToJson(r, f, opt);
  return true;
}

int run(const Options& o) {
  const Config config = makeConfig(o);
  const Pipeline pipeline(config);
  std::vector<std::string> files;
  try {
    files = listClouds(o.input);
  } catch (const std::exception& e) {
    throw Exit{2, e.what()};
  }
  const bool folder = files.size() != 1 || files[0] != o.input;
  if (folder && files.empty()) throw Exit{2, o.input + ": no .pcd or .ply file in the folder"};
  Batch batch;
  if (!folder) {
    std::string json;
    if (!runFile(files[0], pipeline, o, config, batch, json)) return batch.refused.empty() ? 1 : 2;
    emit(json + "\n");
    return 0;
  }
  Options folder_options = o;
  folder_options.indent = 0;  // one line a frame
  emit("{\"frames\": [\n");
  bool first = true;
  for (const auto& f : files) {
    std::string json;
    if (!runFile(f, pipeline, folder_options, config, batch, json)) continue;
    emit((first ? "" : ",\n") + json);
    first = false;
  }
  emit(summaryJson(batch, files.size()));
  return !batch.refused.empty() ? 2 : !batch.failed.empty() ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe is a write error, reported, not a silent death
  try {
    Options o;
    if (!parseArgs(argc, argv, o)) return 0;
    return run(o);
  } catch (const Exit& e) {
    std::cerr << "pcp_cli: " << e.message << "\n";
    return e.status;
  }
}
