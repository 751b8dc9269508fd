// Private to the localisation sources: the range checks and messages of the Config validate()s.
#pragma once

#include <cmath>
#include <sstream>
#include <string>

namespace orchard_mapping
{
namespace localisation
{
inline std::string rangeError(const char* name, double value, const char* range)
{
  std::ostringstream s;
  s << name << " = " << value << " is outside " << range;
  return s.str();
}
inline bool inOpenClosed(double v, double lo, double hi) { return std::isfinite(v) && v > lo && v <= hi; }
inline bool inClosed(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
inline bool inOpen(double v, double lo, double hi) { return std::isfinite(v) && v > lo && v < hi; }

}  // namespace localisation
}  // namespace orchard_mapping
