// Bracketed scalar root finding (Brent's method), for the global
// constraints of the fully developed solvers (pressure from a flow rate,
// slip velocity from a wall law).
#pragma once

#include "core/error.h"

#include <cmath>
#include <string>
#include <utility>

namespace granular::core
{

struct RootResult
{
  double x;
  int evaluations;
};

/// Root of f in [a, b], f(a) and f(b) of opposite signs (or zero). Converges
/// to |b - a| <= xtol + rtol |x|. Throws SolverError naming `what` if the
/// bracket is invalid or the iteration limit is reached.
template <class F>
RootResult brent(F&& f, double a, double b, const char* what, double xtol = 1e-14, double rtol = 4e-16,
                 int max_iter = 200)
{
  double fa = f(a), fb = f(b);
  int n = 2;
  if (fa == 0.0)
    return {a, n};
  if (fb == 0.0)
    return {b, n};
  if ((fa > 0.0) == (fb > 0.0))
    throw SolverError(std::string(what) + ": no sign change in [" + fmt(a) + ", " + fmt(b) +
                      "] (f = " + fmt(fa) + ", " + fmt(fb) + ")");
  double c = a, fc = fa, d = b - a, e = d;
  for (int it = 0; it < max_iter; ++it)
  {
    if ((fb > 0.0) == (fc > 0.0))
    {
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb))
    {
      a = b;
      b = c;
      c = a;
      fa = fb;
      fb = fc;
      fc = fa;
    }
    const double tol = 2.0 * rtol * std::abs(b) + 0.5 * xtol;
    const double m = 0.5 * (c - b);
    if (std::abs(m) <= tol || fb == 0.0)
      return {b, n};
    if (std::abs(e) >= tol && std::abs(fa) > std::abs(fb))
    {
      double p, q, r;
      const double s = fb / fa;
      if (a == c)
      {
        p = 2.0 * m * s;
        q = 1.0 - s;
      }
      else
      {
        q = fa / fc;
        r = fb / fc;
        p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0));
        q = (q - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0.0)
        q = -q;
      else
        p = -p;
      if (2.0 * p < std::min(3.0 * m * q - std::abs(tol * q), std::abs(e * q)))
      {
        e = d;
        d = p / q;
      }
      else
      {
        d = m;
        e = m;
      }
    }
    else
    {
      d = m;
      e = m;
    }
    a = b;
    fa = fb;
    b += std::abs(d) > tol ? d : (m > 0.0 ? tol : -tol);
    fb = f(b);
    ++n;
  }
  throw SolverError(std::string(what) + ": Brent iteration did not converge in " + std::to_string(max_iter) +
                    " steps (bracket [" + fmt(b) + ", " + fmt(c) + "], f = " + fmt(fb) + ")");
}

} // namespace granular::core
