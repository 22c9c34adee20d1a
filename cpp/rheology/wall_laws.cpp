#include "rheology/wall_laws.h"

#include "core/error.h"

#include <cmath>

namespace granular::rheology
{
using core::require;

namespace
{
void require_slip(double v, double I)
{
  require(v >= 0.0 && std::isfinite(v), "slip_velocity", v, "[0, inf)");
  require(I >= 0.0 && std::isfinite(I), "I", I, "[0, inf)");
}
} // namespace

Value1 WallLaw::temperature(double) const
{
  throw core::InvalidArgument(name() + " gives no wall temperature");
}

ConstantWallFriction::ConstantWallFriction(double mu_w) : mu_w_(mu_w)
{
  require(std::isfinite(mu_w) && mu_w >= 0.0, "mu_w", mu_w, "[0, inf)");
}

Value2 ConstantWallFriction::friction(double v, double I) const
{
  require_slip(v, I);
  return {mu_w_, 0.0, 0.0};
}

SaturatingWallFriction::SaturatingWallFriction(double mu_inf, double c, double zeta,
                                               std::optional<double> c_2, std::optional<double> beta_t)
    : mu_inf_(mu_inf), c_(c), zeta_(zeta), c_2_(c_2), beta_t_(beta_t)
{
  require(std::isfinite(mu_inf) && mu_inf > 0.0, "mu_inf", mu_inf, "(0, inf)");
  require(std::isfinite(c) && c > 0.0, "c", c, "(0, inf)");
  require(std::isfinite(zeta) && zeta > 0.0, "zeta", zeta, "(0, inf)");
  if (c_2.has_value() != beta_t.has_value())
    throw core::InvalidArgument("c_2 and beta_t must be given together");
  if (c_2)
  {
    require(std::isfinite(*c_2) && *c_2 > 0.0, "c_2", *c_2, "(0, inf)");
    require(std::isfinite(*beta_t) && *beta_t > 0.0, "beta_t", *beta_t, "(0, inf)");
  }
}

Value2 SaturatingWallFriction::friction(double v, double I) const
{
  require_slip(v, I);
  if (v == 0.0)
    return {0.0, zeta_ == 1.0 ? mu_inf_ / c_ : (zeta_ < 1.0 ? INFINITY : 0.0), 0.0};
  const double r = v / (c_ + v);
  const double mu = mu_inf_ * std::pow(r, zeta_);
  // d/dv (v/(c+v))^zeta = zeta r^(zeta-1) c/(c+v)^2 = zeta mu c / (v (c + v))
  return {mu, zeta_ * mu * c_ / (v * (c_ + v)), 0.0};
}

Value1 SaturatingWallFriction::temperature(double v) const
{
  if (!c_2_)
    return WallLaw::temperature(v);
  require(v >= 0.0 && std::isfinite(v), "slip_velocity", v, "[0, inf)");
  if (v == 0.0)
    return {0.0, *beta_t_ == 1.0 ? *c_2_ : (*beta_t_ < 1.0 ? INFINITY : 0.0)};
  const double t = *c_2_ * std::pow(v, *beta_t_);
  return {t, *beta_t_ * t / v};
}

TabulatedWallLaw::TabulatedWallLaw(std::vector<double> v, std::vector<double> mu, std::vector<double> theta)
    : mu_(v, mu)
{
  for (double m : mu)
    require(std::isfinite(m) && m >= 0.0, "mu", m, "[0, inf)");
  for (double x : v)
    require(x >= 0.0, "v", x, "[0, inf)");
  if (!theta.empty())
  {
    if (theta.size() != v.size())
      throw core::InvalidArgument("theta must have as many points as v");
    theta_.emplace(v, std::move(theta));
  }
}

Value2 TabulatedWallLaw::friction(double v, double I) const
{
  require_slip(v, I);
  const Value1 m = mu_(v);
  return {m.value, m.derivative, 0.0};
}

Value1 TabulatedWallLaw::temperature(double v) const
{
  if (!theta_)
    return WallLaw::temperature(v);
  require(v >= 0.0 && std::isfinite(v), "slip_velocity", v, "[0, inf)");
  return (*theta_)(v);
}

GeneralizedWallLaw::GeneralizedWallLaw(double mu_pw, double b1, double c_I, double b2, double c_g, double a,
                                       double m)
    : mu_pw_(mu_pw), b1_(b1), c_I_(c_I), b2_(b2), c_g_(c_g), a_(a), m_(m)
{
  require(std::isfinite(mu_pw) && mu_pw > 0.0, "mu_pw", mu_pw, "(0, inf)");
  require(std::isfinite(b1) && b1 >= 0.0, "b1", b1, "[0, inf)");
  require(std::isfinite(c_I) && c_I >= 0.0, "c_I", c_I, "[0, inf)");
  require(std::isfinite(b2) && b2 >= 0.0, "b2", b2, "[0, inf)");
  require(std::isfinite(c_g) && c_g > 0.0, "c_g", c_g, "(0, inf)");
  require(std::isfinite(a) && a > 0.0, "a", a, "(0, inf)");
  require(std::isfinite(m) && m > 0.0, "m", m, "(0, inf)");
}

Value1 GeneralizedWallLaw::g(double x) const
{
  const double val = c_g_ * std::pow(x, a_) / std::pow(1.0 - x, m_);
  // d ln g / dx = a/x + m/(1-x)
  return {val, x > 0.0 ? val * (a_ / x + m_ / (1.0 - x)) : (a_ == 1.0 ? c_g_ : 0.0)};
}

Value1 GeneralizedWallLaw::f2(double I) const
{
  auto term = [](double I, double b) -> Value1 {
    if (b == 0.0)
      return {1.0, 0.0};
    const double v = std::pow(I, b);
    return {v, I > 0.0 ? b * v / I : (b == 1.0 ? 1.0 : 0.0)};
  };
  const Value1 t1 = term(I, b1_), t2 = term(I, b2_);
  return {t1.value + c_I_ * t2.value, t1.derivative + c_I_ * t2.derivative};
}

Value2 GeneralizedWallLaw::slip_velocity(double x, double I) const
{
  require(x >= 0.0 && x < 1.0, "x", x, "[0, 1) (mu_w / mu_pw)");
  require(I >= 0.0 && std::isfinite(I), "I", I, "[0, inf)");
  const Value1 gg = g(x), ff = f2(I);
  return {gg.value * ff.value, gg.derivative * ff.value, gg.value * ff.derivative};
}

Value2 GeneralizedWallLaw::friction(double v, double I) const
{
  require_slip(v, I);
  const Value1 ff = f2(I);
  require(ff.value > 0.0, "I", I, "(0, inf): f_2(I) vanishes at I = 0 with these exponents");
  const double target = v / ff.value;
  if (target == 0.0)
    return {0.0, 0.0, 0.0};
  // Solve ln g(x) = ln target by bisection-safeguarded Newton on (0, 1).
  double lo = 0.0, hi = 1.0, x = 0.5;
  const double lt = std::log(target);
  for (int it = 0; it < 200; ++it)
  {
    const double r = std::log(c_g_) + a_ * std::log(x) - m_ * std::log1p(-x) - lt;
    if (r > 0.0)
      hi = x;
    else
      lo = x;
    const double dr = a_ / x + m_ / (1.0 - x);
    double next = x - r / dr;
    if (!(next > lo && next < hi))
      next = 0.5 * (lo + hi);
    if (std::abs(next - x) <= 1e-15 * x || hi - lo < 1e-300)
    {
      x = next;
      break;
    }
    x = next;
  }
  const Value1 gg = g(x);
  const double dx_dv = 1.0 / (ff.value * gg.derivative);
  const double dx_dI = -v * ff.derivative / (ff.value * ff.value * gg.derivative);
  return {mu_pw_ * x, mu_pw_ * dx_dv, mu_pw_ * dx_dI};
}

} // namespace granular::rheology
