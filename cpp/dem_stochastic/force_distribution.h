// Distributions of the normal force on a wall grain (MODELS 4). All are
// expressed for the rescaled force f = P/<P>: normalised and with mean 1.
#pragma once

#include "dem_stochastic/random.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace granular::dem
{

class ForceDistribution
{
public:
  virtual ~ForceDistribution() = default;
  /// Probability density of f = P/<P> (mean 1), f >= 0.
  virtual double pdf(double f) const = 0;
  /// Cumulative distribution of f.
  virtual double cdf(double f) const = 0;
  /// Inverse of cdf for u in (0, 1).
  virtual double quantile(double u) const = 0;
  virtual std::string name() const = 0;
  /// Fills `out` with independent draws (inverse-CDF sampling).
  void sample(Random& rng, Eigen::Ref<Eigen::ArrayXd> out) const
  {
    for (Eigen::Index i = 0; i < out.size(); ++i)
      out[i] = quantile(rng.uniform());
  }
};

/// A distribution given by the normalised density, CDF and mean of the
/// unscaled variable x; f = x / mean(x).
/// quantile_exact() inverts the CDF by a safeguarded Newton iteration to
/// round-off. quantile(), used for sampling, interpolates a cubic Hermite
/// table of x against w = -ln(1 - u), in which exponential tails are nearly
/// straight (agreement with the exact inverse to 1e-10 relative, checked by
/// test);
/// beyond w = 30 (probability 1e-13) it falls back to the exact inverse.
class AnalyticDistribution : public ForceDistribution
{
public:
  double pdf(double f) const override;
  double cdf(double f) const override;
  double quantile(double u) const override;
  double quantile_exact(double u) const;
  /// Mean of the unscaled variable.
  double raw_mean() const { return mean_; }

protected:
  /// Derived constructors call this once their parameters are set.
  void build_table();
  virtual double raw_pdf(double x) const = 0;
  virtual double raw_cdf(double x) const = 0;
  virtual double raw_mean_value() const = 0;

private:
  double mean_ = 1.0;
  std::vector<double> x_, u_;    ///< CDF table for the exact inverse
  double dw_ = 0.0;              ///< spacing of the w table
  std::vector<double> qx_, qdx_; ///< x(w) and dx/dw at w_k = k dw
};

/// Mueth, Jaeger & Nagel (1998): p(x) = a (1 - b exp(-x^2)) exp(-beta x);
/// a only sets the printed normalisation (reported by raw_normalisation).
class MuethDistribution final : public AnalyticDistribution
{
public:
  MuethDistribution(double a = 3.0, double b = 0.75, double beta = 1.5);
  std::string name() const override { return "mueth"; }
  /// Integral of the printed density, a [1/beta - b I(beta)].
  double raw_normalisation() const { return a_ * z_; }
  double a() const { return a_; }
  double b() const { return b_; }
  double beta() const { return beta_; }

protected:
  double raw_pdf(double x) const override;
  double raw_cdf(double x) const override;
  double raw_mean_value() const override;

private:
  double gauss_part(double x) const; ///< int_0^x exp(-s^2 - beta s) ds
  double a_, b_, beta_, z_;
};

/// Half-Gaussian: p(x) = sqrt(2/pi) exp(-x^2/2), x >= 0.
class HalfGaussianDistribution final : public AnalyticDistribution
{
public:
  HalfGaussianDistribution();
  std::string name() const override { return "half_gaussian"; }

protected:
  double raw_pdf(double x) const override;
  double raw_cdf(double x) const override;
  double raw_mean_value() const override;
};

/// Exponential with mean 1: p(f) = exp(-f); exact quantile.
class ExponentialDistribution final : public ForceDistribution
{
public:
  double pdf(double f) const override;
  double cdf(double f) const override;
  double quantile(double u) const override;
  std::string name() const override { return "exponential"; }
};

/// A density given as a table (x_i, p_i), linear between the points, zero
/// outside; normalised and rescaled to mean 1. The quantile is exact for
/// the piecewise-linear density.
class TabulatedDistribution final : public ForceDistribution
{
public:
  TabulatedDistribution(std::vector<double> x, std::vector<double> p);
  double pdf(double f) const override;
  double cdf(double f) const override;
  double quantile(double u) const override;
  std::string name() const override { return "tabulated"; }

private:
  std::vector<double> x_, p_, c_; ///< rescaled abscissae, density, CDF
};

/// The empirical distribution of a set of samples (e.g. contact forces from
/// DEM): quantile by linear interpolation between order statistics,
/// rescaled so that its mean is 1.
class EmpiricalDistribution final : public ForceDistribution
{
public:
  explicit EmpiricalDistribution(std::vector<double> samples);
  double pdf(double f) const override;
  double cdf(double f) const override;
  double quantile(double u) const override;
  std::string name() const override { return "empirical"; }

private:
  std::vector<double> q_; ///< order statistics at u_k = k/(n-1), mean 1
};

} // namespace granular::dem
