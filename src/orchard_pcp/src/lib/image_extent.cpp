#include "orchard_pcp/image_extent.h"

#include <algorithm>
#include <cmath>

namespace orchard_pcp
{
namespace
{
// Least-squares line s = a i + b through (i, s) sums; false when degenerate.
struct LineFit
{
  double n = 0, si = 0, ss = 0, sii = 0, sis = 0;
  void add(double i, double s)
  {
    n += 1;
    si += i;
    ss += s;
    sii += i * i;
    sis += i * s;
  }
  bool solve(double* a, double* b) const
  {
    const double det = n * sii - si * si;
    if (n < 100 || !(std::fabs(det) > 0.0)) return false;
    *a = (n * sis - si * ss) / det;
    *b = (ss - *a * si) / n;
    return std::isfinite(*a) && std::isfinite(*b) && *a > 0.0;
  }
};

// tan of the narrower half-angle to the image edges at pixel edges -0.5 and size - 0.5.
double narrowerSide(double a, double b, int size)
{
  const double low = a * -0.5 + b, high = a * (size - 0.5) + b;
  return std::min(-low, high);
}
}  // namespace

ImageExtent imageExtent(const Cloud& organized)
{
  ImageExtent out;
  const int w = static_cast<int>(organized.width), h = static_cast<int>(organized.height);
  if (h <= 1 || w <= 1 || organized.size() != static_cast<std::size_t>(w) * h) return out;
  // Every 4th pixel each way: the rays are exact, a sample fixes the line.
  const int stride = 4;
  LineFit cols, rows;
  for (int r = 0; r < h; r += stride)
    for (int c = 0; c < w; c += stride)
    {
      const Point& p = organized.points[static_cast<std::size_t>(r) * w + c];
      if (!(p.z > 0.0f) || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      cols.add(c, p.x / p.z);
      rows.add(r, p.y / p.z);
    }
  double ax, bx, ay, by;
  if (!cols.solve(&ax, &bx) || !rows.solve(&ay, &by)) return out;
  out.tan_x = narrowerSide(ax, bx, w);
  out.tan_y = narrowerSide(ay, by, h);
  out.known = out.tan_x > 0.0 && out.tan_y > 0.0;
  return out;
}

RoiConfig fitRoiToImage(const RoiConfig& roi, const ImageExtent& image, double tolerance_deg)
{
  RoiConfig out = roi;
  if (!image.known || roi.shape != RoiShape::kFrustum) return out;
  const double x_deg = std::atan(image.tan_x) * 180.0 / M_PI, y_deg = std::atan(image.tan_y) * 180.0 / M_PI;
  if (x_deg < roi.half_angle_x_deg - tolerance_deg) out.half_angle_x_deg = x_deg;
  if (y_deg < roi.half_angle_y_deg - tolerance_deg) out.half_angle_y_deg = y_deg;
  return out;
}

}  // namespace orchard_pcp
