// The viscoplastic mu(I) rheology of a material (MODELS 2.1): a friction
// law with the grain size and density that define the inertial number,
//   I = |gd| d / sqrt(p / rho_p),  tau = mu(I) p,  eta = mu(I) p / |gd|,
// regularised at vanishing shear (MODELS 2.7).
#pragma once

#include "rheology/friction_laws.h"
#include "rheology/regularization.h"
#include "rheology/value.h"

#include <memory>

namespace granular::rheology
{

class InertialRheology
{
public:
  /// d: grain diameter [m] > 0; rho_p: grain density [kg/m^3] > 0.
  InertialRheology(std::shared_ptr<const FrictionLaw> law, double d, double rho_p, Regularization reg = {});

  /// I from the pressure p > 0 [Pa] and the shear rate gd >= 0 [1/s]
  /// (the raw shear rate, not the regularised one).
  double inertial_number(double p, double gd) const;

  /// Apparent viscosity [Pa s] with the regularisation applied, and its
  /// partial derivatives: d_a = d eta/d p, d_b = d eta/d gd.
  /// At zero effective shear rate the viscosity is the cap eta_max (an error
  /// without a cap) and both derivatives are zero.
  Value2 viscosity(double p, double gd) const;

  /// Shear stress tau = eta(p, gd) gd [Pa] (regularised), with derivatives
  /// d_a = d tau/d p, d_b = d tau/d gd.
  Value2 shear_stress(double p, double gd) const;

  /// Inverse of the unregularised law: the shear rate at which tau/p = mu*,
  /// gd = I(tau/p) sqrt(p/rho_p)/d; zero below yield.
  double shear_rate(double tau, double p) const;

  const FrictionLaw& law() const { return *law_; }
  std::shared_ptr<const FrictionLaw> law_ptr() const { return law_; }
  double d() const { return d_; }
  double rho_p() const { return rho_p_; }
  const Regularization& regularization() const { return reg_; }

private:
  std::shared_ptr<const FrictionLaw> law_;
  double d_, rho_p_;
  Regularization reg_;
};

} // namespace granular::rheology
