// The 2D solver's transient driver: PETSc TS on the implicit DAE
// M(x) x' + R(x) = 0 (R the steady residual).
#include "fv/flow2d.h"

#include "core/context.h"
#include "core/error.h"

#include <cmath>
#include <string>
#include <utility>

namespace granular::fv
{

PetscErrorCode FlowSolver2D::form_ifunction(TS ts, PetscReal, Vec X, Vec Xdot, Vec F, void* ctx)
{
  auto* self = static_cast<FlowSolver2D*>(ctx);
  self->xdot_ = Xdot;
  PetscErrorCode ierr = 0;
  try
  {
    self->evaluate(X, F);
  }
  catch (const core::PETScError& e)
  {
    ierr = e.code();
  }
  catch (const std::exception& e)
  {
    // A law refused a state mid-step: a domain error, so that Newton's
    // line search backs off (and the step fails cleanly if it cannot).
    self->domain_error_ = e.what();
    SNES snes;
    if (TSGetSNES(ts, &snes) == 0)
      SNESSetFunctionDomainError(snes);
  }
  self->xdot_ = nullptr;
  return ierr;
}

PetscErrorCode FlowSolver2D::step_monitor(TS, PetscInt step, PetscReal t, Vec, void* ctx)
{
  auto* self = static_cast<FlowSolver2D*>(ctx);
  if (!self->on_step_ || !*self->on_step_ || step == 0)
    return 0;
  try
  {
    (*self->on_step_)(t, static_cast<int>(step));
  }
  catch (...)
  {
    // Not through PETSc's C frames: kept, the run stopped, rethrown by advance().
    self->on_step_error_ = std::current_exception();
    return PETSC_ERR_USER;
  }
  return 0;
}

FlowSolveReport FlowSolver2D::step(double dt) { return advance(dt, dt, "beuler"); }

FlowSolveReport FlowSolver2D::advance(double duration, double dt, const std::string& method,
                                      const std::function<void(double, int)>& on_step)
{
  core::require(duration > 0.0 && std::isfinite(duration), "duration", duration, "(0, inf) s");
  core::require(dt > 0.0 && std::isfinite(dt), "dt", dt, "(0, inf) s");
  if (!problem_.temperature.enabled)
    core::require(problem_.density > 0.0 && std::isfinite(problem_.density), "density", problem_.density,
                  "(0, inf) kg/m^3 for a transient");
  if (!ts_)
  {
    GRANULAR_PETSC_CHECK(TSCreate(comm_, ts_.out()));
    GRANULAR_PETSC_CHECK(TSSetOptionsPrefix(ts_, prefix_.c_str()));
    // A clone of the grid's DM: the DM stores its solver's nonlinear
    // function, and TS's would replace the steady solver's on a shared one.
    GRANULAR_PETSC_CHECK(DMClone(da_, da_ts_.out()));
    GRANULAR_PETSC_CHECK(TSSetDM(ts_, da_ts_));
    GRANULAR_PETSC_CHECK(TSSetProblemType(ts_, TS_NONLINEAR));
    GRANULAR_PETSC_CHECK(TSSetEquationType(ts_, TS_EQ_DAE_IMPLICIT_INDEX2));
    GRANULAR_PETSC_CHECK(TSSetIFunction(ts_, R_, &FlowSolver2D::form_ifunction, this));
    SNES snes;
    GRANULAR_PETSC_CHECK(TSGetSNES(ts_, &snes));
    // The Jacobian of TS's own nonlinear function (dF/dX + shift
    // dF/dXdot), into a matrix of its own: with coloured differences the
    // colouring context is kept on the matrix, and one shared with the
    // steady solver would differentiate the wrong function.
    Jts_.reset(create_newton_matrix(da_ts_));
    if (exact_jacobian_)
      GRANULAR_PETSC_CHECK(TSSetIJacobian(ts_, Jts_, Jts_, &FlowSolver2D::form_ijacobian, this));
    else
      GRANULAR_PETSC_CHECK(SNESSetJacobian(snes, Jts_, Jts_, SNESComputeJacobianDefaultColor, nullptr));
    configure_newton(snes, false);
    TSAdapt adapt;
    GRANULAR_PETSC_CHECK(TSGetAdapt(ts_, &adapt));
    GRANULAR_PETSC_CHECK(TSAdaptSetType(adapt, TSADAPTNONE));
    // A failed step is reported (and the state restored), not a PETSc error.
    GRANULAR_PETSC_CHECK(TSSetErrorIfStepFails(ts_, PETSC_FALSE));
    GRANULAR_PETSC_CHECK(TSSetExactFinalTime(ts_, TS_EXACTFINALTIME_MATCHSTEP));
    GRANULAR_PETSC_CHECK(TSMonitorSet(ts_, &FlowSolver2D::step_monitor, this, nullptr));
  }
  const FactorisationGuard release{this};
  GRANULAR_PETSC_CHECK(TSSetType(ts_, method.c_str()));
  if (method == TSBDF)
    GRANULAR_PETSC_CHECK(TSBDFSetOrder(ts_, 2));
  GRANULAR_PETSC_CHECK(TSSetTime(ts_, time_));
  GRANULAR_PETSC_CHECK(TSSetMaxTime(ts_, time_ + duration));
  GRANULAR_PETSC_CHECK(TSSetTimeStep(ts_, dt));
  GRANULAR_PETSC_CHECK(TSSetStepNumber(ts_, 0));
  GRANULAR_PETSC_CHECK(TSSetMaxSteps(ts_, 1000000000));
  GRANULAR_PETSC_CHECK(TSSetFromOptions(ts_));
  {
    // Fixed steps: a Newton failure ends the run (the caller chooses the
    // steps: a silent halving would make the steps, hence the answer,
    // depend on where Newton gave up). Under an adaptor it rejects the
    // step and retries a shorter one, as the adaptor would.
    TSAdapt adapt;
    TSAdaptType type;
    GRANULAR_PETSC_CHECK(TSGetAdapt(ts_, &adapt));
    GRANULAR_PETSC_CHECK(TSAdaptGetType(adapt, &type));
    const bool fixed = type && std::string(type) == TSADAPTNONE;
    PetscBool chosen = PETSC_FALSE;
    GRANULAR_PETSC_CHECK(PetscOptionsHasName(nullptr, prefix_.c_str(), "-ts_max_snes_failures", &chosen));
    if (!chosen)
      GRANULAR_PETSC_CHECK(TSSetMaxSNESFailures(ts_, fixed ? 1 : -1));
  }
  // The user's choice of type may replace ours; the run starts afresh
  // (multistep history, step counters) from the current state.
  GRANULAR_PETSC_CHECK(TSRestartStep(ts_));

  FlowSolveReport rep;
  const double t0 = MPI_Wtime();
  GRANULAR_PETSC_CHECK(VecCopy(X_, Xprev_));
  domain_error_.clear();
  on_step_ = &on_step;
  on_step_error_ = nullptr;
  const PetscErrorCode ierr = TSSolve(ts_, X_);
  on_step_ = nullptr;
  if (on_step_error_)
  {
    // The caller's monitor stopped the run (e.g. an interrupt): back to
    // the start, as after a failure, and its exception on.
    SNES snes;
    GRANULAR_PETSC_CHECK(TSGetSNES(ts_, &snes));
    reset_preconditioner(snes);
    GRANULAR_PETSC_CHECK(VecCopy(Xprev_, X_));
    std::rethrow_exception(std::exchange(on_step_error_, nullptr));
  }
  TSConvergedReason reason = TS_DIVERGED_NONLINEAR_SOLVE;
  if (ierr == 0)
    GRANULAR_PETSC_CHECK(TSGetConvergedReason(ts_, &reason));
  PetscInt steps = 0, rejected = 0, its = 0, lits = 0;
  PetscReal t_end = time_;
  TSGetStepNumber(ts_, &steps);
  TSGetStepRejections(ts_, &rejected);
  TSGetSNESIterations(ts_, &its);
  TSGetKSPIterations(ts_, &lits);
  TSGetTime(ts_, &t_end);
  rep.time_steps = static_cast<int>(steps), rep.rejected_steps = static_cast<int>(rejected);
  rep.newton_iterations = static_cast<int>(its), rep.linear_iterations = static_cast<int>(lits);
  rep.reason = ierr == 0 ? TSConvergedReasons[reason] : "TSSolve stopped: " + core::petsc_error_text(ierr);
  if (!domain_error_.empty())
    rep.reason += " (last refused state: " + domain_error_ + ")";
  PetscReal n = 0.0;
  if (ierr == 0)
    GRANULAR_PETSC_CHECK(VecNorm(X_, NORM_INFINITY, &n));
  rep.converged = ierr == 0 && reason > 0 && std::isfinite(n);
  rep.time = MPI_Wtime() - t0;
  if (!rep.converged)
  {
    // A failed factorisation leaves the preconditioner in its error state
    // (see newton()): the next advance starts from a fresh one.
    SNES snes;
    GRANULAR_PETSC_CHECK(TSGetSNES(ts_, &snes));
    reset_preconditioner(snes);
    GRANULAR_PETSC_CHECK(VecCopy(Xprev_, X_));
    throw core::SolverError("2D flow: the transient (" + method + ", dt " + core::fmt(dt) +
                            " s) failed at t = " + core::fmt(t_end) + " s, " + core::fmt(t_end - time_) +
                            " s into the " + core::fmt(duration) + " s asked for (" + rep.reason + ", " +
                            std::to_string(steps) + " steps, " + std::to_string(its) +
                            " Newton iterations); the state is left at the start: try a shorter step");
  }
  time_ += duration;
  rep.simulated_time = time_;
  // The end state's steady residual, for the report.
  rep.residual_norm = residual_norm();
  return rep;
}

} // namespace granular::fv
