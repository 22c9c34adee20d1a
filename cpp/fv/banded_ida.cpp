#include "fv/banded_ida.h"

#include "core/error.h"
#include "core/sundials.h"

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include <cmath>
#include <cstdlib>
#include <memory>

namespace granular::fv
{
using core::fmt;

namespace
{
struct Context
{
  const BandedIDA::Residual* F;
};

int ida_residual(double t, N_Vector y, N_Vector yp, N_Vector r, void* data)
{
  const auto* ctx = static_cast<const Context*>(data);
  try
  {
    const int flag = (*ctx->F)(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), N_VGetArrayPointer(r));
    if (flag != 0)
      return flag;
    const double* rv = N_VGetArrayPointer(r);
    for (sunindextype i = 0; i < N_VGetLength(r); ++i)
      if (!std::isfinite(rv[i]))
        return 1; // the trial state left the domain: IDA retries a smaller step
    return 0;
  }
  catch (const core::InvalidArgument&)
  {
    return 1;
  }
  catch (...)
  {
    return -1; // exceptions must not cross the C library
  }
}

std::string flag_name(int flag)
{
  char* name = IDAGetReturnFlagName(flag);
  std::string s = name ? name : "unknown";
  std::free(name);
  return s;
}

std::string reason(int flag)
{
  switch (flag)
  {
  case IDA_TOO_MUCH_WORK: return "the step limit was reached before the output time";
  case IDA_ERR_FAIL: return "the error test failed repeatedly (the step size collapsed)";
  case IDA_CONV_FAIL: return "the Newton iteration failed to converge repeatedly";
  case IDA_REP_RES_ERR: return "the residual kept failing (the state left the domain)";
  case IDA_LSETUP_FAIL:
  case IDA_LSOLVE_FAIL: return "the banded linear solve failed";
  case IDA_NO_RECOVERY: return "a recoverable residual failure could not be recovered";
  case IDA_FIRST_RES_FAIL: return "the residual failed at the initial state";
  default: return "IDA stopped";
  }
}
} // namespace

BandedIDA::BandedIDA(int n, int mu, int ml, Residual F, TimeIntegrationOptions options)
    : n_(n), mu_(mu), ml_(ml), F_(std::move(F)), opt_(options)
{
  core::require(n >= 1, "n", n, "[1, inf)");
  core::require(mu >= 0 && mu < n, "upper_bandwidth", mu, "[0, n)");
  core::require(ml >= 0 && ml < n, "lower_bandwidth", ml, "[0, n)");
  core::require(opt_.relative_tolerance > 0.0 && opt_.relative_tolerance < 1.0, "relative_tolerance",
                opt_.relative_tolerance, "(0, 1)");
  core::require(opt_.absolute_tolerance > 0.0, "absolute_tolerance", opt_.absolute_tolerance, "(0, inf)");
  core::require(opt_.max_steps >= 1, "max_steps", opt_.max_steps, "[1, inf)");
}

double BandedIDA::integrate(double t0, std::vector<double>& y, const std::vector<double>& times,
                            const Monitor& monitor, TimeIntegrationStatistics* statistics) const
{
  if (static_cast<int>(y.size()) != n_)
    throw core::InvalidArgument("BandedIDA: the initial state has " + std::to_string(y.size()) +
                                " entries, the system " + std::to_string(n_));
  for (std::size_t i = 0; i < times.size(); ++i)
    if (!(times[i] > (i == 0 ? t0 : times[i - 1])))
      throw core::InvalidArgument("BandedIDA: output times must increase from t0 = " + fmt(t0));
  if (times.empty())
    return t0;
  core::SundialsContext sun;
  using VecPtr = std::unique_ptr<_generic_N_Vector, void (*)(N_Vector)>;
  VecPtr yy(N_VNew_Serial(n_, sun), N_VDestroy), yp(N_VNew_Serial(n_, sun), N_VDestroy),
      id(N_VNew_Serial(n_, sun), N_VDestroy);
  std::copy(y.begin(), y.end(), N_VGetArrayPointer(yy.get()));
  N_VConst(0.0, yp.get());
  N_VConst(1.0, id.get());
  if (opt_.diagonal_mass)
  {
    // r = a y' + b(y) row by row: b from y' = 0, a from y' = 1.
    std::vector<double> zero(n_, 0.0), one(n_, 1.0), b(n_), ab(n_);
    if (F_(t0, y.data(), zero.data(), b.data()) != 0 || F_(t0, y.data(), one.data(), ab.data()) != 0)
      throw core::SolverError("time integration: the residual failed at the initial state");
    double* ypv = N_VGetArrayPointer(yp.get());
    for (int i = 0; i < n_; ++i)
    {
      const double a = ab[i] - b[i];
      if (!(a != 0.0) || !std::isfinite(b[i]))
        throw core::SolverError("time integration: the residual of unknown " + std::to_string(i) +
                                " does not depend on its rate at the initial state");
      ypv[i] = -b[i] / a;
    }
  }
  std::unique_ptr<_generic_SUNMatrix, void (*)(SUNMatrix)> J(SUNBandMatrix(n_, mu_, ml_, sun), SUNMatDestroy);
  std::unique_ptr<_generic_SUNLinearSolver, int (*)(SUNLinearSolver)> LS(
      SUNLinSol_Band(yy.get(), J.get(), sun), SUNLinSolFree);
  void* ida = IDACreate(sun);
  struct Free
  {
    void operator()(void* m) const { IDAFree(&m); }
  };
  std::unique_ptr<void, Free> guard(ida);
  IDASetErrHandlerFn(ida, core::record_sundials_message, nullptr);
  Context ctx{&F_};
  auto check = [&](int flag, const char* call) { core::check_sundials(flag, call, flag_name(flag)); };
  check(IDAInit(ida, ida_residual, t0, yy.get(), yp.get()), "IDAInit");
  check(IDASStolerances(ida, opt_.relative_tolerance, opt_.absolute_tolerance), "IDASStolerances");
  check(IDASetUserData(ida, &ctx), "IDASetUserData");
  check(IDASetLinearSolver(ida, LS.get(), J.get()), "IDASetLinearSolver");
  check(IDASetId(ida, id.get()), "IDASetId");
  if (opt_.initial_step > 0.0)
    check(IDASetInitStep(ida, opt_.initial_step), "IDASetInitStep");
  if (opt_.max_step > 0.0)
    check(IDASetMaxStep(ida, opt_.max_step), "IDASetMaxStep");
  check(IDASetMaxNumSteps(ida, opt_.max_steps), "IDASetMaxNumSteps");
  if (!opt_.diagonal_mass)
  {
    // All unknowns are differential: y' follows from y.
    check(IDACalcIC(ida, IDA_YA_YDP_INIT, times.front()), "IDACalcIC");
    check(IDAGetConsistentIC(ida, yy.get(), yp.get()), "IDAGetConsistentIC");
  }

  auto collect = [&] {
    if (!statistics)
      return;
    IDAGetNumSteps(ida, &statistics->steps);
    IDAGetNumResEvals(ida, &statistics->residual_evaluations);
    IDAGetNumJacEvals(ida, &statistics->jacobian_evaluations);
    IDAGetNumNonlinSolvIters(ida, &statistics->nonlinear_iterations);
    IDAGetNumErrTestFails(ida, &statistics->error_test_failures);
    IDAGetNumNonlinSolvConvFails(ida, &statistics->convergence_failures);
    IDAGetLastOrder(ida, &statistics->last_order);
    IDAGetLastStep(ida, &statistics->last_step);
  };
  double t = t0;
  const double* state = N_VGetArrayPointer(yy.get());
  for (double tout : times)
  {
    double tret = t;
    const int flag = IDASolve(ida, tout, &tret, yy.get(), yp.get(), IDA_NORMAL);
    if (flag < 0)
    {
      // Keep the last state IDA accepted.
      IDAGetCurrentTime(ida, &tret);
      std::copy(state, state + n_, y.begin());
      collect();
      throw core::SolverError("time integration (IDA) failed at t = " + fmt(tret) + " on the way to " +
                              fmt(tout) + ": " + reason(flag) + " [" + flag_name(flag) +
                              "]: " + core::last_sundials_message());
    }
    t = tret;
    std::copy(state, state + n_, y.begin());
    if (monitor && !monitor(t, state, N_VGetArrayPointer(yp.get())))
      break;
  }
  collect();
  return t;
}

} // namespace granular::fv
