// Forward-mode automatic differentiation: a value with K directional
// derivatives. The 2D residual is written once, as a template over its
// scalar type; instantiated with double it is the residual, with Dual<K>
// (seeded by a colouring of the unknowns) it gives K compressed columns of
// the exact Jacobian in one pass.
//
// Non-smooth functions (max, min, abs, comparisons) follow the branch the
// values take, which is the derivative Newton needs away from the kinks.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>

namespace granular::core
{

template <int K>
struct Dual
{
  double v = 0.0;
  std::array<double, K> d;

  Dual() : d{} {}
  Dual(double value) : v(value), d{} {} // NOLINT: constants mix freely with duals
  /// A value whose derivatives the caller fills in (no zeroing first).
  struct Uninitialised
  {};
  Dual(double value, Uninitialised) : v(value) {}
  /// The independent variable number `seed` (derivative 1 there) scaled by w.
  static Dual variable(double value, int seed, double w = 1.0)
  {
    Dual r(value);
    r.d[seed] = w;
    return r;
  }

  Dual& operator+=(const Dual& b)
  {
    v += b.v;
    for (int k = 0; k < K; ++k)
      d[k] += b.d[k];
    return *this;
  }
  Dual& operator-=(const Dual& b)
  {
    v -= b.v;
    for (int k = 0; k < K; ++k)
      d[k] -= b.d[k];
    return *this;
  }
  Dual& operator*=(double s)
  {
    v *= s;
    for (int k = 0; k < K; ++k)
      d[k] *= s;
    return *this;
  }
  Dual& operator+=(double s)
  {
    v += s;
    return *this;
  }
  Dual& operator-=(double s)
  {
    v -= s;
    return *this;
  }
  Dual& operator*=(const Dual& b) { return *this = *this * b; }
  Dual& operator/=(const Dual& b) { return *this = *this / b; }

  /// f(v) with f'(v) = slope: the chain rule for any pointwise function.
  Dual chain(double value, double slope) const
  {
    Dual r(value, Uninitialised{});
    for (int k = 0; k < K; ++k)
      r.d[k] = slope * d[k];
    return r;
  }

  friend Dual operator-(const Dual& a) { return a.chain(-a.v, -1.0); }
  friend Dual operator+(Dual a, const Dual& b) { return a += b; }
  friend Dual operator-(Dual a, const Dual& b) { return a -= b; }
  friend Dual operator+(Dual a, double b) { return a += b; }
  friend Dual operator+(double a, Dual b) { return b += a; }
  friend Dual operator-(Dual a, double b) { return a -= b; }
  friend Dual operator-(double a, const Dual& b) { return b.chain(a - b.v, -1.0); }
  friend Dual operator*(const Dual& a, const Dual& b)
  {
    Dual r(a.v * b.v, Uninitialised{});
    for (int k = 0; k < K; ++k)
      r.d[k] = a.v * b.d[k] + b.v * a.d[k];
    return r;
  }
  friend Dual operator*(Dual a, double s) { return a *= s; }
  friend Dual operator*(double s, Dual a) { return a *= s; }
  friend Dual operator/(const Dual& a, const Dual& b)
  {
    const double q = a.v / b.v, ib = 1.0 / b.v;
    Dual r(q, Uninitialised{});
    for (int k = 0; k < K; ++k)
      r.d[k] = (a.d[k] - q * b.d[k]) * ib;
    return r;
  }
  friend Dual operator/(Dual a, double s) { return a *= 1.0 / s; }
  friend Dual operator/(double s, const Dual& b)
  {
    const double q = s / b.v;
    return b.chain(q, -q / b.v);
  }

  friend bool operator<(const Dual& a, const Dual& b) { return a.v < b.v; }
  friend bool operator>(const Dual& a, const Dual& b) { return a.v > b.v; }
  friend bool operator<=(const Dual& a, const Dual& b) { return a.v <= b.v; }
  friend bool operator>=(const Dual& a, const Dual& b) { return a.v >= b.v; }
  friend bool operator<(const Dual& a, double b) { return a.v < b; }
  friend bool operator>(const Dual& a, double b) { return a.v > b; }
  friend bool operator<=(const Dual& a, double b) { return a.v <= b; }
  friend bool operator>=(const Dual& a, double b) { return a.v >= b; }
  friend bool operator==(const Dual& a, double b) { return a.v == b; }
  friend bool operator!=(const Dual& a, double b) { return a.v != b; }
  friend bool operator<(double a, const Dual& b) { return a < b.v; }
  friend bool operator>(double a, const Dual& b) { return a > b.v; }

  friend Dual sqrt(const Dual& a)
  {
    const double s = std::sqrt(a.v);
    return a.chain(s, s > 0.0 ? 0.5 / s : 0.0);
  }
  friend Dual exp(const Dual& a)
  {
    const double e = std::exp(a.v);
    return a.chain(e, e);
  }
  friend Dual log(const Dual& a) { return a.chain(std::log(a.v), 1.0 / a.v); }
  friend Dual pow(const Dual& a, double n)
  {
    const double p = std::pow(a.v, n);
    return a.chain(p, a.v != 0.0 ? n * p / a.v : 0.0);
  }
  friend Dual abs(const Dual& a) { return a.v < 0.0 ? -a : a; }
  friend Dual hypot(const Dual& a, const Dual& b) { return sqrt(a * a + b * b); }
};

/// The value part of a scalar (itself for double).
inline double value(double x) { return x; }
template <int K>
double value(const Dual<K>& x)
{
  return x.v;
}

template <class T>
struct is_dual : std::false_type
{};
template <int K>
struct is_dual<Dual<K>> : std::true_type
{};

// max and min of two scalars of the same type, or of a scalar and a
// constant, that keep the derivative of the branch taken.
template <class T>
T max_of(const T& a, const T& b)
{
  return value(a) >= value(b) ? a : b;
}
template <class T>
T min_of(const T& a, const T& b)
{
  return value(a) <= value(b) ? a : b;
}
template <int K>
Dual<K> max_of(const Dual<K>& a, double b)
{
  return a.v >= b ? a : Dual<K>(b);
}
template <int K>
Dual<K> min_of(const Dual<K>& a, double b)
{
  return a.v <= b ? a : Dual<K>(b);
}

/// f(x) for a pointwise law known by its value and slope at value(x).
inline double apply(double, double f, double) { return f; }
template <int K>
Dual<K> apply(const Dual<K>& x, double f, double slope)
{
  return x.chain(f, slope);
}

/// f(a, b) for a law known by its value and its two partial derivatives.
inline double apply2(double, double, double f, double, double) { return f; }
template <int K>
Dual<K> apply2(const Dual<K>& a, const Dual<K>& b, double f, double fa, double fb)
{
  Dual<K> r(f, typename Dual<K>::Uninitialised{});
  for (int k = 0; k < K; ++k)
    r.d[k] = fa * a.d[k] + fb * b.d[k];
  return r;
}

} // namespace granular::core
