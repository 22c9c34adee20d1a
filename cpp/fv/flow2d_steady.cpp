// The 2D solver's steady driver: Newton (SNES), then pseudo-transient
// continuation from the last good state if Newton fails.
#include "fv/flow2d.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace granular::fv
{

FlowSolver2D::Attempt FlowSolver2D::newton()
{
  if (!fieldsplit_)
    return newton_once();
  // The block preconditioner can fail where LU does not (a Krylov solve
  // that does not reach its tolerance in its iterations): then LU, from
  // the same start, for this solve and the later ones of this solver.
  core::PetscHandle<Vec, VecDestroy> start;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, start.out()));
  GRANULAR_PETSC_CHECK(VecCopy(X_, start));
  Attempt a = newton_once();
  if (a.converged || !a.linear_solve_failed)
    return a;
  GRANULAR_PETSC_CHECK(VecCopy(start, X_));
  fall_back_to_lu();
  Attempt b = newton_once();
  b.its += a.its, b.lits += a.lits;
  return b;
}

FlowSolver2D::Attempt FlowSolver2D::newton_once()
{
  Attempt a;
  domain_error_.clear();
  const PetscErrorCode ierr = SNESSolve(snes_, nullptr, X_);
  SNESConvergedReason reason = SNES_DIVERGED_FUNCTION_DOMAIN;
  if (ierr == 0)
    GRANULAR_PETSC_CHECK(SNESGetConvergedReason(snes_, &reason));
  PetscInt its = 0, lits = 0;
  SNESGetIterationNumber(snes_, &its);
  SNESGetLinearSolveIterations(snes_, &lits);
  a.its = its, a.lits = lits;
  a.reason = ierr == 0 ? SNESConvergedReasons[reason] : "SNESSolve stopped: " + core::petsc_error_text(ierr);
  if (!domain_error_.empty())
    a.reason += " (last refused state: " + domain_error_ + ")";
  a.converged = ierr == 0 && reason > 0;
  a.linear_solve_failed = ierr == 0 && reason == SNES_DIVERGED_LINEAR_SOLVE;
  if (!a.converged)
  {
    // A failed factorisation (DIVERGED_LINEAR_SOLVE: MUMPS out of room or
    // on a zero pivot) leaves the preconditioner in its error state, and
    // every later solve would stop at once with a PETSc error: start the
    // next attempt from a fresh one.
    reset_preconditioner(snes_);
  }
  return a;
}

double FlowSolver2D::residual_norm()
{
  const double dt = ptc_dt_;
  ptc_dt_ = 0.0;
  evaluate(X_, R_);
  ptc_dt_ = dt;
  PetscReal n = 0.0;
  GRANULAR_PETSC_CHECK(VecNorm(R_, NORM_2, &n));
  return n;
}

FlowSolveReport FlowSolver2D::solve(int pseudo_transient_steps)
{
  const FactorisationGuard release{this};
  FlowSolveReport rep;
  const double t0 = MPI_Wtime();
  core::PetscHandle<Vec, VecDestroy> good;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, good.out()));
  GRANULAR_PETSC_CHECK(VecCopy(X_, good));
  rep.initial_residual_norm = residual_norm();
  Attempt a = newton();
  rep.newton_iterations = a.its, rep.linear_iterations = a.lits, rep.reason = a.reason;
  bool ok = a.converged && std::isfinite(rep.residual_norm = residual_norm());

  PetscReal dt0 = 1e-2;
  PetscInt max_steps = 200;
  GRANULAR_PETSC_CHECK(PetscOptionsGetReal(nullptr, prefix_.c_str(), "-ptc_initial_dt", &dt0, nullptr));
  GRANULAR_PETSC_CHECK(PetscOptionsGetInt(nullptr, prefix_.c_str(), "-ptc_max_steps", &max_steps, nullptr));
  if (pseudo_transient_steps >= 0)
    max_steps = pseudo_transient_steps;
  if (!ok && max_steps > 0)
  {
    // Pseudo-transient continuation from the last good state.
    GRANULAR_PETSC_CHECK(VecCopy(good, X_));
    core::PetscHandle<Vec, VecDestroy> trial;
    GRANULAR_PETSC_CHECK(VecDuplicate(X_, trial.out()));
    double dt = dt0, fnorm = rep.initial_residual_norm;
    for (int step = 0; step < max_steps && !ok; ++step)
    {
      GRANULAR_PETSC_CHECK(VecCopy(X_, Xprev_));
      ptc_dt_ = dt;
      const Attempt p = newton();
      ptc_dt_ = 0.0;
      rep.newton_iterations += p.its, rep.linear_iterations += p.lits;
      ++rep.pseudo_transient_steps;
      const double fn = p.converged ? residual_norm() : NAN;
      if (!std::isfinite(fn))
      {
        GRANULAR_PETSC_CHECK(VecCopy(Xprev_, X_));
        dt *= 0.2;
        if (dt < 1e-10 * dt0)
          break;
        continue;
      }
      // Switched evolution relaxation: dt grows as the residual falls.
      dt *= std::clamp(fnorm / fn, 0.5, 10.0) * 1.2;
      fnorm = fn;
      if (step % 4 == 3 || dt > 1e4)
      {
        // Newton from here; back to the relaxed state if it fails.
        GRANULAR_PETSC_CHECK(VecCopy(X_, trial));
        const Attempt q = newton();
        rep.newton_iterations += q.its, rep.linear_iterations += q.lits;
        rep.reason = q.reason;
        ok = q.converged && std::isfinite(rep.residual_norm = residual_norm());
        if (!ok)
          GRANULAR_PETSC_CHECK(VecCopy(trial, X_));
      }
    }
  }
  if (!ok)
    rep.residual_norm = residual_norm();
  rep.time = MPI_Wtime() - t0;
  rep.linear_solver = linear_solver_name(snes_);
  if (lu_fallback_)
    rep.linear_solver += " (after fgmres-fieldsplit failed)";
  if (ok)
  {
    rep.converged = true;
    return rep;
  }
  const int its = rep.newton_iterations, lits = rep.linear_iterations;
  // Where the residual is largest, for the message (R_ holds the residual
  // of the failed iterate); then back to the last good state, carrying it.
  const std::vector<double> failed = state();
  std::vector<double> r = gather_natural(R_);
  GRANULAR_PETSC_CHECK(VecCopy(good, X_));
  std::ostringstream msg;
  msg << "2D flow: Newton did not converge (" << rep.reason << ") after " << its << " iterations and " << lits
      << " linear iterations";
  if (rep.pseudo_transient_steps > 0)
    msg << " (with " << rep.pseudo_transient_steps << " pseudo-transient steps)";
  msg << "; residual " << rep.residual_norm << " from " << rep.initial_residual_norm;
  const int nx = problem_.grid->nx();
  if (!r.empty())
  {
    std::size_t kmax = 0;
    for (std::size_t k = 1; k < r.size(); ++k)
      if (!(std::abs(r[k]) <= std::abs(r[kmax])))
        kmax = k;
    const int cell = static_cast<int>(kmax / dof_), comp = static_cast<int>(kmax % dof_);
    const int ci = cell % nx, cj = cell / nx;
    const Point2 c = problem_.grid->centroid(ci, cj);
    const char* eq[4] = {"x momentum", "y momentum", "continuity", "energy (ln theta)"};
    msg << "; largest residual in the " << eq[comp] << " of cell (" << ci << ", " << cj << ") at (" << c.x
        << ", " << c.y << ")";
  }
  msg << ". The state is left at the last converged one.";
  core::SolverError::Iterate it;
  const char* names[4] = {"u", "v", "p", "ln_theta"};
  for (int c = 0; c < dof_; ++c)
  {
    std::vector<double> field(failed.size() / dof_);
    for (std::size_t k = 0; k < field.size(); ++k)
      field[k] = failed[dof_ * k + c];
    it.emplace_back(names[c], std::move(field));
  }
  throw core::SolverError(msg.str(), std::move(it));
}

} // namespace granular::fv
