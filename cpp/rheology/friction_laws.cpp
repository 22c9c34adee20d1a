#include "rheology/friction_laws.h"

#include "core/error.h"
#include "rheology/well_posedness.h"

#include <cmath>

namespace granular::rheology
{
using core::fmt;
using core::require;

MuI::MuI(double mu_s, double mu_2, double I_0, double mu_inf)
    : mu_s_(mu_s), mu_2_(mu_2), I_0_(I_0), mu_inf_(mu_inf)
{
  require(std::isfinite(mu_s) && mu_s > 0.0, "mu_s", mu_s, "(0, inf)");
  require(std::isfinite(mu_2) && mu_2 > mu_s, "mu_2", mu_2,
          [&] { return std::string("(mu_s, inf) = (" + fmt(mu_s) + ", inf)"); });
  require(std::isfinite(I_0) && I_0 > 0.0, "I_0", I_0, "(0, inf)");
  require(std::isfinite(mu_inf) && mu_inf >= 0.0, "mu_inf", mu_inf, "[0, inf)");
}

double MuI::inertial_number(double m) const
{
  require(!std::isnan(m), "mu_star", m, "[0, mu_sup)");
  if (m <= mu_s_)
    return 0.0;
  // Positive root of mu_inf I^2 + (mu_2 - m) I + (mu_s - m) I_0 = 0, in the
  // form that stays accurate whichever sign b = mu_2 - m has.
  const double b = mu_2_ - m;
  const double c = 4.0 * mu_inf_ * (m - mu_s_) * I_0_;
  if (b > 0.0)
    return 2.0 * (m - mu_s_) * I_0_ / (b + std::sqrt(b * b + c));
  require(mu_inf_ > 0.0, "mu_star", m,
          [&] { return "[0, mu_2) = [0, " + fmt(mu_2_) + "): mu(I) never reaches it"; });
  return (std::sqrt(b * b + c) - b) / (2.0 * mu_inf_);
}

LinearMuI::LinearMuI(double mu_0, double b_mu) : mu_0_(mu_0), b_mu_(b_mu)
{
  require(std::isfinite(mu_0) && mu_0 > 0.0, "mu_0", mu_0, "(0, inf)");
  require(std::isfinite(b_mu) && b_mu > 0.0, "b_mu", b_mu, "(0, inf)");
}

double LinearMuI::inertial_number(double m) const
{
  require(!std::isnan(m), "mu_star", m, "[0, inf)");
  return m <= mu_0_ ? 0.0 : (m - mu_0_) / b_mu_;
}

namespace
{
// Lower end of the well-posed window of the extended law: the first I at
// which the criterion turns negative.
double lower_well_posed_threshold(const MuI& law)
{
  auto intervals = well_posed_intervals(law);
  if (intervals.empty())
    throw core::InvalidArgument("PartiallyRegularizedMuI: mu(I) with mu_s = " + fmt(law.mu_s()) +
                                ", mu_2 = " + fmt(law.mu_2()) + ", I_0 = " + fmt(law.I_0()) +
                                ", mu_inf = " + fmt(law.mu_inf()) +
                                " is ill posed for every I, so there is no threshold to "
                                "regularise below (increase mu_2 - mu_s)");
  return intervals.front().first;
}
} // namespace

PartiallyRegularizedMuI::PartiallyRegularizedMuI(double mu_s, double mu_2, double I_0, double mu_inf,
                                                 double alpha)
    : base_(mu_s, mu_2, I_0, mu_inf), alpha_(alpha)
{
  require(std::isfinite(alpha) && alpha > 0.0, "alpha", alpha, "(0, inf)");
  I_1_ = lower_well_posed_threshold(base_);
  const double m1 = base_.mu(I_1_);
  log_A_ = std::log(I_1_) + alpha_ / (m1 * m1);
}

double PartiallyRegularizedMuI::mu(double I) const
{
  if (I >= I_1_)
    return base_.mu(I);
  if (I <= 0.0)
    return 0.0;
  return std::sqrt(alpha_ / (log_A_ - std::log(I)));
}

double PartiallyRegularizedMuI::dmu_dI(double I) const
{
  if (I >= I_1_)
    return base_.dmu_dI(I);
  if (I <= 0.0)
    return std::numeric_limits<double>::infinity();
  const double L = log_A_ - std::log(I);
  return std::sqrt(alpha_ / L) / (2.0 * I * L);
}

double PartiallyRegularizedMuI::inertial_number(double m) const
{
  require(!std::isnan(m), "mu_star", m, "[0, mu_sup)");
  if (m <= 0.0)
    return 0.0;
  if (m >= base_.mu(I_1_))
    return base_.inertial_number(m);
  return std::exp(log_A_ - alpha_ / (m * m));
}

} // namespace granular::rheology
