// Newton's method with a banded Jacobian for the 1D steady problems
// (SUNDIALS KINSOL with a band matrix and band LU; the Jacobian by KINSOL's
// banded difference quotients, which cost mu + ml + 1 residual evaluations).
// A failure raises SolverError with KINSOL's reason, the iterations, the
// residual norm and where the residual is largest; the last iterate is
// left in x.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace granular::fv
{

struct NewtonOptions
{
  double residual_tolerance = 1e-10; ///< scaled max-norm of F at convergence
  /// A line search that stalls at round-off with the residual below this
  /// (default 100 residual_tolerance) is accepted as converged.
  double acceptable_residual = 0.0;
  double step_tolerance = 1e-13; ///< scaled step length at stagnation
  int max_iterations = 200;
  bool line_search = true;
  /// Pseudo-transient steps allowed after a failed Newton solve (the
  /// steady solvers of fv/pseudo_transient.h); 0: Newton alone.
  int max_continuation_steps = 400;
};

struct NewtonStatistics
{
  long iterations = 0;
  long residual_evaluations = 0;
  double residual_norm = 0.0;
  int flag = 0;
  std::string flag_name;
};

class BandedNewton
{
public:
  /// F(x, f) fills f = F(x); returns 0 on success, > 0 for a recoverable
  /// failure (e.g. x outside the domain: the step is shortened), < 0 to stop.
  using Residual = std::function<int(const double* x, double* f)>;

  BandedNewton(int n, int upper_bandwidth, int lower_bandwidth, Residual F, NewtonOptions options = {});

  /// Solves F(x) = 0 from the initial guess in x; x holds the result (or
  /// the last iterate when it throws).
  NewtonStatistics solve(std::vector<double>& x) const;

  int size() const { return n_; }

private:
  int n_, mu_, ml_;
  Residual F_;
  NewtonOptions opt_;
};

} // namespace granular::fv
