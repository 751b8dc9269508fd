// Row direction and rows (sec. 4.3: rows are farther apart than neighbouring trees): the
// direction from the trees' nearest-neighbour directions, refined by the pooled within-row
// principal axis, then the trees grouped by their distance across it and ordered along it.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "localisation/angles.h"
#include "localisation/stages.h"

namespace orchard_mapping
{
using localisation::kPi;
using localisation::wrapHalfPi;

namespace
{
// Rows as groups of point indices along the across coordinate, split where the gap exceeds tol.
std::vector<std::vector<std::size_t>> groupAcross(const std::vector<double>& across, double tol)
{
  std::vector<std::size_t> order(across.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return across[a] < across[b]; });
  std::vector<std::vector<std::size_t>> rows;
  for (std::size_t k = 0; k < order.size(); ++k)
  {
    if (k == 0 || across[order[k]] - across[order[k - 1]] > tol)
      rows.emplace_back();
    rows.back().push_back(order[k]);
  }
  return rows;
}

// Direction of the rows from the directions to each point's two nearest neighbours: neighbours
// along a row are closer than rows are apart (the paper's assumption, sec. 4.3). The mode of a
// smoothed histogram of those directions (mod 180 deg), refined by the mean of the doubled angles
// near it; so gaps (missing trees) that make some neighbours lie across the rows do not matter.
double neighbourDirection(const std::vector<double>& x, const std::vector<double>& y)
{
  const std::size_t n = x.size();
  const std::size_t k = std::min<std::size_t>(2, n - 1);
  std::vector<double> angles;
  for (std::size_t i = 0; i < n; ++i)
  {
    std::vector<std::pair<double, std::size_t>> d;
    d.reserve(n - 1);
    for (std::size_t j = 0; j < n; ++j)
      if (j != i)
        d.emplace_back(std::hypot(x[j] - x[i], y[j] - y[i]), j);
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    for (std::size_t m = 0; m < k; ++m)
    {
      double a = std::atan2(y[d[m].second] - y[i], x[d[m].second] - x[i]);
      a = std::fmod(a + 2.0 * kPi, kPi);  // [0, pi)
      angles.push_back(a);
    }
  }
  const int bins = 180, half_window = 4;
  std::vector<double> hist(bins, 0.0);
  for (double a : angles)
    hist[std::min(bins - 1, static_cast<int>(a / kPi * bins))] += 1.0;
  int best = 0;
  double best_score = -1.0;
  for (int b = 0; b < bins; ++b)
  {
    double s = 0.0;
    for (int w = -half_window; w <= half_window; ++w)
      s += hist[(b + w + bins) % bins] * (half_window + 1 - std::abs(w));
    if (s > best_score)
    {
      best_score = s;
      best = b;
    }
  }
  const double mode = (best + 0.5) * kPi / bins;
  double sc = 0.0, ss = 0.0;
  for (double a : angles)
  {
    double diff = std::fabs(a - mode);
    diff = std::min(diff, kPi - diff);
    if (diff <= 10.0 * kPi / 180.0)
    {
      sc += std::cos(2.0 * a);
      ss += std::sin(2.0 * a);
    }
  }
  return wrapHalfPi(0.5 * std::atan2(ss, sc));
}
}  // namespace

void estimateRows(const std::vector<double>& x, const std::vector<double>& y, double row_tolerance,
                  double* direction, std::vector<int>* row_of)
{
  const std::size_t n = x.size();
  row_of->assign(n, 0);
  *direction = 0.0;
  if (n < 2)
    return;
  double a = neighbourDirection(x, y);
  std::vector<std::vector<std::size_t>> rows;
  std::vector<double> across(n);
  for (int iteration = 0; iteration < 3; ++iteration)
  {
    for (std::size_t i = 0; i < n; ++i)
      across[i] = -x[i] * std::sin(a) + y[i] * std::cos(a);
    rows = groupAcross(across, row_tolerance);
    // Pooled within-row scatter: its principal axis is the common row direction.
    double sxx = 0.0, sxy = 0.0, syy = 0.0;
    for (const auto& row : rows)
    {
      if (row.size() < 2)
        continue;
      double mx = 0.0, my = 0.0;
      for (std::size_t i : row)
      {
        mx += x[i];
        my += y[i];
      }
      mx /= row.size();
      my /= row.size();
      for (std::size_t i : row)
      {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
        syy += (y[i] - my) * (y[i] - my);
      }
    }
    if (sxx + syy <= 0.0)
      break;
    const double refined = wrapHalfPi(0.5 * std::atan2(2.0 * sxy, sxx - syy));
    const double change = std::fabs(wrapHalfPi(refined - a));
    a = refined;
    if (change < 1e-6)
      break;
  }
  for (std::size_t i = 0; i < n; ++i)
    across[i] = -x[i] * std::sin(a) + y[i] * std::cos(a);
  rows = groupAcross(across, row_tolerance);
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t i : rows[r])
      (*row_of)[i] = static_cast<int>(r);
  *direction = a;
}


namespace localisation
{
void orderByRows(const std::vector<MapTree>& trees, double row_tolerance, Localisation* out)
{
  std::vector<double> tx(trees.size()), ty(trees.size());
  for (std::size_t k = 0; k < trees.size(); ++k)
  {
    tx[k] = trees[k].x;
    ty[k] = trees[k].y;
  }
  std::vector<int> row_of;
  estimateRows(tx, ty, row_tolerance, &out->row_direction, &row_of);
  const double ca = std::cos(out->row_direction), sa = std::sin(out->row_direction);
  int n_rows = 0;
  for (int r : row_of)
    n_rows = std::max(n_rows, r + 1);
  std::vector<TreeRow> rows(n_rows);
  for (std::size_t k = 0; k < trees.size(); ++k)
    rows[row_of[k]].trees.push_back(k);
  std::vector<MapTree> ordered;
  for (int r = 0; r < n_rows; ++r)
  {
    TreeRow& row = rows[r];
    row.id = r;
    std::sort(row.trees.begin(), row.trees.end(), [&](std::size_t a, std::size_t b) {
      return tx[a] * ca + ty[a] * sa < tx[b] * ca + ty[b] * sa;
    });
    double across = 0.0;
    row.along_min = std::numeric_limits<double>::infinity();
    row.along_max = -row.along_min;
    std::vector<std::size_t> new_indices;
    for (std::size_t k : row.trees)
    {
      const double along = tx[k] * ca + ty[k] * sa;
      across += -tx[k] * sa + ty[k] * ca;
      row.along_min = std::min(row.along_min, along);
      row.along_max = std::max(row.along_max, along);
      MapTree t = trees[k];
      t.row = r;
      t.id = static_cast<std::uint32_t>(ordered.size());
      new_indices.push_back(ordered.size());
      ordered.push_back(t);
    }
    row.across = row.trees.empty() ? 0.0 : across / row.trees.size();
    row.trees = new_indices;
  }
  out->trees = ordered;
  out->rows = rows;
}

}  // namespace localisation
}  // namespace orchard_mapping
