#include "rheology/inertial_rheology.h"

#include "core/error.h"

#include <cmath>

namespace granular::rheology
{
using core::require;

namespace
{
void require_state(double p, double gd)
{
  require(std::isfinite(p) && p > 0.0, "p", p, "(0, inf) Pa");
  require(std::isfinite(gd) && gd >= 0.0, "shear_rate", gd, "[0, inf) 1/s");
}
} // namespace

InertialRheology::InertialRheology(std::shared_ptr<const FrictionLaw> law, double d, double rho_p,
                                   Regularization reg)
    : law_(std::move(law)), d_(d), rho_p_(rho_p), reg_(reg)
{
  if (!law_)
    throw core::InvalidArgument("InertialRheology: law must not be None");
  require(std::isfinite(d) && d > 0.0, "d", d, "(0, inf) m");
  require(std::isfinite(rho_p) && rho_p > 0.0, "rho_p", rho_p, "(0, inf) kg/m^3");
  reg_.validate();
}

double InertialRheology::inertial_number(double p, double gd) const
{
  require_state(p, gd);
  return gd * d_ * std::sqrt(rho_p_ / p);
}

Value2 InertialRheology::viscosity(double p, double gd) const
{
  require_state(p, gd);
  const Value1 g = reg_.effective_shear_rate(gd);
  if (g.value == 0.0)
  {
    if (!reg_.has_cap())
      throw core::InvalidArgument("shear_rate = 0 without regularisation: the mu(I) viscosity is "
                                  "infinite; set gd_min > 0 or a finite eta_max");
    return {reg_.eta_max, 0.0, 0.0};
  }
  // Work with the fluidity phi = g/(mu p), finite in plugs.
  const double I = g.value * d_ * std::sqrt(rho_p_ / p);
  const double m = law_->mu(I);
  const double nu = I * law_->dmu_dI(I) / m;
  const double phi = g.value / (m * p);
  const double dphi_dg = (1.0 - nu) / (m * p);
  const double dphi_dp = -(phi / p) * (1.0 - 0.5 * nu);
  const Value1 eta = reg_.cap_fluidity(phi);
  return {eta.value, eta.derivative * dphi_dp, eta.derivative * dphi_dg * g.derivative};
}

Value2 InertialRheology::shear_stress(double p, double gd) const
{
  const Value2 eta = viscosity(p, gd);
  return {eta.value * gd, eta.d_a * gd, eta.d_b * gd + eta.value};
}

double InertialRheology::shear_rate(double tau, double p) const
{
  require(std::isfinite(p) && p > 0.0, "p", p, "(0, inf) Pa");
  require(std::isfinite(tau) && tau >= 0.0, "tau", tau, "[0, inf) Pa");
  return law_->inertial_number(tau / p) * std::sqrt(p / rho_p_) / d_;
}

} // namespace granular::rheology
