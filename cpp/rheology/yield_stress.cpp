#include "rheology/yield_stress.h"

#include "core/error.h"

#include <cmath>

namespace granular::rheology
{
using core::fmt;
using core::require;

namespace
{
void require_T(double T) { require(T > 0.0 && std::isfinite(T), "T", T, "(0, inf) m^2/s^2"); }
} // namespace

PowerLawTemperatureFunction::PowerLawTemperatureFunction(double prefactor, double exponent, double T_ref)
    : prefactor_(prefactor), exponent_(exponent), T_ref_(T_ref)
{
  require(std::isfinite(prefactor) && prefactor > 0.0, "prefactor", prefactor, "(0, inf)");
  require(std::isfinite(exponent) && exponent > 0.0, "exponent", exponent, "(0, inf)");
  require(std::isfinite(T_ref) && T_ref > 0.0, "T_ref", T_ref, "(0, inf) m^2/s^2");
}

double PowerLawTemperatureFunction::value(double T) const
{
  require_T(T);
  return prefactor_ * std::pow(T / T_ref_, -exponent_);
}

double PowerLawTemperatureFunction::derivative(double T) const { return -exponent_ * value(T) / T; }

BagnoldTemperatureFunction::BagnoldTemperatureFunction(double T_ref, double exponent)
    : T_ref_(T_ref), exponent_(exponent)
{
  require(std::isfinite(T_ref) && T_ref > 0.0, "T_ref", T_ref, "(0, inf) m^2/s^2");
  require(std::isfinite(exponent) && exponent > 0.0, "exponent", exponent, "(0, inf)");
}

double BagnoldTemperatureFunction::value(double T) const
{
  require_T(T);
  return 1.0 + std::pow(T_ref_ / T, exponent_);
}

double BagnoldTemperatureFunction::derivative(double T) const
{
  require_T(T);
  return -exponent_ * std::pow(T_ref_ / T, exponent_) / T;
}

YieldStressModel::YieldStressModel(double mu_y, double mu, double rho, double d, double eta_0, double k_0,
                                   std::shared_ptr<const TemperatureFunction> f, Regularization reg)
    : mu_y_(mu_y), mu_(mu), rho_(rho), d_(d), eta_0_(eta_0), k_0_(k_0), f_(std::move(f)), reg_(reg)
{
  if (!f_)
    throw core::InvalidArgument("YieldStressModel: f must not be None");
  require(std::isfinite(mu_y) && mu_y > 0.0, "mu_y", mu_y, "(0, inf)");
  require(std::isfinite(mu) && mu > mu_y, "mu", mu,
          [&] { return std::string("(mu_y, inf) = (" + fmt(mu_y) + ", inf)"); });
  require(std::isfinite(rho) && rho > 0.0, "rho", rho, "(0, inf) kg/m^3");
  require(std::isfinite(d) && d > 0.0, "d", d, "(0, inf) m");
  require(std::isfinite(eta_0) && eta_0 > 0.0, "eta_0", eta_0, "(0, inf)");
  require(std::isfinite(k_0) && k_0 > 0.0, "k_0", k_0, "(0, inf)");
  reg_.validate();
}

void YieldStressModel::require_state(double p, double gd, double T) const
{
  require(std::isfinite(p) && p >= 0.0, "p", p, "[0, inf) Pa");
  require(std::isfinite(gd) && gd >= 0.0, "shear_rate", gd, "[0, inf) 1/s");
  require_T(T);
}

Value3 YieldStressModel::shear_stress(double p, double gd, double T) const
{
  require_state(p, gd, T);
  const double B = rho_ * d_ * d_ * eta_0_;
  const double fv = f_->value(T);
  return {mu_y_ * p + B * fv * gd * gd, mu_y_, 2.0 * B * fv * gd, B * f_->derivative(T) * gd * gd};
}

Value3 YieldStressModel::viscosity(double p, double gd, double T) const
{
  require_state(p, gd, T);
  const Value1 g = reg_.effective_shear_rate(gd);
  const double A = mu_y_ * p;
  const double B = rho_ * d_ * d_ * eta_0_ * f_->value(T);
  const double dB_dT = rho_ * d_ * d_ * eta_0_ * f_->derivative(T);
  if (g.value == 0.0)
  {
    if (A > 0.0 && !reg_.has_cap())
      throw core::InvalidArgument("shear_rate = 0 without regularisation: the yield-stress viscosity "
                                  "is infinite; set gd_min > 0 or a finite eta_max");
    if (A > 0.0)
      return {reg_.eta_max, 0.0, 0.0, 0.0};
  }
  if (A == 0.0)
  {
    // No yield term: eta = B g, finite.
    const Value1 c = reg_.cap_value(B * g.value);
    return {c.value, 0.0, c.derivative * B * g.derivative, c.derivative * dB_dT * g.value};
  }
  // Fluidity phi = g / (A + B g^2), finite in plugs.
  const double den = A + B * g.value * g.value;
  const double phi = g.value / den;
  const double dphi_dg = (A - B * g.value * g.value) / (den * den);
  const double dphi_dA = -g.value / (den * den);
  const double dphi_dB = -g.value * g.value * g.value / (den * den);
  const Value1 c = reg_.cap_fluidity(phi);
  return {c.value, c.derivative * dphi_dA * mu_y_, c.derivative * dphi_dg * g.derivative,
          c.derivative * dphi_dB * dB_dT};
}

Value1 YieldStressModel::conductivity(double gd) const
{
  require(std::isfinite(gd) && gd >= 0.0, "shear_rate", gd, "[0, inf) 1/s");
  const Value1 g = reg_.effective_shear_rate(gd);
  const double s = k_0_ * rho_ * d_ * d_;
  return {s * g.value, s * g.derivative};
}

Value3 YieldStressModel::energy_source(double p, double gd, double T) const
{
  const Value3 eta = viscosity(p, gd, T);
  return {eta.value * gd * gd - mu_ * p * gd, eta.d_a * gd * gd - mu_ * gd,
          eta.d_b * gd * gd + 2.0 * eta.value * gd - mu_ * p, eta.d_c * gd * gd};
}

double YieldStressModel::shear_rate(double tau, double p, double T) const
{
  require_state(p, 0.0, T);
  require(std::isfinite(tau) && tau >= 0.0, "tau", tau, "[0, inf) Pa");
  const double excess = tau - mu_y_ * p;
  if (excess <= 0.0)
    return 0.0;
  return std::sqrt(excess / (rho_ * d_ * d_ * eta_0_ * f_->value(T)));
}

} // namespace granular::rheology
