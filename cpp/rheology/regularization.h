// Regularisations at vanishing shear (MODELS 2.7). Plugs make the apparent
// viscosity diverge (mu(I): eta ~ 1/|gd|; Eyring: eta ~ exp(1/theta)); two
// remedies, usable together:
//  * a minimum shear rate: |gd| -> sqrt(|gd|^2 + gd_min^2);
//  * a viscosity cap eta_max, either hard (min(eta, eta_max)) or smooth
//    (harmonic: 1/eta_c = 1/eta + 1/eta_max, differentiable everywhere).
#pragma once

#include "core/error.h"
#include "rheology/value.h"

#include <cmath>
#include <limits>

namespace granular::rheology
{

enum class CapForm
{
  hard,
  smooth
};

struct Regularization
{
  double gd_min = 0.0;                                      ///< minimum shear rate [1/s], >= 0
  double eta_max = std::numeric_limits<double>::infinity(); ///< cap [Pa s]
  CapForm cap_form = CapForm::hard;

  void validate() const
  {
    core::require(std::isfinite(gd_min) && gd_min >= 0.0, "gd_min", gd_min, "[0, inf) 1/s");
    core::require(eta_max > 0.0, "eta_max", eta_max, "(0, inf] Pa s");
  }

  bool has_cap() const { return std::isfinite(eta_max); }

  /// sqrt(gd^2 + gd_min^2) and its derivative with respect to gd (gd >= 0).
  Value1 effective_shear_rate(double gd) const
  {
    if (gd_min == 0.0)
      return {gd, 1.0};
    const double g = std::hypot(gd, gd_min);
    return {g, gd / g};
  }

  /// Cap applied to a viscosity given through its fluidity phi = 1/eta
  /// (phi >= 0; phi = 0 is an infinite raw viscosity). Returns the capped
  /// viscosity and d(eta_c)/d(phi). Working with the fluidity keeps plugs
  /// (phi -> 0) finite and differentiable.
  Value1 cap_fluidity(double phi) const
  {
    const double inv_max = has_cap() ? 1.0 / eta_max : 0.0;
    if (cap_form == CapForm::smooth)
    {
      const double s = phi + inv_max;
      return {1.0 / s, -1.0 / (s * s)};
    }
    if (phi <= inv_max)
      return {eta_max, 0.0};
    return {1.0 / phi, -1.0 / (phi * phi)};
  }

  /// Cap applied to a finite viscosity eta >= 0. Returns the capped
  /// viscosity and d(eta_c)/d(eta).
  Value1 cap_value(double eta) const
  {
    if (!has_cap())
      return {eta, 1.0};
    if (cap_form == CapForm::smooth)
    {
      const double s = eta_max / (eta + eta_max);
      return {eta * s, s * s};
    }
    if (eta >= eta_max)
      return {eta_max, 0.0};
    return {eta, 1.0};
  }

  /// Cap applied to a viscosity given through its logarithm (for laws such
  /// as Eyring's whose raw value overflows). Returns the capped viscosity and
  /// d(eta_c)/d(log eta). Needs a finite eta_max; log_max = log(eta_max),
  /// passed in so that callers in hot loops compute it once.
  Value1 cap_log(double log_eta, double log_max) const
  {
    const double x = log_eta - log_max;
    if (cap_form == CapForm::smooth)
    {
      // eta_c = eta_max * sigmoid(x), evaluated without overflow.
      const double s = x >= 0.0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x));
      return {eta_max * s, eta_max * s * (1.0 - s)};
    }
    if (x >= 0.0)
      return {eta_max, 0.0};
    const double e = std::exp(log_eta);
    return {e, e};
  }
};

} // namespace granular::rheology
