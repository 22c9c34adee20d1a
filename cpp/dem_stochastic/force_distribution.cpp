#include "dem_stochastic/force_distribution.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace granular::dem
{
using core::require;

// -- AnalyticDistribution ----------------------------------------------------

void AnalyticDistribution::build_table()
{
  mean_ = raw_mean_value();
  // Upper end: where the tail probability falls below 1e-15.
  double hi = 1.0;
  while (1.0 - raw_cdf(hi) > 1e-15 && hi < 1e6)
    hi *= 1.5;
  const int n = 4096;
  x_.resize(n + 1);
  u_.resize(n + 1);
  for (int k = 0; k <= n; ++k)
  {
    x_[k] = hi * k / n;
    u_[k] = raw_cdf(x_[k]);
  }
  // Fast quantile table in w = -ln(1 - u).
  const int m = 32768;
  const double w_max = 30.0;
  dw_ = w_max / m;
  qx_.resize(m + 1);
  qdx_.resize(m + 1);
  for (int k = 0; k <= m; ++k)
  {
    const double w = k * dw_;
    const double x = k == 0 ? 0.0 : quantile_exact(-std::expm1(-w)) * mean_;
    qx_[k] = x;
    qdx_[k] = std::exp(-w) / raw_pdf(x); // dx/dw = (1 - u) / p(x)
  }
}

double AnalyticDistribution::pdf(double f) const { return f < 0.0 ? 0.0 : mean_ * raw_pdf(mean_ * f); }

double AnalyticDistribution::cdf(double f) const
{
  return f <= 0.0 ? 0.0 : std::min(1.0, raw_cdf(mean_ * f));
}

double AnalyticDistribution::quantile(double u) const
{
  require(u > 0.0 && u < 1.0, "u", u, "(0, 1)");
  const double w = -std::log1p(-u);
  const double pos = w / dw_;
  const std::size_t k = static_cast<std::size_t>(pos);
  if (k + 1 >= qx_.size())
    return quantile_exact(u);
  // Cubic Hermite on [w_k, w_k+1].
  const double t = pos - static_cast<double>(k);
  const double t2 = t * t, t3 = t2 * t;
  const double x = (2 * t3 - 3 * t2 + 1) * qx_[k] + (t3 - 2 * t2 + t) * dw_ * qdx_[k] +
                   (-2 * t3 + 3 * t2) * qx_[k + 1] + (t3 - t2) * dw_ * qdx_[k + 1];
  return x / mean_;
}

double AnalyticDistribution::quantile_exact(double u) const
{
  require(u > 0.0 && u < 1.0, "u", u, "(0, 1)");
  if (u >= u_.back())
    return x_.back() / mean_;
  // Bracket from the table, then Newton kept inside the bracket.
  const auto it = std::upper_bound(u_.begin(), u_.end(), u);
  const std::size_t k = static_cast<std::size_t>(it - u_.begin());
  double a = x_[k - 1], b = x_[k];
  double x = a + (b - a) * (u - u_[k - 1]) / (u_[k] - u_[k - 1]);
  for (int it_n = 0; it_n < 50; ++it_n)
  {
    const double g = raw_cdf(x) - u;
    if (g > 0.0)
      b = x;
    else
      a = x;
    const double d = raw_pdf(x);
    double next = d > 0.0 ? x - g / d : 0.5 * (a + b);
    if (!(next > a && next < b))
      next = 0.5 * (a + b);
    // Relative tolerance: the inverse must be accurate for tiny forces too.
    if (std::abs(next - x) <= 1e-15 * next || b - a <= 1e-15 * b)
    {
      x = next;
      break;
    }
    x = next;
  }
  return x / mean_;
}

// -- Mueth, Jaeger & Nagel ---------------------------------------------------

MuethDistribution::MuethDistribution(double a, double b, double beta) : a_(a), b_(b), beta_(beta)
{
  require(std::isfinite(a) && a > 0.0, "a", a, "(0, inf)");
  require(b >= 0.0 && b < 1.0, "b", b, "[0, 1) (the density must stay positive)");
  require(beta > 0.0 && beta <= 20.0, "beta", beta, "(0, 20]");
  z_ = 1.0 / beta_ - b_ * gauss_part(INFINITY);
  build_table();
}

double MuethDistribution::gauss_part(double x) const
{
  if (x < 0.25)
  {
    // Small x: the erfc difference below cancels; 10-point Gauss-Legendre
    // is exact to round-off for this smooth integrand on a short interval.
    static const double node[5] = {0.1488743389816312, 0.4333953941292472, 0.6794095682990244,
                                   0.8650633666889845, 0.9739065285171717};
    static const double weight[5] = {0.2955242247147529, 0.2692667193099963, 0.2190863625159820,
                                     0.1494513491505806, 0.0666713443086881};
    double sum = 0.0;
    for (int i = 0; i < 5; ++i)
      for (double sign : {-1.0, 1.0})
      {
        const double s = 0.5 * x * (1.0 + sign * node[i]);
        sum += weight[i] * std::exp(-s * s - beta_ * s);
      }
    return 0.5 * x * sum;
  }
  // int_0^x exp(-s^2 - beta s) ds = exp(beta^2/4) sqrt(pi)/2
  //   [erfc(beta/2) - erfc(x + beta/2)]
  const double h = 0.5 * beta_;
  const double tail = std::isinf(x) ? 0.0 : std::erfc(x + h);
  return std::exp(h * h) * 0.5 * std::sqrt(M_PI) * (std::erfc(h) - tail);
}

double MuethDistribution::raw_pdf(double x) const
{
  return x < 0.0 ? 0.0 : (1.0 - b_ * std::exp(-x * x)) * std::exp(-beta_ * x) / z_;
}

double MuethDistribution::raw_cdf(double x) const
{
  if (x <= 0.0)
    return 0.0;
  return (-std::expm1(-beta_ * x) / beta_ - b_ * gauss_part(x)) / z_;
}

double MuethDistribution::raw_mean_value() const
{
  // int_0^inf s exp(-s^2 - beta s) ds = 1/2 - (beta/2) int_0^inf exp(..)
  const double j = 0.5 - 0.5 * beta_ * gauss_part(INFINITY);
  return (1.0 / (beta_ * beta_) - b_ * j) / z_;
}

// -- half-Gaussian -----------------------------------------------------------

HalfGaussianDistribution::HalfGaussianDistribution() { build_table(); }

double HalfGaussianDistribution::raw_pdf(double x) const
{
  return x < 0.0 ? 0.0 : std::sqrt(2.0 / M_PI) * std::exp(-0.5 * x * x);
}

double HalfGaussianDistribution::raw_cdf(double x) const
{
  return x <= 0.0 ? 0.0 : std::erf(x / std::sqrt(2.0));
}

double HalfGaussianDistribution::raw_mean_value() const { return std::sqrt(2.0 / M_PI); }

// -- exponential -------------------------------------------------------------

double ExponentialDistribution::pdf(double f) const { return f < 0.0 ? 0.0 : std::exp(-f); }

double ExponentialDistribution::cdf(double f) const { return f <= 0.0 ? 0.0 : -std::expm1(-f); }

double ExponentialDistribution::quantile(double u) const
{
  require(u > 0.0 && u < 1.0, "u", u, "(0, 1)");
  return -std::log1p(-u);
}

// -- tabulated density ---------------------------------------------------------

TabulatedDistribution::TabulatedDistribution(std::vector<double> x, std::vector<double> p)
    : x_(std::move(x)), p_(std::move(p))
{
  if (x_.size() != p_.size() || x_.size() < 2)
    throw core::InvalidArgument("tabulated distribution: x and pdf must have the same length >= 2");
  for (std::size_t i = 0; i < x_.size(); ++i)
  {
    require(std::isfinite(x_[i]) && x_[i] >= 0.0, "x", x_[i], "[0, inf): forces are non-negative");
    require(std::isfinite(p_[i]) && p_[i] >= 0.0, "pdf", p_[i], "[0, inf)");
    if (i > 0)
      require(x_[i] > x_[i - 1], "x", x_[i], "strictly increasing");
  }
  // Normalise (trapezoid rule is exact for the piecewise-linear density),
  // then rescale x by the exact mean.
  double area = 0.0, first = 0.0;
  for (std::size_t i = 1; i < x_.size(); ++i)
  {
    const double h = x_[i] - x_[i - 1];
    area += 0.5 * h * (p_[i] + p_[i - 1]);
    // int over the segment of x p(x) for linear p
    first += h * (x_[i - 1] * (2 * p_[i - 1] + p_[i]) + x_[i] * (p_[i - 1] + 2 * p_[i])) / 6.0;
  }
  require(area > 0.0, "pdf", area, "with a positive integral");
  const double mean = first / area;
  for (std::size_t i = 0; i < x_.size(); ++i)
  {
    x_[i] /= mean;
    p_[i] *= mean / area;
  }
  c_.assign(x_.size(), 0.0);
  for (std::size_t i = 1; i < x_.size(); ++i)
    c_[i] = c_[i - 1] + 0.5 * (x_[i] - x_[i - 1]) * (p_[i] + p_[i - 1]);
  for (auto& c : c_)
    c /= c_.back(); // remove round-off so that the CDF ends at exactly 1
}

double TabulatedDistribution::pdf(double f) const
{
  if (f < x_.front() || f > x_.back())
    return 0.0;
  const auto it = std::upper_bound(x_.begin(), x_.end(), f);
  const std::size_t k = std::min<std::size_t>(it - x_.begin(), x_.size() - 1);
  const double t = (f - x_[k - 1]) / (x_[k] - x_[k - 1]);
  return p_[k - 1] + t * (p_[k] - p_[k - 1]);
}

double TabulatedDistribution::cdf(double f) const
{
  if (f <= x_.front())
    return 0.0;
  if (f >= x_.back())
    return 1.0;
  const auto it = std::upper_bound(x_.begin(), x_.end(), f);
  const std::size_t k = it - x_.begin();
  const double s = f - x_[k - 1];
  const double slope = (p_[k] - p_[k - 1]) / (x_[k] - x_[k - 1]);
  return c_[k - 1] + p_[k - 1] * s + 0.5 * slope * s * s;
}

double TabulatedDistribution::quantile(double u) const
{
  require(u > 0.0 && u < 1.0, "u", u, "(0, 1)");
  const auto it = std::upper_bound(c_.begin(), c_.end(), u);
  const std::size_t k = std::min<std::size_t>(it - c_.begin(), c_.size() - 1);
  const double h = x_[k] - x_[k - 1];
  const double slope = (p_[k] - p_[k - 1]) / h;
  const double r = u - c_[k - 1];
  // Solve p0 s + slope s^2/2 = r for s in [0, h], in the stable form.
  const double p0 = p_[k - 1];
  double s;
  if (std::abs(slope) * h < 1e-12 * std::max(p0, 1e-300))
    s = p0 > 0.0 ? r / p0 : 0.5 * h;
  else
    s = 2.0 * r / (p0 + std::sqrt(std::max(0.0, p0 * p0 + 2.0 * slope * r)));
  return x_[k - 1] + std::clamp(s, 0.0, h);
}

// -- empirical -------------------------------------------------------------------

EmpiricalDistribution::EmpiricalDistribution(std::vector<double> samples) : q_(std::move(samples))
{
  if (q_.size() < 2)
    throw core::InvalidArgument("empirical distribution: need at least 2 samples");
  for (double v : q_)
    require(std::isfinite(v) && v >= 0.0, "samples", v, "[0, inf)");
  std::sort(q_.begin(), q_.end());
  // Mean of the piecewise-linear quantile function (trapezoid in u).
  double mean = 0.0;
  for (std::size_t i = 1; i < q_.size(); ++i)
    mean += 0.5 * (q_[i] + q_[i - 1]);
  mean /= static_cast<double>(q_.size() - 1);
  require(mean > 0.0, "samples", mean, "with a positive mean");
  for (auto& v : q_)
    v /= mean;
}

double EmpiricalDistribution::quantile(double u) const
{
  require(u > 0.0 && u < 1.0, "u", u, "(0, 1)");
  const double pos = u * static_cast<double>(q_.size() - 1);
  const std::size_t k = std::min(static_cast<std::size_t>(pos), q_.size() - 2);
  const double t = pos - static_cast<double>(k);
  return q_[k] + t * (q_[k + 1] - q_[k]);
}

double EmpiricalDistribution::cdf(double f) const
{
  if (f <= q_.front())
    return 0.0;
  if (f >= q_.back())
    return 1.0;
  const auto it = std::upper_bound(q_.begin(), q_.end(), f);
  const std::size_t k = it - q_.begin();
  const double t = (f - q_[k - 1]) / (q_[k] - q_[k - 1]);
  return (static_cast<double>(k - 1) + t) / static_cast<double>(q_.size() - 1);
}

double EmpiricalDistribution::pdf(double f) const
{
  if (f < q_.front() || f > q_.back())
    return 0.0;
  const auto it = std::upper_bound(q_.begin(), q_.end(), f);
  const std::size_t k = std::min<std::size_t>(it - q_.begin(), q_.size() - 1);
  const double w = q_[k] - q_[k - 1];
  return w > 0.0 ? 1.0 / (w * static_cast<double>(q_.size() - 1)) : 0.0;
}

} // namespace granular::dem
