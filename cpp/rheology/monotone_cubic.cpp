#include "rheology/monotone_cubic.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>

namespace granular::rheology
{

MonotoneCubic::MonotoneCubic(std::vector<double> x, std::vector<double> y)
    : x_(std::move(x)), y_(std::move(y))
{
  const std::size_t n = x_.size();
  if (n < 2 || y_.size() != n)
    throw core::InvalidArgument("monotone interpolation: x and y must have the same length >= 2");
  for (std::size_t i = 0; i < n; ++i)
  {
    core::require(std::isfinite(x_[i]) && std::isfinite(y_[i]), "x", x_[i], "finite values");
    if (i > 0)
      core::require(x_[i] > x_[i - 1], "x", x_[i], "strictly increasing");
  }
  std::vector<double> delta(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i)
    delta[i] = (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
  m_.assign(n, 0.0);
  m_[0] = delta[0];
  m_[n - 1] = delta[n - 2];
  for (std::size_t i = 1; i + 1 < n; ++i)
  {
    if (delta[i - 1] * delta[i] <= 0.0)
      m_[i] = 0.0; // local extremum of the data: flat
    else
    {
      // Weighted harmonic mean (Fritsch-Butland form of Fritsch-Carlson).
      const double h0 = x_[i] - x_[i - 1], h1 = x_[i + 1] - x_[i];
      const double w1 = 2 * h1 + h0, w2 = h1 + 2 * h0;
      m_[i] = (w1 + w2) / (w1 / delta[i - 1] + w2 / delta[i]);
    }
  }
  // End slopes: keep them within 3 delta so the end intervals stay monotone.
  for (std::size_t e : {std::size_t(0), n - 1})
  {
    const double d = delta[e == 0 ? 0 : n - 2];
    if (m_[e] * d <= 0.0)
      m_[e] = 0.0;
    else if (std::abs(m_[e]) > 3.0 * std::abs(d))
      m_[e] = 3.0 * d;
  }
}

Value1 MonotoneCubic::operator()(double x) const
{
  if (x <= x_.front())
    return {y_.front(), 0.0};
  if (x >= x_.back())
    return {y_.back(), 0.0};
  const auto it = std::upper_bound(x_.begin(), x_.end(), x);
  const std::size_t k = static_cast<std::size_t>(it - x_.begin()) - 1;
  const double h = x_[k + 1] - x_[k];
  const double t = (x - x_[k]) / h;
  const double t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t;
  const double h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  const double value = h00 * y_[k] + h10 * h * m_[k] + h01 * y_[k + 1] + h11 * h * m_[k + 1];
  const double d00 = (6 * t2 - 6 * t) / h, d10 = 3 * t2 - 4 * t + 1;
  const double d01 = (-6 * t2 + 6 * t) / h, d11 = 3 * t2 - 2 * t;
  const double deriv = d00 * y_[k] + d10 * m_[k] + d01 * y_[k + 1] + d11 * m_[k + 1];
  return {value, deriv};
}

} // namespace granular::rheology
