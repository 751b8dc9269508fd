#include "select.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace orchard_pcp {
namespace stages {
namespace fast {
namespace {

// The largest of d[0..n) (n >= 1).
float maxOf(const float* d, int n) {
  float best = d[0];
  for (int j = 1; j < n; ++j) best = std::max(best, d[j]);
  return best;
}

// The first index of a value present in d[0..n).
int firstIndexOf(const float* d, int n, float value) {
  for (int j = 0; j < n; ++j)
    if (d[j] == value) return j;
  return 0;
}

// The want-th smallest of buf[0..m) by nth_element (the fallback when thresholds do not help).
float nthSmallest(std::vector<float>& buf, int m, int want, float& guess) {
  std::nth_element(buf.begin(), buf.begin() + (want - 1), buf.begin() + m);
  guess = buf[want - 1];
  return buf[want - 1];
}

// A threshold t with want <= count(<= t) <= want + 3, searched from `guess`; false (hi: the
// smallest t seen with count >= want, or infinity) when a few steps do not find one.
bool searchThreshold(const Kernels& kern, const float* d, int n, int want, float guess, float& t, float& hi) {
  t = guess > 0.0f ? guess : 0.0f;
  int c = t > 0.0f ? kern.count_below(d, n, t) : 0;
  float lo = 0.0f;  // count(lo) < want <= count(hi)
  hi = std::numeric_limits<float>::infinity();
  const int slack = 3;
  for (int iter = 0; iter < 12 && t > 0.0f; ++iter) {
    if (c >= want) {
      hi = t;
      if (c <= want + slack) return true;
    } else {
      lo = t;
    }
    // Points lie on surfaces: count ~ t (squared radius); bisect once bracketed.
    float next = t * static_cast<float>(want + 1) / static_cast<float>(std::max(c, 1));
    if (std::isfinite(hi) && (next <= lo || next >= hi)) next = 0.5f * (lo + hi);
    if (!(next > 0.0f) || next == t) break;
    t = next;
    c = kern.count_below(d, n, t);
  }
  return false;
}

}  // namespace

float selectSmallestIn(const Kernels& kern, const float* d, int n, int want, float& guess, std::vector<float>& buf) {
  buf.resize(static_cast<std::size_t>(n) + 8);
  float t, hi;
  if (!searchThreshold(kern, d, n, want, guess, t, hi)) {
    if (!std::isfinite(hi)) {
      std::copy(d, d + n, buf.begin());
      return nthSmallest(buf, n, want, guess);
    }
    t = hi;
  }
  int m = kern.compact_below(d, n, t, buf.data());
  if (m - want > 8) return nthSmallest(buf, m, want, guess);
  while (m > want) {  // drop the largest (its first occurrence), a few times
    const int arg = firstIndexOf(buf.data(), m, maxOf(buf.data(), m));
    buf[arg] = buf[--m];
  }
  const float kth = maxOf(buf.data(), want);
  guess = kth;
  return kth;
}

float selectSmallest(const Kernels& kern, const float* d, int n, int want, float& guess, std::vector<float>& buf,
                     std::vector<float>& pre) {
  if (guess > 0.0f && n > 3 * want) {
    float t = guess * 1.6f;
    pre.resize(static_cast<std::size_t>(n) + 8);
    for (int tries = 0; tries < 3; ++tries, t *= 2.0f) {
      const int m = kern.compact_below(d, n, t, pre.data());
      if (m >= want) return selectSmallestIn(kern, pre.data(), m, want, guess, buf);
    }
  }
  return selectSmallestIn(kern, d, n, want, guess, buf);
}

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
