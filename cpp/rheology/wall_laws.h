// Wall laws: the interface every solver takes for a frictional wall
// (MODELS 3). A law gives the effective wall friction
//   mu_w = tau_w / sigma_n
// as a function of the dimensionless slip velocity
//   v = v_s / sqrt(sigma_n / rho_p)
// and, for laws that use it, of the inertial number I next to the wall; and
// optionally a dimensionless wall granular temperature
//   theta_w' = theta_w / (sigma_n / rho_p)
// as a function of v. Derivatives come with every value (Newton needs them).
#pragma once

#include "rheology/monotone_cubic.h"
#include "rheology/value.h"

#include <optional>
#include <string>

namespace granular::rheology
{

class WallLaw
{
public:
  virtual ~WallLaw() = default;
  /// mu_w(v, I); d_a = d mu_w/dv, d_b = d mu_w/dI. v >= 0, I >= 0.
  virtual Value2 friction(double v, double I) const = 0;
  /// Whether the law gives a wall temperature.
  virtual bool has_temperature() const { return false; }
  /// theta_w'(v) and its derivative; throws if has_temperature() is false.
  virtual Value1 temperature(double v) const;
  virtual std::string name() const = 0;
};

/// Coulomb wall: constant mu_w.
class ConstantWallFriction final : public WallLaw
{
public:
  explicit ConstantWallFriction(double mu_w);
  Value2 friction(double v, double I) const override;
  std::string name() const override { return "ConstantWallFriction"; }
  double mu_w() const { return mu_w_; }

private:
  double mu_w_;
};

/// mu_w = mu_inf (v / (c + v))^zeta (thesis T5.12; with mu_inf = mu_pw,
/// c = c_1, zeta = gamma it is the fitted stochastic law T4.7), optionally
/// with theta_w' = c_2 v^beta_t (T4.8).
class SaturatingWallFriction final : public WallLaw
{
public:
  SaturatingWallFriction(double mu_inf, double c, double zeta, std::optional<double> c_2 = std::nullopt,
                         std::optional<double> beta_t = std::nullopt);
  Value2 friction(double v, double I) const override;
  bool has_temperature() const override { return c_2_.has_value(); }
  Value1 temperature(double v) const override;
  std::string name() const override { return "SaturatingWallFriction"; }
  double mu_inf() const { return mu_inf_; }
  double c() const { return c_; }
  double zeta() const { return zeta_; }

private:
  double mu_inf_, c_, zeta_;
  std::optional<double> c_2_, beta_t_;
};

/// A tabulated law from a run of the stochastic wall model: mu_w(v) and
/// optionally theta_w'(v) through the points (v_i, mu_i), (v_i, theta_i),
/// interpolated monotonically (MonotoneCubic), constant beyond the last
/// point; the first point should be (0, 0).
class TabulatedWallLaw final : public WallLaw
{
public:
  TabulatedWallLaw(std::vector<double> v, std::vector<double> mu, std::vector<double> theta = {});
  Value2 friction(double v, double I) const override;
  bool has_temperature() const override { return theta_.has_value(); }
  Value1 temperature(double v) const override;
  std::string name() const override { return "TabulatedWallLaw"; }

private:
  MonotoneCubic mu_;
  std::optional<MonotoneCubic> theta_;
};

/// The generalised law from dimensional analysis (MODELS 3.6, T4.20-4.33):
///   v = g(x) f_2(I),  x = mu_w / mu_pw,
///   f_2(I) = I^b1 + c_I I^b2,   g(x) = c_g x^a / (1 - x)^m,
/// g -> 0 as x -> 0 and diverges as x -> 1. friction() inverts it for x in
/// [0, 1) (g is increasing, so the root is unique). The printed DEM fits are
/// damaged: every constant is a parameter.
class GeneralizedWallLaw final : public WallLaw
{
public:
  GeneralizedWallLaw(double mu_pw, double b1 = 0.0, double c_I = 1.0, double b2 = 1.0, double c_g = 1.0,
                     double a = 1.0, double m = 1.0);
  Value2 friction(double v, double I) const override;
  /// The forward law: v(x, I) with d_a = dv/dx, d_b = dv/dI.
  Value2 slip_velocity(double x, double I) const;
  std::string name() const override { return "GeneralizedWallLaw"; }
  double mu_pw() const { return mu_pw_; }

private:
  Value1 g(double x) const;
  Value1 f2(double I) const;
  double mu_pw_, b1_, c_I_, b2_, c_g_, a_, m_;
};

} // namespace granular::rheology
