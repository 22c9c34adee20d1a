// Linear dilatancy (MODELS 2.3): the solid fraction falls linearly with the
// inertial number, phi(I) = phi_max - slope I, down to the loosest packing
// phi_min where it stays (the law holds for small I only). With the default
// slope phi_max - phi_min, phi_min is reached at I = 1 (thesis T Table 2.1);
// the porosity form eps = eps_min + a I (T5.15) is slope = a,
// phi_max = 1 - eps_min.
#pragma once

#include "core/error.h"
#include "rheology/value.h"

#include <cmath>

namespace granular::rheology
{

class LinearDilatancy
{
public:
  LinearDilatancy(double phi_max, double phi_min, double slope)
      : phi_max_(phi_max), phi_min_(phi_min), slope_(slope)
  {
    core::require(phi_max > 0.0 && phi_max <= 1.0, "phi_max", phi_max, "(0, 1]");
    core::require(phi_min >= 0.0 && phi_min < phi_max, "phi_min", phi_min,
                  [&] { return "[0, phi_max) = [0, " + core::fmt(phi_max) + ")"; });
    core::require(std::isfinite(slope) && slope > 0.0, "slope", slope, "(0, inf)");
  }

  /// The inertial number at which phi_min is reached.
  double I_saturation() const { return (phi_max_ - phi_min_) / slope_; }

  /// phi(I) and dphi/dI for I >= 0 (constant phi_min beyond saturation).
  Value1 solid_fraction(double I) const
  {
    core::require(I >= 0.0 && !std::isnan(I), "I", I, "[0, inf)");
    if (I >= I_saturation())
      return {phi_min_, 0.0};
    return {phi_max_ - slope_ * I, -slope_};
  }

  /// The inverse I(phi) for phi in [phi_min, phi_max].
  double inertial_number(double phi) const
  {
    core::require(phi >= phi_min_ && phi <= phi_max_, "phi", phi, [&] {
      return std::string("[phi_min, phi_max] = [" + core::fmt(phi_min_) + ", " + core::fmt(phi_max_) + "]");
    });
    return (phi_max_ - phi) / slope_;
  }

  double phi_max() const { return phi_max_; }
  double phi_min() const { return phi_min_; }
  double slope() const { return slope_; }

private:
  double phi_max_, phi_min_, slope_;
};

} // namespace granular::rheology
