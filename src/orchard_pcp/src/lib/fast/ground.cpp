// The RANSAC ground plane of the fast configuration: PCL's loop and plane model, only the inlier
// count of each hypothesis vectorized (kernels.h).
#include <pcl/sample_consensus/sac_model_plane.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels.h"
#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace stages {

bool groundPlaneFast(const Cloud::ConstPtr& in, const GroundConfig& config, const Eigen::Vector3f& up,
                     Eigen::Vector4f& plane, std::vector<int>& inliers) {
  inliers.clear();
  const std::size_t n = in->size();
  if (n < 3 || n < static_cast<std::size_t>(config.min_inliers)) return false;
  // PCL's RANSAC (pcl::RandomSampleConsensus::computeModel, as pcl::SACSegmentation runs it):
  // PCL's plane model draws the samples (its seeded generator: the same hypotheses, in the same
  // order) and computes their coefficients; only the inlier count is ours, vectorized.
  pcl::SampleConsensusModelPlane<Point> model(in, false);
  const fast::Kernels& kern = fast::kernels();
  std::vector<float> xs(n), ys(n), zs(n);
  for (std::size_t i = 0; i < n; ++i) {
    xs[i] = (*in)[i].x;
    ys[i] = (*in)[i].y;
    zs[i] = (*in)[i].z;
  }
  const float thr = static_cast<float>(config.distance_threshold);
  const double log_probability = std::log(1.0 - config.probability);
  const double one_over_indices = 1.0 / static_cast<double>(n);
  const unsigned max_skip = static_cast<unsigned>(config.max_iterations) * 10;
  double k = std::numeric_limits<double>::max();
  std::size_t best = 0;
  int iterations = 0;
  unsigned skipped = 0;
  pcl::Indices selection, best_selection;
  Eigen::VectorXf coeff(4), best_coeff(4);
  while (true) {
    model.getSamples(iterations, selection);
    if (selection.empty()) break;
    if (!model.computeModelCoefficients(selection, coeff)) {
      if (++skipped < max_skip) continue;
      break;
    }
    const float pl[4] = {coeff[0], coeff[1], coeff[2], coeff[3]};
    const std::size_t cnt = kern.count_plane(xs.data(), ys.data(), zs.data(), n, pl, thr);
    if (cnt > best) {
      best = cnt;
      best_selection = selection;
      best_coeff = coeff;
      const double w = static_cast<double>(best) * one_over_indices;
      double p_outliers = 1.0 - std::pow(w, static_cast<double>(selection.size()));
      p_outliers = std::max(std::numeric_limits<double>::epsilon(), p_outliers);
      p_outliers = std::min(1.0 - std::numeric_limits<double>::epsilon(), p_outliers);
      k = log_probability / std::log(p_outliers);
    }
    ++iterations;
    if (iterations > k || iterations > config.max_iterations) break;
  }
  if (best_selection.empty()) return false;
  // pcl::SACSegmentation's refinement: least-squares plane of the inliers, then its inliers.
  pcl::Indices idx;
  model.selectWithinDistance(best_coeff, config.distance_threshold, idx);
  Eigen::VectorXf refined(4);
  model.optimizeModelCoefficients(idx, best_coeff, refined);
  model.selectWithinDistance(refined, config.distance_threshold, idx);
  if (idx.size() < static_cast<std::size_t>(std::max(config.min_inliers, 3))) return false;
  plane = Eigen::Vector4f(refined[0], refined[1], refined[2], refined[3]);
  const float len = plane.head<3>().norm();
  if (!(len > 0.0f) || !std::isfinite(len)) return false;
  plane /= len;
  if (plane.head<3>().dot(up) < 0.0f) plane = -plane;
  inliers.assign(idx.begin(), idx.end());
  std::sort(inliers.begin(), inliers.end());
  return true;
}

}  // namespace stages
}  // namespace orchard_pcp
