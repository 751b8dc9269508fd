// The angular extent of the image an organized cloud came from, read off its own points: every
// pixel of a (rectified) depth image lies on the ray x / z = (col - cx) / fx, y / z = (row - cy) / fy,
// so a line fitted to x / z over the columns (y / z over the rows) gives the ray through each image
// edge. Why: the ROI's frustum is set for the depth stream (+-29 deg); an image that sees less (the
// depth aligned to the colour camera's 42 deg) cuts trees inside the frustum, and only an ROI no
// wider than the image makes such a tree partial.
#pragma once

#include "orchard_pcp/config.h"
#include "orchard_pcp/pipeline.h"

namespace orchard_pcp
{
struct ImageExtent
{
  bool known = false;
  double tan_x = 0.0;  // tan of the half-angle the image spans left and right (the narrower side)
  double tan_y = 0.0;  // the same above and below
};

// The extent of an organized cloud (height > 1) with enough valid points on a pinhole's rays;
// known = false otherwise (an unorganized cloud, too few points, rays not on a line).
ImageExtent imageExtent(const Cloud& organized);

// `roi` with its frustum's half-angles narrowed to an image narrower than it by more than
// `tolerance_deg` (an image as wide as the ROI leaves it as configured); a box ROI is unchanged.
RoiConfig fitRoiToImage(const RoiConfig& roi, const ImageExtent& image, double tolerance_deg = 0.25);

}  // namespace orchard_pcp
