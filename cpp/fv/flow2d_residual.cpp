// The residual of the 2D flow solver: residual_kernel with double scalars.
#include "fv/flow2d_residual.h"

#include "core/error.h"

namespace granular::fv
{

void FlowSolver2D::evaluate(Vec X, Vec F, std::vector<double>* record, Side record_side) const
{
  Vec Xl;
  GRANULAR_PETSC_CHECK(DMGetLocalVector(da_, &Xl));
  GRANULAR_PETSC_CHECK(DMGlobalToLocalBegin(da_, X, INSERT_VALUES, Xl));
  GRANULAR_PETSC_CHECK(DMGlobalToLocalEnd(da_, X, INSERT_VALUES, Xl));
  PetscScalar*** x;
  PetscScalar*** f = nullptr;
  PetscScalar*** xprev = nullptr;
  PetscScalar*** xdot = nullptr; // owned cells of a global vector
  GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOFRead(da_, Xl, &x));
  if (F)
  {
    GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOF(da_, F, &f));
    if (xdot_)
      GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOFRead(da_, xdot_, &xdot));
    else if (ptc_dt_ > 0.0)
      GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOFRead(da_, Xprev_, &xprev));
  }
  if (f)
    residual_kernel<double>(x, xdot, 0.0, xprev, [f](int i, int j, int c, double r) { f[j][i][c] = r; }, record,
                            record_side);
  else
    residual_kernel<double>(x, nullptr, 0.0, nullptr, [](int, int, int, double) {}, record, record_side);
  if (xprev)
    GRANULAR_PETSC_CHECK(DMDAVecRestoreArrayDOFRead(da_, Xprev_, &xprev));
  if (xdot)
    GRANULAR_PETSC_CHECK(DMDAVecRestoreArrayDOFRead(da_, xdot_, &xdot));
  GRANULAR_PETSC_CHECK(DMDAVecRestoreArrayDOFRead(da_, Xl, &x));
  if (F)
    GRANULAR_PETSC_CHECK(DMDAVecRestoreArrayDOF(da_, F, &f));
  GRANULAR_PETSC_CHECK(DMRestoreLocalVector(da_, &Xl));
}

PetscErrorCode FlowSolver2D::form_function(SNES, Vec X, Vec F, void* ctx)
{
  try
  {
    static_cast<const FlowSolver2D*>(ctx)->evaluate(X, F);
  }
  catch (const core::PETScError& e)
  {
    return e.code();
  }
  catch (const std::exception&)
  {
    // A law refused a state mid-iteration: report a domain error so that
    // the line search backs off.
    return PETSC_ERR_NOT_CONVERGED;
  }
  return 0;
}

} // namespace granular::fv
