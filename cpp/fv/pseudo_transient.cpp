#include "fv/pseudo_transient.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>

namespace granular::fv
{

SteadySolveStatistics solve_steady(int n, int mu, int ml, const PseudoTimeResidual& F, std::vector<double>& x,
                                   const NewtonOptions& options, double time_scale, const std::string& what)
{
  const int max_steps = options.max_continuation_steps;
  core::require(max_steps >= 0, "max_continuation_steps", max_steps, "[0, inf)");
  core::require(std::isfinite(time_scale) && time_scale > 0.0, "time_scale", time_scale, "(0, inf)");
  SteadySolveStatistics out;
  auto newton_solve = [&](std::vector<double>& y, const double* old, double dt) {
    BandedNewton newton(
        n, mu, ml, [&](const double* a, double* f) { return F(a, f, old, dt); }, options);
    const NewtonStatistics st = newton.solve(y);
    out.newton_iterations += st.iterations;
    out.residual_evaluations += st.residual_evaluations;
  };
  const std::vector<double> guess = x;
  try
  {
    newton_solve(x, nullptr, 0.0);
    return out;
  }
  catch (const core::SolverError& first)
  {
    if (max_steps == 0)
      throw core::SolverError(what + ": Newton failed (no continuation allowed): " + first.what());
    x = guess;
    double dt = 1e-6 * time_scale;
    std::vector<double> f(n), old(n);
    auto steady_norm = [&](const std::vector<double>& y) {
      if (F(y.data(), f.data(), nullptr, 0.0) != 0)
        return HUGE_VAL;
      double m = 0.0;
      for (double v : f)
        m = std::max(m, std::abs(v));
      return m;
    };
    double norm_prev = steady_norm(x);
    int steps = 0;
    std::string last_error = first.what();
    for (; steps < max_steps; ++steps)
    {
      old = x;
      std::vector<double> trial = x;
      try
      {
        newton_solve(trial, old.data(), dt);
      }
      catch (const core::SolverError& e)
      {
        last_error = e.what();
        dt *= 0.25;
        if (dt < 1e-14 * time_scale)
          break;
        continue;
      }
      x = trial;
      const double norm = steady_norm(x);
      dt *= std::clamp(norm_prev / std::max(norm, 1e-300), 1.2, 10.0);
      norm_prev = norm;
      if (dt > 1e6 * time_scale || norm < 1e-3)
      {
        try
        {
          std::vector<double> fin = x;
          newton_solve(fin, nullptr, 0.0);
          x = fin;
          out.continuation_steps = steps + 1;
          return out;
        }
        catch (const core::SolverError& e)
        {
          last_error = e.what();
          if (dt > 1e9 * time_scale)
            break;
        }
      }
    }
    out.continuation_steps = steps;
    throw core::SolverError(what + ": no steady state reached. Direct Newton: " + first.what() +
                            ". Pseudo-transient continuation (" + std::to_string(steps) +
                            " steps): " + last_error);
  }
}

} // namespace granular::fv
