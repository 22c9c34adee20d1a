// Gauss-Legendre quadrature over the cells of a 1D grid, with optional
// breakpoints (where the integrand has a kink, e.g. the edge of a plug)
// so that each piece is smooth.
#pragma once

#include <algorithm>
#include <vector>

namespace granular::fv
{

/// Integral of f over [a, b] by 5-point Gauss-Legendre.
template <class F>
double gauss5(F&& f, double a, double b)
{
  static const double x[5] = {0.0, 0.5384693101056831, -0.5384693101056831, 0.9061798459386640,
                              -0.9061798459386640};
  static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665, 0.2369268850561891,
                              0.2369268850561891};
  const double h = 0.5 * (b - a), c = 0.5 * (a + b);
  double s = 0.0;
  for (int i = 0; i < 5; ++i)
    s += w[i] * f(c + h * x[i]);
  return s * h;
}

/// Integral of f over [a, b], split at the breakpoints that fall inside.
template <class F>
double gauss5_split(F&& f, double a, double b, const std::vector<double>& breaks)
{
  double s = 0.0, lo = a;
  for (double p : breaks)
    if (p > lo && p < b)
    {
      s += gauss5(f, lo, p);
      lo = p;
    }
  return s + gauss5(f, lo, b);
}

/// Integrals of f over each interval [faces[i], faces[i+1]].
template <class F>
std::vector<double> cell_integrals(F&& f, const std::vector<double>& faces,
                                   const std::vector<double>& breaks = {})
{
  std::vector<double> out(faces.size() - 1);
  for (std::size_t i = 0; i + 1 < faces.size(); ++i)
    out[i] = gauss5_split(f, faces[i], faces[i + 1], breaks);
  return out;
}

} // namespace granular::fv
