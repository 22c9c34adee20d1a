#include "fv/banded_newton.h"

#include "core/error.h"
#include "core/sundials.h"

#include <kinsol/kinsol.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>

namespace granular::fv
{
using core::check_sundials;
using core::fmt;

namespace
{
struct Context
{
  const BandedNewton::Residual* F;
};

int kinsol_residual(N_Vector x, N_Vector f, void* data)
{
  const auto* ctx = static_cast<const Context*>(data);
  try
  {
    const int r = (*ctx->F)(N_VGetArrayPointer(x), N_VGetArrayPointer(f));
    if (r != 0)
      return r;
    // A non-finite residual means the trial step left the domain: report
    // it as recoverable so that KINSOL shortens the step.
    const double* fv = N_VGetArrayPointer(f);
    for (sunindextype i = 0; i < N_VGetLength(f); ++i)
      if (!std::isfinite(fv[i]))
        return 1;
    return 0;
  }
  catch (const core::InvalidArgument&)
  {
    return 1; // a law's domain left by a trial step: recoverable
  }
  catch (...)
  {
    return -1; // exceptions must not cross the C library
  }
}

std::string flag_name(int flag)
{
  char* name = KINGetReturnFlagName(flag);
  std::string s = name ? name : "unknown";
  std::free(name);
  return s;
}

std::string reason(int flag)
{
  switch (flag)
  {
  case KIN_LINESEARCH_NONCONV: return "the line search could not reduce the residual";
  case KIN_MAXITER_REACHED: return "the iteration limit was reached";
  case KIN_MXNEWT_5X_EXCEEDED:
    return "five consecutive steps hit the maximum step length (the iteration diverges)";
  case KIN_LINESEARCH_BCFAIL: return "the line search could not satisfy the sufficient-decrease condition";
  case KIN_LINSOLV_NO_RECOVERY:
  case KIN_LSETUP_FAIL:
  case KIN_LSOLVE_FAIL: return "the banded linear solve failed (singular Jacobian)";
  case KIN_SYSFUNC_FAIL: return "the residual could not be evaluated";
  case KIN_REPTD_SYSFUNC_ERR: return "the residual kept failing (the iterate left the domain)";
  default: return "KINSOL stopped";
  }
}
} // namespace

BandedNewton::BandedNewton(int n, int mu, int ml, Residual F, NewtonOptions options)
    : n_(n), mu_(mu), ml_(ml), F_(std::move(F)), opt_(options)
{
  core::require(n >= 1, "n", n, "[1, inf)");
  core::require(mu >= 0 && mu < std::max(n, 1), "upper_bandwidth", mu, "[0, n)");
  core::require(ml >= 0 && ml < std::max(n, 1), "lower_bandwidth", ml, "[0, n)");
  core::require(opt_.residual_tolerance > 0.0, "residual_tolerance", opt_.residual_tolerance, "(0, inf)");
  core::require(opt_.max_iterations >= 1, "max_iterations", opt_.max_iterations, "[1, inf)");
}

NewtonStatistics BandedNewton::solve(std::vector<double>& x) const
{
  if (static_cast<int>(x.size()) != n_)
    throw core::InvalidArgument("BandedNewton: the initial guess has " + std::to_string(x.size()) +
                                " entries, the system " + std::to_string(n_));
  core::SundialsContext sun;
  using VecPtr = std::unique_ptr<_generic_N_Vector, void (*)(N_Vector)>;
  VecPtr u(N_VMake_Serial(n_, x.data(), sun), N_VDestroy);
  VecPtr scale(N_VNew_Serial(n_, sun), N_VDestroy);
  N_VConst(1.0, scale.get());
  std::unique_ptr<_generic_SUNMatrix, void (*)(SUNMatrix)> J(SUNBandMatrix(n_, mu_, ml_, sun), SUNMatDestroy);
  std::unique_ptr<_generic_SUNLinearSolver, int (*)(SUNLinearSolver)> LS(
      SUNLinSol_Band(u.get(), J.get(), sun), SUNLinSolFree);
  void* kin = KINCreate(sun);
  struct Free
  {
    void operator()(void* k) const { KINFree(&k); }
  };
  std::unique_ptr<void, Free> guard(kin);
  KINSetErrHandlerFn(kin, core::record_sundials_message, nullptr);
  Context ctx{&F_};
  auto check = [&](int flag, const char* call) { check_sundials(flag, call, flag_name(flag)); };
  check(KINInit(kin, kinsol_residual, u.get()), "KINInit");
  check(KINSetUserData(kin, &ctx), "KINSetUserData");
  check(KINSetLinearSolver(kin, LS.get(), J.get()), "KINSetLinearSolver");
  check(KINSetFuncNormTol(kin, opt_.residual_tolerance), "KINSetFuncNormTol");
  check(KINSetScaledStepTol(kin, opt_.step_tolerance), "KINSetScaledStepTol");
  check(KINSetNumMaxIters(kin, opt_.max_iterations), "KINSetNumMaxIters");
  check(KINSetMaxSetupCalls(kin, 1), "KINSetMaxSetupCalls"); // exact Newton
  // KINSOL bounds each step by 1000 |x0|, which truncates every step from a
  // zero initial guess; bound it by the problem size instead (the line
  // search still guards each step).
  double x0_max = 1.0;
  for (double v : x)
    x0_max = std::max(x0_max, std::abs(v));
  check(KINSetMaxNewtonStep(kin, 1e4 * std::sqrt(static_cast<double>(n_)) * x0_max), "KINSetMaxNewtonStep");
  const int flag =
      KINSol(kin, u.get(), opt_.line_search ? KIN_LINESEARCH : KIN_NONE, scale.get(), scale.get());
  NewtonStatistics st;
  KINGetNumNonlinSolvIters(kin, &st.iterations);
  KINGetNumFuncEvals(kin, &st.residual_evaluations);
  KINGetFuncNorm(kin, &st.residual_norm);
  st.flag = flag;
  st.flag_name = flag_name(flag);
  const double acceptable =
      opt_.acceptable_residual > 0.0 ? opt_.acceptable_residual : 100.0 * opt_.residual_tolerance;
  if (flag == KIN_LINESEARCH_NONCONV && st.residual_norm <= acceptable)
    return st; // converged to round-off: the line search cannot improve further
  if (flag < 0)
  {
    // Where the residual is largest at the last iterate.
    std::vector<double> f(n_);
    std::string where;
    if (F_(x.data(), f.data()) == 0)
    {
      const auto it =
          std::max_element(f.begin(), f.end(), [](double a, double b) { return std::abs(a) < std::abs(b); });
      where = "; largest residual " + fmt(*it) + " at unknown " +
              std::to_string(static_cast<int>(it - f.begin())) + " of " + std::to_string(n_);
    }
    throw core::SolverError("Newton (KINSOL) failed: " + reason(flag) + " [" + st.flag_name + "] after " +
                            std::to_string(st.iterations) + " iterations, residual norm " +
                            fmt(st.residual_norm) + where);
  }
  return st;
}

} // namespace granular::fv
