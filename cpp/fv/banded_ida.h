// Implicit time integration of the 1D transient problems with SUNDIALS IDA
// (variable-order BDF) and a banded Jacobian (band LU; the Jacobian by
// IDA's banded difference quotients). The problems are written as
// residuals F(t, y, y') = 0, so that differential and algebraic unknowns
// mix freely. A failure raises SolverError with IDA's reason and the time
// reached; the last accepted state stays available.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace granular::fv
{

struct TimeIntegrationOptions
{
  double relative_tolerance = 1e-6;
  double absolute_tolerance = 1e-10; ///< on the (scaled) unknowns
  double initial_step = 0.0;         ///< 0: IDA's choice
  double max_step = 0.0;             ///< 0: unbounded
  long max_steps = 200000;           ///< per output interval
  /// Each residual row depends on its own y' only, linearly (M y' = g(y)
  /// with M diagonal): y'(t0) is then computed directly, not by IDACalcIC.
  bool diagonal_mass = false;
};

struct TimeIntegrationStatistics
{
  long steps = 0, residual_evaluations = 0, jacobian_evaluations = 0;
  long nonlinear_iterations = 0, error_test_failures = 0, convergence_failures = 0;
  int last_order = 0;
  double last_step = 0.0;
};

class BandedIDA
{
public:
  /// F(t, y, yp, r) fills r; returns 0 on success, > 0 for a recoverable
  /// failure (IDA retries with a smaller step), < 0 to stop.
  using Residual = std::function<int(double t, const double* y, const double* yp, double* r)>;
  /// Called after each output time with (t, y, yp); returns false to stop
  /// the integration there (e.g. a flow that has stopped or runs away).
  using Monitor = std::function<bool(double t, const double* y, const double* yp)>;

  BandedIDA(int n, int upper_bandwidth, int lower_bandwidth, Residual F, TimeIntegrationOptions options = {});

  /// Integrates from (t0, y) to each of the increasing output times, y'
  /// made consistent at t0 (all unknowns differential: y' from y). On return y holds the state at the last
  /// time reached; the return value is that time.
  double integrate(double t0, std::vector<double>& y, const std::vector<double>& output_times,
                   const Monitor& monitor, TimeIntegrationStatistics* statistics = nullptr) const;

private:
  int n_, mu_, ml_;
  Residual F_;
  TimeIntegrationOptions opt_;
};

} // namespace granular::fv
