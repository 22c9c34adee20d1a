// Stochastic wall-friction model (MODELS 4, thesis ch. 4): one grain on a
// flat wall under a constant tangential force T' and a random normal force
// P'(t), piecewise linear between nodes spaced k apart (in units of the
// rearrangement time) whose values are i.i.d. draws of a ForceDistribution.
// Rescaled: dV'/dt' = T' - P' while sliding; stuck while V' = 0 and
// T' <= r P', r = mu_static/mu_dynamic >= 1 (r = 1: one Amontons
// coefficient). Within a segment the motion is quadratic in time and every
// stick or slip transition is a root found in closed form: the integration
// is exact, event by event, with no time step.
#pragma once

#include "dem_stochastic/force_distribution.h"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <vector>

namespace granular::dem
{

/// Time integrals accumulated over an interval of simulated time.
struct Integrals
{
  double time = 0.0;    ///< length of the interval
  double V = 0.0;       ///< int V dt
  double V2 = 0.0;      ///< int V^2 dt
  double stuck = 0.0;   ///< time spent stuck
  double impulse = 0.0; ///< int (T - P) dt over the sliding time
  long long events = 0; ///< stick and slip transitions
  void add(const Integrals& o)
  {
    time += o.time;
    V += o.V;
    V2 += o.V2;
    stuck += o.stuck;
    impulse += o.impulse;
    events += o.events;
  }
};

/// One grain's path through given force nodes.
struct PathResult
{
  Integrals totals;
  double V_end = 0.0;
  bool stuck_end = true;
};

/// Statistics of an ensemble run at one T'.
struct RunStatistics
{
  double T = 0.0;
  double V_mean = 0.0, V_mean_err = 0.0;
  double V2_mean = 0.0;
  double V_var = 0.0, V_var_err = 0.0;
  double stick_fraction = 0.0, stick_fraction_err = 0.0;
  double V_mean_first_half = 0.0, V_mean_second_half = 0.0;
  bool converged = false;                        ///< halves agree within 3 standard errors
  long long segments = 0;                        ///< force intervals integrated (all grains)
  long long events = 0;                          ///< stick/slip transitions (all grains)
  long long samples = 0;                         ///< independent block samples (grains x blocks)
  Eigen::ArrayXd block_V, block_V2, block_stuck; ///< per block sample
};

class StochasticWallModel
{
public:
  /// static_ratio = mu_static/mu_dynamic >= 1; node_spacing k > 0.
  StochasticWallModel(std::shared_ptr<const ForceDistribution> distribution, double static_ratio = 1.0,
                      double node_spacing = 1.0);

  /// Advances one grain through one segment with P going linearly from P0
  /// to P1; V and stuck are updated, integrals accumulated.
  void advance_segment(double T, double P0, double P1, double& V, bool& stuck, Integrals& acc) const;

  /// One grain through the given node values (node j at t = j k), starting
  /// from V0 (stuck if V0 == 0 and T <= r P(0)).
  PathResult integrate_path(double T, const std::vector<double>& nodes, double V0 = 0.0) const;

  /// An ensemble of `grains` independent grains over `duration` (simulated
  /// time after a burn-in of `burn_in`), statistics from `blocks` blocks per
  /// grain. Reproducible from (seed, stream).
  /// Inputs whose counts exceed max_samples block samples or
  /// max_segments force segments in all are refused (std::invalid_argument
  /// naming the parameter) before anything is allocated or run.
  RunStatistics run(double T, double duration, int grains, int blocks, double burn_in, std::uint64_t seed,
                    std::uint64_t stream) const;

  static constexpr long long max_samples = 50'000'000; ///< 1.2 GB of block statistics
  static constexpr double max_segments = 1e12;         ///< hours of integration

  const ForceDistribution& distribution() const { return *dist_; }
  double static_ratio() const { return r_; }
  double node_spacing() const { return k_; }

private:
  std::shared_ptr<const ForceDistribution> dist_;
  double r_, k_;
};

} // namespace granular::dem
