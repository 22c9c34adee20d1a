// Friction laws mu(I): the effective friction mu* = tau/p as a function of
// the inertial number I (MODELS 2.1, 2.2, 2.8). Each law gives mu, dmu/dI
// and the inverse I(mu*).
#pragma once

#include <limits>
#include <string>

namespace granular::rheology
{

class FrictionLaw
{
public:
  virtual ~FrictionLaw() = default;
  /// mu(I) for I >= 0.
  virtual double mu(double I) const = 0;
  /// dmu/dI for I >= 0.
  virtual double dmu_dI(double I) const = 0;
  /// The inverse: I such that mu(I) = mu_star. Returns 0 for mu_star <=
  /// mu(0) (below yield: no flow); throws InvalidArgument for mu_star >=
  /// mu_sup() (no steady state: the material accelerates).
  virtual double inertial_number(double mu_star) const = 0;
  /// mu(0): the static friction (yield) coefficient.
  virtual double mu_static() const = 0;
  /// sup over I of mu(I) (infinity for unbounded laws).
  virtual double mu_sup() const = 0;
  virtual std::string name() const = 0;
};

/// mu(I) of Jop, Forterre & Pouliquen (2006), optionally with the high-I
/// extension of Barker & Gray (2017):
///   mu(I) = (mu_s I_0 + mu_2 I + mu_inf I^2) / (I_0 + I).
/// mu_inf = 0 gives mu_s + (mu_2 - mu_s)/(I_0/I + 1), bounded by mu_2.
class MuI final : public FrictionLaw
{
public:
  MuI(double mu_s, double mu_2, double I_0, double mu_inf = 0.0);
  double mu(double I) const override { return (mu_s_ * I_0_ + mu_2_ * I + mu_inf_ * I * I) / (I_0_ + I); }
  double dmu_dI(double I) const override
  {
    const double s = I_0_ + I;
    return ((mu_2_ - mu_s_) * I_0_ + mu_inf_ * I * (I + 2.0 * I_0_)) / (s * s);
  }
  double inertial_number(double mu_star) const override;
  double mu_static() const override { return mu_s_; }
  double mu_sup() const override { return mu_inf_ > 0.0 ? std::numeric_limits<double>::infinity() : mu_2_; }
  std::string name() const override { return "MuI"; }

  double mu_s() const { return mu_s_; }
  double mu_2() const { return mu_2_; }
  double I_0() const { return I_0_; }
  double mu_inf() const { return mu_inf_; }

private:
  double mu_s_, mu_2_, I_0_, mu_inf_;
};

/// Linear mu(I) of da Cruz et al. (2005): mu(I) = mu_0 + b_mu I (T5.13).
class LinearMuI final : public FrictionLaw
{
public:
  LinearMuI(double mu_0, double b_mu);
  double mu(double I) const override { return mu_0_ + b_mu_ * I; }
  double dmu_dI(double) const override { return b_mu_; }
  double inertial_number(double mu_star) const override;
  double mu_static() const override { return mu_0_; }
  double mu_sup() const override { return std::numeric_limits<double>::infinity(); }
  std::string name() const override { return "LinearMuI"; }

  double mu_0() const { return mu_0_; }
  double b_mu() const { return b_mu_; }

private:
  double mu_0_, b_mu_;
};

/// Partially regularised mu(I) of Barker & Gray (2017). Above the threshold
/// I_1 (the low-I end of the well-posed window of the extended MuI law, found
/// from the criterion of Barker et al. 2015) the extended law applies; below
/// it mu(I) = sqrt(alpha / ln(A/I)), with A chosen so that mu is continuous
/// at I_1. This branch keeps the equations well posed as I -> 0, at the cost
/// of a vanishing yield stress: mu(0) = 0.
class PartiallyRegularizedMuI final : public FrictionLaw
{
public:
  PartiallyRegularizedMuI(double mu_s, double mu_2, double I_0, double mu_inf = 0.05, double alpha = 1.9);
  double mu(double I) const override;
  double dmu_dI(double I) const override;
  double inertial_number(double mu_star) const override;
  double mu_static() const override { return 0.0; }
  double mu_sup() const override { return base_.mu_sup(); }
  std::string name() const override { return "PartiallyRegularizedMuI"; }

  const MuI& base() const { return base_; }
  double alpha() const { return alpha_; }
  /// The low-I threshold I_1 below which the regularised branch applies.
  double threshold() const { return I_1_; }
  /// ln A, A being the constant of the regularised branch (A itself
  /// overflows for small mu_s, hence the logarithm).
  double log_A() const { return log_A_; }

private:
  MuI base_;
  double alpha_;
  double I_1_;
  double log_A_;
};

} // namespace granular::rheology
