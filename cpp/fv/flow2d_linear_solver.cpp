// The 2D solver's linear solvers: MUMPS's LU on small grids, and on large
// ones a block preconditioner for the saddle point (PCFIELDSPLIT: the
// momentum and energy unknowns against the pressure, a lower Schur
// factorisation whose Schur complement is approximated by the Rhie-Chow
// block plus the viscosity-weighted pressure mass matrix, each block by
// algebraic multigrid) inside FGMRES.
#include "fv/flow2d.h"

#include "core/error.h"

#include <cmath>
#include <numeric>

namespace granular::fv
{
namespace
{

/// Sets option -<prefix><name> to value unless it is set: a default the
/// user may override from the command line or granular.set_options.
void default_option(const std::string& prefix, const std::string& name, const std::string& value)
{
  const std::string full = "-" + prefix + name;
  PetscBool set = PETSC_FALSE;
  GRANULAR_PETSC_CHECK(PetscOptionsHasName(nullptr, nullptr, full.c_str(), &set));
  if (!set)
    GRANULAR_PETSC_CHECK(PetscOptionsSetValue(nullptr, full.c_str(), value.c_str()));
}

/// A direct solve: MUMPS's LU (it pivots, which the saddle-point rows need).
void use_lu(KSP ksp)
{
  PC pc;
  GRANULAR_PETSC_CHECK(KSPGetPC(ksp, &pc));
  GRANULAR_PETSC_CHECK(KSPSetType(ksp, KSPPREONLY));
  GRANULAR_PETSC_CHECK(PCSetType(pc, PCLU));
  GRANULAR_PETSC_CHECK(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
}

} // namespace

std::string linear_solver_name(SNES snes)
{
  // "lu" (MUMPS unless the options chose another factor package), or the
  // Krylov method and the preconditioner, e.g. "fgmres-fieldsplit".
  KSP ksp;
  PC pc;
  KSPType kt;
  PCType pt;
  GRANULAR_PETSC_CHECK(SNESGetKSP(snes, &ksp));
  GRANULAR_PETSC_CHECK(KSPGetPC(ksp, &pc));
  GRANULAR_PETSC_CHECK(KSPGetType(ksp, &kt));
  GRANULAR_PETSC_CHECK(PCGetType(pc, &pt));
  const std::string k = kt ? kt : "", p = pt ? pt : "";
  if (k == KSPPREONLY && p == PCLU)
    return "lu";
  return k + "-" + p;
}

void FlowSolver2D::choose_linear_solver()
{
  // -<prefix>linear_solver lu | fieldsplit | auto (default): LU below
  // FIELDSPLIT_MIN_CELLS cells, where it is the faster (measured in
  // benchmarks/twod/bench_linear_solvers.py), the block preconditioner above.
  char kind[16] = "auto";
  GRANULAR_PETSC_CHECK(
      PetscOptionsGetString(nullptr, prefix_.c_str(), "-linear_solver", kind, sizeof kind, nullptr));
  const std::string k(kind);
  if (k != "auto" && k != "lu" && k != "fieldsplit")
    throw core::InvalidArgument("-" + prefix_ + "linear_solver = " + k + ": auto, lu or fieldsplit");
  const long cells = static_cast<long>(problem_.grid->nx()) * problem_.grid->ny();
  if (k == "fieldsplit" && !exact_jacobian_)
    throw core::InvalidArgument("-" + prefix_ + "linear_solver fieldsplit needs the exact Jacobian (-" +
                                prefix_ + "jacobian exact)");
  fieldsplit_ = k == "fieldsplit" || (k == "auto" && exact_jacobian_ && cells >= FIELDSPLIT_MIN_CELLS);
  if (!fieldsplit_)
    return;
  // The splits: the pressure of every owned cell, and the other unknowns.
  PetscInt start = 0, end = 0;
  GRANULAR_PETSC_CHECK(VecGetOwnershipRange(X_, &start, &end));
  const PetscInt cells_here = (end - start) / dof_;
  std::vector<PetscInt> flow;
  flow.reserve(static_cast<std::size_t>(cells_here) * (dof_ - 1));
  for (PetscInt k = 0; k < cells_here; ++k)
    for (int c = 0; c < dof_; ++c)
      if (c != 2)
        flow.push_back(start + k * dof_ + c);
  GRANULAR_PETSC_CHECK(ISCreateGeneral(comm_, static_cast<PetscInt>(flow.size()), flow.data(),
                                       PETSC_COPY_VALUES, is_flow_.out()));
  GRANULAR_PETSC_CHECK(ISSetBlockSize(is_flow_, dof_ - 1));
  GRANULAR_PETSC_CHECK(ISCreateStride(comm_, cells_here, start + 2, dof_, is_pressure_.out()));
  // The blocks' defaults, as options so that -<prefix>fieldsplit_flow_...
  // and -<prefix>fieldsplit_p_... change them: one V-cycle of BoomerAMG
  // each, with HMIS coarsening, extended+i interpolation of at most 4
  // entries a row and one level of aggressive coarsening (on the silo
  // 1.5x faster than BoomerAMG's defaults at the same Krylov counts:
  // benchmarks/twod/bench_linear_solvers.py).
  for (const char* block : {"fieldsplit_flow_", "fieldsplit_p_"})
  {
    const std::string b(block);
    default_option(prefix_, b + "ksp_type", "preonly");
    default_option(prefix_, b + "pc_type", "hypre");
    default_option(prefix_, b + "pc_hypre_boomeramg_coarsen_type", "HMIS");
    default_option(prefix_, b + "pc_hypre_boomeramg_interp_type", "ext+i");
    default_option(prefix_, b + "pc_hypre_boomeramg_P_max", "4");
    default_option(prefix_, b + "pc_hypre_boomeramg_agg_nl", "1");
  }
}

void FlowSolver2D::configure_newton(SNES snes, bool steady) const
{
  // Defaults that converge without user options: a direct solve inside a
  // line-search Newton, or on large grids the block preconditioner (steady
  // solves only: the transient's mass terms would need another Schur
  // approximation).
  KSP ksp;
  PC pc;
  GRANULAR_PETSC_CHECK(SNESGetKSP(snes, &ksp));
  GRANULAR_PETSC_CHECK(KSPGetPC(ksp, &pc));
  if (steady && fieldsplit_)
  {
    GRANULAR_PETSC_CHECK(KSPSetType(ksp, KSPFGMRES));
    GRANULAR_PETSC_CHECK(KSPGMRESSetRestart(ksp, 100));
    GRANULAR_PETSC_CHECK(KSPSetTolerances(ksp, 1e-4, PETSC_DEFAULT, PETSC_DEFAULT, 200));
    GRANULAR_PETSC_CHECK(PCSetType(pc, PCFIELDSPLIT));
    GRANULAR_PETSC_CHECK(PCFieldSplitSetIS(pc, "flow", is_flow_));
    GRANULAR_PETSC_CHECK(PCFieldSplitSetIS(pc, "p", is_pressure_));
    GRANULAR_PETSC_CHECK(PCFieldSplitSetType(pc, PC_COMPOSITE_SCHUR));
    GRANULAR_PETSC_CHECK(PCFieldSplitSetSchurFactType(pc, PC_FIELDSPLIT_SCHUR_FACT_LOWER));
  }
  else
    use_lu(ksp);
  GRANULAR_PETSC_CHECK(SNESSetTolerances(snes, abstol_, 1e-10, 0.0, 50, 100000));
  GRANULAR_PETSC_CHECK(SNESSetConvergenceTest(snes, &FlowSolver2D::converged_at_round_off,
                                              const_cast<FlowSolver2D*>(this), nullptr));
}

void FlowSolver2D::fall_back_to_lu()
{
  KSP ksp;
  PC pc;
  GRANULAR_PETSC_CHECK(SNESGetKSP(snes_, &ksp));
  GRANULAR_PETSC_CHECK(KSPGetPC(ksp, &pc));
  GRANULAR_PETSC_CHECK(PCReset(pc));
  use_lu(ksp);
  fieldsplit_ = false;
  lu_fallback_ = true;
}

void FlowSolver2D::update_schur_preconditioner(SNES snes, Mat P, Vec X) const
{
  KSP ksp;
  PC pc;
  PetscBool split = PETSC_FALSE;
  GRANULAR_PETSC_CHECK(SNESGetKSP(snes, &ksp));
  GRANULAR_PETSC_CHECK(KSPGetPC(ksp, &pc));
  GRANULAR_PETSC_CHECK(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(pc), PCFIELDSPLIT, &split));
  if (!split || !is_pressure_)
    return; // LU, or a fieldsplit the options made on their own splits
  // S = A_pp - A_pf A_ff^-1 A_fp. For the Stokes part A_ff^-1 acts on
  // pressure gradients as 1/(2 eta) of the inverse Laplacian, so that
  // -A_pf A_ff^-1 A_fp is, cell by cell, the continuity rows' scale times
  // V / (2 eta): the viscosity-weighted pressure mass matrix, spectrally
  // equivalent to the Schur complement whatever the grid (A_ff's diagonal,
  // PETSc's selfp, gives a Laplacian instead, whose low modes are too weak
  // by the square of the grid spacing). A_pp is the Rhie-Chow block.
  Mat S = schur_pre_.get();
  GRANULAR_PETSC_CHECK(
      MatCreateSubMatrix(P, is_pressure_, is_pressure_, S ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX, &S));
  if (!schur_pre_)
    schur_pre_.reset(S);
  const std::vector<double> eta = owned_cell_viscosity(X);
  core::PetscHandle<Vec, VecDestroy> mass;
  GRANULAR_PETSC_CHECK(MatCreateVecs(S, nullptr, mass.out()));
  PetscScalar* m;
  GRANULAR_PETSC_CHECK(VecGetArray(mass, &m));
  for (int j = ys_; j < ys_ + ym_; ++j)
    for (int i = xs_; i < xs_ + xm_; ++i)
    {
      // Owned cells in PETSc's order (i fastest), as the pressure split.
      const std::size_t k = static_cast<std::size_t>(j - ys_) * xm_ + (i - xs_);
      const CellGeometry& c = geom(i, j);
      const bool pinned = problem_.pin_pressure && i == 0 && j == 0;
      m[k] = eta[k] > 0.0 && !pinned
                 ? problem_.reference_viscosity / std::sqrt(c.area) * c.volume / (2.0 * eta[k])
                 : 0.0;
    }
  GRANULAR_PETSC_CHECK(VecRestoreArray(mass, &m));
  GRANULAR_PETSC_CHECK(MatDiagonalSet(S, mass, ADD_VALUES));
  GRANULAR_PETSC_CHECK(PCFieldSplitSetSchurPre(pc, PC_FIELDSPLIT_SCHUR_PRE_USER, S));
}

} // namespace granular::fv
