// Fluctuating-energy ("granular temperature") pseudo-fluid (MODELS 2.5,
// thesis ch. 3): an Eyring-like viscosity and a constant diffusivity,
//   eta = rho d^2 eta_0 exp(theta_star / theta),   k = rho d^2 k_0,
// and the source of the theta balance, shear heating minus frictional
// cooling, Q = eta |gd|^2 - mu p |gd|.
// The exponential overflows for small theta, so eta is always evaluated
// through the viscosity cap of the regularisation (in logarithms): a finite
// eta_max is required, and theta -> 0 gives eta -> eta_max; theta -> inf
// gives eta -> rho d^2 eta_0 (the hot, most mobile state).
#pragma once

#include "rheology/regularization.h"
#include "rheology/value.h"

namespace granular::rheology
{

class EyringTemperatureModel
{
public:
  /// rho: bulk density [kg/m^3]; d: grain diameter [m]; eta_0, k_0 [1/s];
  /// theta_star [m^2/s^2, units of theta]; mu: friction coefficient of the
  /// cooling term [-]; reg.eta_max [Pa s] must be finite.
  EyringTemperatureModel(double rho, double d, double eta_0, double k_0, double theta_star, double mu,
                         Regularization reg);

  /// eta(theta, rho) [Pa s]; d_a = d eta/d theta, d_b = d eta/d rho.
  Value2 viscosity(double theta, double rho) const;
  Value2 viscosity(double theta) const { return viscosity(theta, rho_); }
  /// k(rho) [kg/(m s)] = rho d^2 k_0 and dk/drho.
  Value1 conductivity(double rho) const;
  Value1 conductivity() const { return conductivity(rho_); }
  /// Q(gd, p, theta) [W/m^3]; d_a = dQ/dgd, d_b = dQ/dp, d_c = dQ/dtheta.
  Value3 energy_source(double gd, double p, double theta, double rho) const;
  Value3 energy_source(double gd, double p, double theta) const { return energy_source(gd, p, theta, rho_); }
  /// Inverse of the (capped) viscosity: theta such that eta(theta, rho) =
  /// eta. eta must lie strictly between the hot limit and eta_max.
  double temperature(double eta, double rho) const;
  double temperature(double eta) const { return temperature(eta, rho_); }

  double rho() const { return rho_; }
  double d() const { return d_; }
  double eta_0() const { return eta_0_; }
  double k_0() const { return k_0_; }
  double theta_star() const { return theta_star_; }
  double mu() const { return mu_; }
  const Regularization& regularization() const { return reg_; }

private:
  double rho_, d_, eta_0_, k_0_, theta_star_, mu_;
  Regularization reg_;
  double log_d2_eta_0_; ///< log(d^2 eta_0), cached for the hot loop
  double log_rho_;      ///< log(rho)
  double eta_hot_;      ///< rho d^2 eta_0 at the model's rho
  double theta_cap_;    ///< theta below which the hard cap applies
  double log_eta_max_;  ///< log(eta_max)
};

} // namespace granular::rheology
