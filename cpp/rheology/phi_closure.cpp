#include "rheology/phi_closure.h"

#include "core/error.h"

#include <cmath>

namespace granular::rheology
{
using core::fmt;
using core::require;

PhiClosure::PhiClosure(std::shared_ptr<const FrictionLaw> law, double phi_max, double phi_min, double d,
                       double rho_p, Regularization reg)
    : law_(std::move(law)), phi_max_(phi_max), phi_min_(phi_min), d_(d), rho_p_(rho_p), reg_(reg)
{
  if (!law_)
    throw core::InvalidArgument("PhiClosure: law must not be None");
  require(phi_max > 0.0 && phi_max <= 1.0, "phi_max", phi_max, "(0, 1]");
  require(phi_min > 0.0 && phi_min < phi_max, "phi_min", phi_min,
          [&] { return "(0, phi_max) = (0, " + fmt(phi_max) + ")"; });
  require(std::isfinite(d) && d > 0.0, "d", d, "(0, inf) m");
  require(std::isfinite(rho_p) && rho_p > 0.0, "rho_p", rho_p, "(0, inf) kg/m^3");
  reg_.validate();
  width_ = phi_max_ - phi_min_;
}

void PhiClosure::require_phi(double phi) const
{
  require(phi >= phi_min_ && phi < phi_max_, "phi", phi,
          [&] { return "[phi_min, phi_max) = [" + fmt(phi_min_) + ", " + fmt(phi_max_) + ")"; });
}

Value1 PhiClosure::F(double phi) const
{
  require_phi(phi);
  return {(phi_max_ - phi) / width_, -1.0 / width_};
}

Value1 PhiClosure::G(double phi) const
{
  const Value1 I = F(phi);
  return {law_->mu(I.value), law_->dmu_dI(I.value) * I.derivative};
}

Value1 PhiClosure::h(double phi) const
{
  require_phi(phi);
  // h = F^-2 = (width / (phi_max - phi))^2: one division.
  const double inv = width_ / (phi_max_ - phi);
  const double hv = inv * inv;
  return {hv, 2.0 * hv * inv / width_};
}

Value1 PhiClosure::f(double phi) const
{
  const Value1 g = G(phi);
  const Value1 I = F(phi);
  // f = sqrt(G)/F
  const double sg = std::sqrt(g.value);
  const double val = sg / I.value;
  return {val, (0.5 * g.derivative / sg - val * I.derivative) / I.value};
}

Value2 PhiClosure::pressure(double phi, double gd) const
{
  require(std::isfinite(gd) && gd >= 0.0, "shear_rate", gd, "[0, inf) 1/s");
  const Value1 hh = h(phi);
  const double s = rho_p_ * d_ * d_;
  return {s * hh.value * gd * gd, s * hh.derivative * gd * gd, 2.0 * s * hh.value * gd};
}

Value2 PhiClosure::viscosity(double phi, double gd) const
{
  require(std::isfinite(gd) && gd >= 0.0, "shear_rate", gd, "[0, inf) 1/s");
  const Value1 g = reg_.effective_shear_rate(gd);
  const Value1 ff = f(phi);
  const double s = rho_p_ * d_ * d_;
  const double raw = s * ff.value * ff.value * g.value;
  const Value1 c = reg_.cap_value(raw);
  return {c.value, c.derivative * s * 2.0 * ff.value * ff.derivative * g.value,
          c.derivative * s * ff.value * ff.value * g.derivative};
}

double PhiClosure::solid_fraction_from_inertial_number(double I) const
{
  require(I >= 0.0 && I <= 1.0, "I", I, "[0, 1]");
  return phi_max_ - (phi_max_ - phi_min_) * I;
}

double PhiClosure::solid_fraction(double p, double gd) const
{
  require(std::isfinite(p) && p > 0.0, "p", p, "(0, inf) Pa");
  require(std::isfinite(gd) && gd >= 0.0, "shear_rate", gd, "[0, inf) 1/s");
  const double I = gd * d_ * std::sqrt(rho_p_ / p);
  require(I <= 1.0, "I", I, "[0, 1] (the state p, shear_rate is looser than phi_min)");
  return solid_fraction_from_inertial_number(I);
}

} // namespace granular::rheology
