#include "rheology/temperature_model.h"

#include "core/error.h"

#include <cmath>

namespace granular::rheology
{
using core::fmt;
using core::require;

namespace
{
// `range` is the full text, e.g. "(0, inf) m": no string is built per call.
void require_positive(double v, const char* name, const char* range)
{
  require(std::isfinite(v) && v > 0.0, name, v, range);
}
} // namespace

EyringTemperatureModel::EyringTemperatureModel(double rho, double d, double eta_0, double k_0,
                                               double theta_star, double mu, Regularization reg)
    : rho_(rho), d_(d), eta_0_(eta_0), k_0_(k_0), theta_star_(theta_star), mu_(mu), reg_(reg)
{
  require_positive(rho, "rho", "(0, inf) kg/m^3");
  require_positive(d, "d", "(0, inf) m");
  require_positive(eta_0, "eta_0", "(0, inf) 1/s");
  require_positive(k_0, "k_0", "(0, inf) 1/s");
  require_positive(theta_star, "theta_star", "(0, inf) m^2/s^2");
  require(std::isfinite(mu) && mu >= 0.0, "mu", mu, "[0, inf)");
  reg_.validate();
  const double eta_hot = rho * d * d * eta_0;
  log_d2_eta_0_ = std::log(d * d * eta_0);
  log_rho_ = std::log(rho);
  log_eta_max_ = std::log(reg_.eta_max);
  eta_hot_ = eta_hot;
  theta_cap_ = theta_star / (log_eta_max_ - log_rho_ - log_d2_eta_0_);
  require(std::isfinite(reg_.eta_max) && reg_.eta_max > eta_hot, "eta_max", reg_.eta_max, [&] {
    return std::string("(rho d^2 eta_0, inf) = (" + fmt(eta_hot) +
                       ", inf) Pa s: the Eyring viscosity is always capped");
  });
}

Value2 EyringTemperatureModel::viscosity(double theta, double rho) const
{
  require(theta > 0.0 && !std::isnan(theta), "theta", theta, "(0, inf) m^2/s^2");
  require_positive(rho, "rho", "(0, inf) kg/m^3");
  if (rho == rho_ && reg_.cap_form == CapForm::hard)
  {
    // Fast path of the common case: one exponential, no logarithm.
    if (theta <= theta_cap_)
      return {reg_.eta_max, 0.0, 0.0};
    const double e = eta_hot_ * std::exp(theta_star_ / theta);
    if (e >= reg_.eta_max)
      return {reg_.eta_max, 0.0, 0.0};
    return {e, -e * (theta_star_ / theta) / theta, e / rho};
  }
  const double log_r = rho == rho_ ? log_rho_ : std::log(rho);
  const double log_eta = log_r + log_d2_eta_0_ + theta_star_ / theta;
  const Value1 c = reg_.cap_log(log_eta, log_eta_max_);
  // On the cap's plateau the derivative is exactly zero; skipping the
  // product avoids 0 * inf as theta -> 0.
  if (c.derivative == 0.0)
    return {c.value, 0.0, 0.0};
  return {c.value, -c.derivative * (theta_star_ / theta) / theta, c.derivative / rho};
}

Value1 EyringTemperatureModel::conductivity(double rho) const
{
  require_positive(rho, "rho", "(0, inf) kg/m^3");
  return {rho * d_ * d_ * k_0_, d_ * d_ * k_0_};
}

Value3 EyringTemperatureModel::energy_source(double gd, double p, double theta, double rho) const
{
  require(std::isfinite(gd) && gd >= 0.0, "shear_rate", gd, "[0, inf) 1/s");
  require(std::isfinite(p) && p >= 0.0, "p", p, "[0, inf) Pa");
  const Value2 eta = viscosity(theta, rho);
  return {eta.value * gd * gd - mu_ * p * gd, 2.0 * eta.value * gd - mu_ * p, -mu_ * gd, eta.d_a * gd * gd};
}

double EyringTemperatureModel::temperature(double eta, double rho) const
{
  require_positive(rho, "rho", "(0, inf) kg/m^3");
  const double log_hot = std::log(rho) + log_d2_eta_0_;
  const double lo = reg_.cap_log(log_hot, log_eta_max_).value;
  const double hi = reg_.eta_max;
  require(eta > lo && eta < hi, "eta", eta,
          [&] { return std::string("(" + fmt(lo) + ", " + fmt(hi) + ") Pa s (hot limit, cap)"); });
  double log_raw = std::log(eta);
  if (reg_.cap_form == CapForm::smooth)
  {
    const double s = eta / hi; // sigmoid(log_raw - log(eta_max))
    log_raw = std::log(hi) + std::log(s / (1.0 - s));
  }
  const double x = log_raw - log_hot;
  require(x > 0.0, "eta", eta, "above the hot limit rho d^2 eta_0");
  return theta_star_ / x;
}

} // namespace granular::rheology
