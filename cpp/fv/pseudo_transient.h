// Steady solves that fall back on pseudo-transient continuation: Newton
// from the initial guess; if it fails, march the problem in pseudo-time
// from that guess with growing backward-Euler steps (switched evolution
// relaxation: the step grows as the steady residual falls), then finish
// with Newton on the steady problem. The state reached is the one the
// initial guess relaxes to, not an arbitrary root.
#pragma once

#include "fv/banded_newton.h"

#include <functional>
#include <string>
#include <vector>

namespace granular::fv
{

/// F(x, f, x_old, dt): the steady residual when x_old is null, otherwise
/// with the pseudo-time term of a backward-Euler step of length dt from
/// x_old. Returns 0, or > 0 for a recoverable failure (as BandedNewton).
using PseudoTimeResidual = std::function<int(const double* x, double* f, const double* x_old, double dt)>;

struct SteadySolveStatistics
{
  long newton_iterations = 0, residual_evaluations = 0;
  int continuation_steps = 0; ///< pseudo-time steps (0: Newton converged directly)
};

/// Solves the steady problem from the guess in x (banded, bandwidths mu and
/// ml); time_scale sets the pseudo-time steps (the first is 1e-6 of it).
/// At most options.max_continuation_steps pseudo-time steps (0: Newton
/// alone). Throws SolverError naming `what`, with the direct and the
/// continuation failures; x then holds the last iterate.
SteadySolveStatistics solve_steady(int n, int mu, int ml, const PseudoTimeResidual& F, std::vector<double>& x,
                                   const NewtonOptions& options, double time_scale, const std::string& what);

} // namespace granular::fv
