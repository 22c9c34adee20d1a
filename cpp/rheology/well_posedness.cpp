#include "rheology/well_posedness.h"

#include "core/error.h"

#include <cmath>
#include <limits>

namespace granular::rheology
{

double ill_posedness_indicator(const FrictionLaw& law, double I)
{
  core::require(I > 0.0 && std::isfinite(I), "I", I, "(0, inf)");
  const double m = law.mu(I);
  const double nu = I * law.dmu_dI(I) / m;
  const double h = 1.0 - 0.5 * nu;
  return 4.0 * nu * nu - 4.0 * nu + m * m * h * h;
}

bool is_well_posed(const FrictionLaw& law, double I)
{
  core::require(I >= 0.0 && std::isfinite(I), "I", I, "[0, inf)");
  if (I == 0.0)
    return false;
  return ill_posedness_indicator(law, I) < 0.0;
}

std::vector<std::pair<double, double>> well_posed_intervals(const FrictionLaw& law, double I_lo, double I_hi,
                                                            int samples)
{
  core::require(I_lo > 0.0, "I_lo", I_lo, "(0, I_hi)");
  core::require(I_hi > I_lo, "I_hi", I_hi, "(I_lo, inf)");
  core::require(samples >= 2, "samples", samples, "[2, inf)");

  auto Q = [&](double I) { return ill_posedness_indicator(law, I); };
  // Bisection in log I between a and b, where Q changes sign.
  auto root = [&](double a, double b) {
    double qa = Q(a);
    for (int it = 0; it < 200 && (b - a) > 1e-13 * b; ++it)
    {
      const double m = std::sqrt(a * b);
      const double qm = Q(m);
      if ((qm < 0.0) == (qa < 0.0))
      {
        a = m;
        qa = qm;
      }
      else
        b = m;
    }
    return 0.5 * (a + b);
  };

  std::vector<std::pair<double, double>> out;
  const double step = std::log(I_hi / I_lo) / (samples - 1);
  double prev_I = I_lo;
  bool prev_ok = Q(I_lo) < 0.0;
  double start = prev_ok ? 0.0 : -1.0;
  for (int k = 1; k < samples; ++k)
  {
    const double I = I_lo * std::exp(step * k);
    const bool ok = Q(I) < 0.0;
    if (ok != prev_ok)
    {
      const double r = root(prev_I, I);
      if (ok)
        start = r;
      else
        out.emplace_back(start, r);
    }
    prev_ok = ok;
    prev_I = I;
  }
  if (prev_ok)
    out.emplace_back(start, std::numeric_limits<double>::infinity());
  return out;
}

} // namespace granular::rheology
