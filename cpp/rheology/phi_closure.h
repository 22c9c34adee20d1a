// Compressible mixing-length closure with the solid fraction as the state
// variable (MODELS 2.4, thesis ch. 2):
//   eta = rho_p d^2 f(phi)^2 |gd|,   p = rho_p h(phi) (d |gd|)^2,
//   G(phi) = f^2/h = tau/p (= mu*),  F(phi) = h^{-1/2} (= I).
// Pouliquen form: with phit = (phi_max - phi)/(phi_max - phi_min),
//   F(phi) = phit,  G(phi) = mu(F(phi))
// for a friction law mu(I) (Jop's law gives T2.29-2.30): mu(I) plus linear
// dilatancy written with phi as the unknown.
// Domain: phi_min <= phi < phi_max. As phi -> phi_max, F -> 0 and pressure
// and viscosity diverge (the viscosity cap of the regularisation bounds eta);
// G -> mu(0).
#pragma once

#include "rheology/friction_laws.h"
#include "rheology/regularization.h"
#include "rheology/value.h"

#include <memory>

namespace granular::rheology
{

class PhiClosure
{
public:
  PhiClosure(std::shared_ptr<const FrictionLaw> law, double phi_max, double phi_min, double d, double rho_p,
             Regularization reg = {});

  /// F(phi) = I and dF/dphi.
  Value1 F(double phi) const;
  /// G(phi) = mu* and dG/dphi.
  Value1 G(double phi) const;
  /// h(phi) = F^-2 and dh/dphi.
  Value1 h(double phi) const;
  /// f(phi) = sqrt(G h), the mixing length over d, and df/dphi.
  Value1 f(double phi) const;

  /// Equation of state p(phi, gd) [Pa]; d_a = dp/dphi, d_b = dp/dgd.
  Value2 pressure(double phi, double gd) const;
  /// Viscosity eta(phi, gd) [Pa s] (regularised: |gd| -> sqrt(gd^2 +
  /// gd_min^2), then the cap); d_a = d eta/d phi, d_b = d eta/d gd.
  Value2 viscosity(double phi, double gd) const;

  /// Inverse of F: the solid fraction at inertial number I (I in [0, 1]).
  double solid_fraction_from_inertial_number(double I) const;
  /// Inverse of the equation of state: phi from p > 0 and gd >= 0.
  double solid_fraction(double p, double gd) const;

  double phi_max() const { return phi_max_; }
  double phi_min() const { return phi_min_; }
  double d() const { return d_; }
  double rho_p() const { return rho_p_; }
  const FrictionLaw& law() const { return *law_; }
  const Regularization& regularization() const { return reg_; }

private:
  void require_phi(double phi) const;
  std::shared_ptr<const FrictionLaw> law_;
  double phi_max_, phi_min_, d_, rho_p_;
  Regularization reg_;
  double width_; ///< phi_max - phi_min
};

} // namespace granular::rheology
