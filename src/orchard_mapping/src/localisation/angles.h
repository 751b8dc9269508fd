// Private to the localisation sources: pi and the wrap of a line direction.
#pragma once

namespace orchard_mapping
{
namespace localisation
{
constexpr double kPi = 3.14159265358979323846;

// A direction of a line (mod pi) to (-pi/2, pi/2].
inline double wrapHalfPi(double a)
{
  while (a > kPi / 2.0)
    a -= kPi;
  while (a <= -kPi / 2.0)
    a += kPi;
  return a;
}

}  // namespace localisation
}  // namespace orchard_mapping
