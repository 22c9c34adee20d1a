// Yield-stress (hysteretic) variant of the temperature model for free-surface
// flows (MODELS 2.6, thesis 3.7):
//   tau = mu_y p + rho d^2 |gd|^2 eta_0 f(T),   k = k_0 rho d^2 |gd|,
//   Q = |gd| (tau - mu p),  with mu > mu_y,
// T = theta. f is pluggable: it diverges as T -> 0 and, for Bagnold scaling,
// tends to 1 as T -> inf. The DEM-fitted choice (T7.20-7.21) is the power law
// eta_0 f(T) = 10 (T/(g d))^-1.75 with mu_y ~ 0.37.
#pragma once

#include "rheology/regularization.h"
#include "rheology/value.h"

#include <memory>
#include <string>

namespace granular::rheology
{

/// f(T) and its derivative, for T > 0.
class TemperatureFunction
{
public:
  virtual ~TemperatureFunction() = default;
  virtual double value(double T) const = 0;
  virtual double derivative(double T) const = 0;
  virtual std::string name() const { return "custom"; }
};

/// f(T) = prefactor (T / T_ref)^(-exponent).
class PowerLawTemperatureFunction final : public TemperatureFunction
{
public:
  PowerLawTemperatureFunction(double prefactor, double exponent, double T_ref);
  double value(double T) const override;
  double derivative(double T) const override;
  std::string name() const override { return "PowerLaw"; }
  double prefactor() const { return prefactor_; }
  double exponent() const { return exponent_; }
  double T_ref() const { return T_ref_; }

private:
  double prefactor_, exponent_, T_ref_;
};

/// f(T) = 1 + (T_ref / T)^exponent: diverges at T -> 0, tends to 1
/// (Bagnold) as T -> inf.
class BagnoldTemperatureFunction final : public TemperatureFunction
{
public:
  BagnoldTemperatureFunction(double T_ref, double exponent);
  double value(double T) const override;
  double derivative(double T) const override;
  std::string name() const override { return "Bagnold"; }
  double T_ref() const { return T_ref_; }
  double exponent() const { return exponent_; }

private:
  double T_ref_, exponent_;
};

class YieldStressModel
{
public:
  /// mu_y: yield friction; mu: dissipation friction (> mu_y); rho [kg/m^3];
  /// d [m]; eta_0, k_0 [-] (dimensionless prefactors of the rho d^2 |gd|
  /// scalings); f: the temperature function.
  YieldStressModel(double mu_y, double mu, double rho, double d, double eta_0, double k_0,
                   std::shared_ptr<const TemperatureFunction> f, Regularization reg = {});

  /// Unregularised tau(p, gd, T) [Pa]; d_a = d/dp, d_b = d/dgd, d_c = d/dT.
  Value3 shear_stress(double p, double gd, double T) const;
  /// Apparent viscosity tau/|gd| (regularised), same derivative order.
  /// At zero effective shear rate: eta_max (an error without a cap), with
  /// zero derivatives.
  Value3 viscosity(double p, double gd, double T) const;
  /// k(gd) = k_0 rho d^2 sqrt(gd^2 + gd_min^2) and dk/dgd.
  Value1 conductivity(double gd) const;
  /// Q = eta gd^2 - mu p gd with the regularised eta; d_a = d/dgd,
  /// d_b = d/dp, d_c = d/dT.
  Value3 energy_source(double p, double gd, double T) const;
  /// Inverse: the shear rate at which the unregularised tau is reached
  /// (zero below yield, tau <= mu_y p).
  double shear_rate(double tau, double p, double T) const;

  double mu_y() const { return mu_y_; }
  double mu() const { return mu_; }
  double rho() const { return rho_; }
  double d() const { return d_; }
  double eta_0() const { return eta_0_; }
  double k_0() const { return k_0_; }
  const TemperatureFunction& f() const { return *f_; }
  const Regularization& regularization() const { return reg_; }

private:
  void require_state(double p, double gd, double T) const;
  double mu_y_, mu_, rho_, d_, eta_0_, k_0_;
  std::shared_ptr<const TemperatureFunction> f_;
  Regularization reg_;
};

} // namespace granular::rheology
