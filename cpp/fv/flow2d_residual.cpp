// The residual of the 2D flow solver: residual_kernel with double scalars.
#include "fv/flow2d_residual.h"

#include "core/error.h"

namespace granular::fv
{

void FlowSolver2D::evaluate(Vec X, Vec F, std::vector<double>* record, Side record_side) const
{
  // Without F only the boundary record is wanted: no transient terms.
  const detail::KernelInputs in(da_, X, F ? xdot_ : nullptr,
                                F && !xdot_ && ptc_dt_ > 0.0 ? Xprev_.get() : nullptr);
  KernelRecord what;
  what.boundary = record, what.side = record_side;
  if (!F)
  {
    residual_kernel<double>(
        in.x, nullptr, 0.0, nullptr, [](int, int, int, double) {}, &what);
    return;
  }
  PetscScalar*** f;
  GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOF(da_, F, &f));
  try
  {
    residual_kernel<double>(
        in.x, in.xdot, 0.0, in.xprev, [f](int i, int j, int c, double r) { f[j][i][c] = r; }, &what);
  }
  catch (...)
  {
    DMDAVecRestoreArrayDOF(da_, F, &f);
    throw;
  }
  GRANULAR_PETSC_CHECK(DMDAVecRestoreArrayDOF(da_, F, &f));
}

std::vector<double> FlowSolver2D::owned_cell_viscosity(Vec X) const
{
  const detail::KernelInputs in(da_, X, nullptr, nullptr);
  std::vector<double> eta;
  KernelRecord what;
  what.cell_viscosity = &eta;
  residual_kernel<double>(
      in.x, nullptr, 0.0, nullptr, [](int, int, int, double) {}, &what);
  return eta;
}

PetscErrorCode FlowSolver2D::form_function(SNES snes, Vec X, Vec F, void* ctx)
{
  auto* self = static_cast<const FlowSolver2D*>(ctx);
  try
  {
    self->evaluate(X, F);
  }
  catch (const core::PETScError& e)
  {
    return e.code();
  }
  catch (const std::exception& e)
  {
    // A law refused a state mid-iteration: a domain error (the line search
    // backs off, or Newton stops saying why), not a PETSc error.
    self->domain_error_ = e.what();
    return SNESSetFunctionDomainError(snes);
  }
  return 0;
}

} // namespace granular::fv
