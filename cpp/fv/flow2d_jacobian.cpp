// The exact Jacobian of the 2D flow solver: residual_kernel with dual
// numbers. Each unknown is seeded in the direction (colour of its cell) x
// dof + (its component), 25 cell colours so that no two cells within the
// box stencil of a residual share one; the derivative of a cell's residual
// in a direction then belongs to the one cell of that colour within two
// cells of it. One pass of the kernel gives the whole matrix.
#include "fv/flow2d_residual.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>

namespace granular::fv
{

template <int K>
void FlowSolver2D::assemble_jacobian_colours(Vec X, Mat P, double shift, std::vector<char>* pattern) const
{
  using T = core::Dual<K>;
  const MappedGrid2D& g = *problem_.grid;
  const int nx = g.nx(), ny = g.ny(), dof = dof_;
  const detail::KernelInputs in(da_, X, xdot_, !xdot_ && ptc_dt_ > 0.0 ? Xprev_ : nullptr);
  if (!pattern)
    GRANULAR_PETSC_CHECK(MatZeroEntries(P));

  // One equation at a time, against the unknowns of the cells within two
  // of its cell, of which only the nonzero derivatives are entered (and the
  // diagonal, which some preconditioners need): the matrix is created with
  // room for the box stencil but no structure (create_newton_matrix).
  std::vector<MatStencil> cells(25), cols(static_cast<std::size_t>(dof) * 25);
  std::vector<PetscScalar> vals(static_cast<std::size_t>(dof) * 25);
  std::vector<int> colours(25);
  int ncells = 0;
  auto emit = [&](int i, int j, int c, const T& r) {
    if (c == 0)
    {
      ncells = 0;
      for (int colour = 0; colour < 25; ++colour)
      {
        // The cell of this colour within two cells of (i, j).
        int di = ((colour % 5 - i) % 5 + 5) % 5, dj = ((colour / 5 - j) % 5 + 5) % 5;
        di -= di > 2 ? 5 : 0, dj -= dj > 2 ? 5 : 0;
        const int ci = i + di, cj = j + dj;
        if (cj < 0 || cj >= ny || (!g.periodic_i() && (ci < 0 || ci >= nx)))
          continue;
        cells[ncells] = MatStencil{};
        cells[ncells].i = ci, cells[ncells].j = cj;
        colours[ncells++] = colour;
      }
    }
    if (pattern)
    {
      // Which (offset, equation, unknown) entries are nonzero anywhere.
      for (int b = 0; b < ncells; ++b)
        for (int m = 0; m < dof; ++m)
          if (r.d[colours[b] * dof + m] != 0.0)
            (*pattern)[pattern_index(cells[b].i - i, cells[b].j - j, c, m)] = 1;
      return;
    }
    int n = 0;
    for (int b = 0; b < ncells; ++b)
      for (int m = 0; m < dof; ++m)
      {
        const double v = r.d[colours[b] * dof + m];
        const bool diagonal = m == c && cells[b].i == i && cells[b].j == j;
        if (v == 0.0 && !diagonal)
          continue;
        cols[n] = cells[b], cols[n].c = m, vals[n++] = v;
      }
    MatStencil row{};
    row.i = i, row.j = j, row.c = c;
    // Added, not inserted: on a periodic grid narrower than the stencil a
    // cell can be reached along two ways round, and both contribute.
    GRANULAR_PETSC_CHECK(MatSetValuesStencil(P, 1, &row, n, cols.data(), vals.data(), ADD_VALUES));
  };
  residual_kernel<T>(in.x, in.xdot, shift, in.xprev, emit, nullptr, Side::west);
  if (pattern)
    return;
  GRANULAR_PETSC_CHECK(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  GRANULAR_PETSC_CHECK(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
}

void FlowSolver2D::assemble_jacobian(Vec X, Mat P, double shift, std::vector<char>* pattern) const
{
  if (dof_ == 3)
    assemble_jacobian_colours<75>(X, P, shift, pattern);
  else
    assemble_jacobian_colours<100>(X, P, shift, pattern);
}

std::vector<char> FlowSolver2D::stencil_pattern() const
{
  // The Jacobian at two generic states (velocities of either sign, so that
  // each face is upwinded both ways; positive pressures; theta around one),
  // deterministic in the cell index so that every rank and run agree: an
  // entry nonzero at any cell of either is kept for every cell, so that a
  // branch of the residual (a cap, the stiffer cell of a face, upwinding)
  // taken anywhere is in the structure everywhere.
  std::vector<char> pattern(static_cast<std::size_t>(25) * dof_ * dof_, 0);
  Vec G;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, &G));
  for (const double sign : {1.0, -1.0})
  {
    PetscScalar*** a;
    GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOF(da_, G, &a));
    for (int j = ys_; j < ys_ + ym_; ++j)
      for (int i = xs_; i < xs_ + xm_; ++i)
        for (int k = 0; k < dof_; ++k)
        {
          const double h = std::sin(12.9898 * i + 78.233 * j + 37.719 * k) * 43758.5453;
          const double r = h - std::floor(h); // in [0, 1)
          a[j][i][k] = k < 2 ? sign * (0.2 + 0.8 * r) : (k == 2 ? 1.0 + r : 2.0 * r - 1.0);
        }
    GRANULAR_PETSC_CHECK(DMDAVecRestoreArrayDOF(da_, G, &a));
    try
    {
      assemble_jacobian(G, nullptr, 0.0, &pattern);
    }
    catch (...)
    {
      VecDestroy(&G);
      throw;
    }
  }
  VecDestroy(&G);
  MPI_Allreduce(MPI_IN_PLACE, pattern.data(), static_cast<int>(pattern.size()), MPI_CHAR, MPI_MAX, comm_);
  return pattern;
}

PetscErrorCode FlowSolver2D::jacobian_domain_error(SNES snes, Mat P, const std::exception& e) const
{
  // A law refused the state: Newton stops with DIVERGED_JACOBIAN_DOMAIN and
  // the law's message; the matrix is left assembled for the next attempt.
  domain_error_ = e.what();
  PetscCall(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
  return SNESSetJacobianDomainError(snes);
}

PetscErrorCode FlowSolver2D::form_jacobian(SNES snes, Vec X, Mat A, Mat P, void* ctx)
{
  auto* self = static_cast<const FlowSolver2D*>(ctx);
  try
  {
    self->assemble_jacobian(X, P, 0.0);
    if (A != P)
    {
      PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
      PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
    }
  }
  catch (const core::PETScError& e)
  {
    return e.code();
  }
  catch (const std::exception& e)
  {
    return self->jacobian_domain_error(snes, P, e);
  }
  return 0;
}

PetscErrorCode FlowSolver2D::form_ijacobian(TS ts, PetscReal, Vec X, Vec Xdot, PetscReal shift, Mat A, Mat P,
                                            void* ctx)
{
  auto* self = static_cast<FlowSolver2D*>(ctx);
  self->xdot_ = Xdot;
  PetscErrorCode ierr = 0;
  try
  {
    self->assemble_jacobian(X, P, shift);
    if (A != P)
    {
      ierr = MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY);
      if (!ierr)
        ierr = MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY);
    }
  }
  catch (const core::PETScError& e)
  {
    ierr = e.code();
  }
  catch (const std::exception& e)
  {
    SNES snes;
    ierr = TSGetSNES(ts, &snes);
    if (!ierr)
      ierr = self->jacobian_domain_error(snes, P, e);
  }
  self->xdot_ = nullptr;
  return ierr;
}

void FlowSolver2D::set_jacobian(SNES snes, Mat J)
{
  if (exact_jacobian_)
    GRANULAR_PETSC_CHECK(SNESSetJacobian(snes, J, J, &FlowSolver2D::form_jacobian, this));
  else
    GRANULAR_PETSC_CHECK(SNESSetJacobian(snes, J, J, SNESComputeJacobianDefaultColor, nullptr));
}

Mat FlowSolver2D::create_newton_matrix(DM da) const
{
  Mat J;
  if (!exact_jacobian_)
  {
    // Coloured differences take their columns from the matrix's structure:
    // the DMDA's whole box stencil.
    GRANULAR_PETSC_CHECK(DMCreateMatrix(da, &J));
    return J;
  }
  // The exact Jacobian has the structure the residual's dependencies give
  // (stencil_pattern: the box's corner blocks and most pairs of unknowns
  // within a block are never coupled, a third of the box is), which the
  // factorisation and its fill then see; only nonzero entries are entered.
  // Should an entry outside it become nonzero (a branch the generic states
  // did not take), the assembly allocates for it and the preconditioner
  // sets up afresh.
  std::vector<char> pattern;
  try
  {
    pattern = stencil_pattern();
  }
  catch (const std::exception&)
  {
    // A law refused the generic states: the whole box stencil.
    GRANULAR_PETSC_CHECK(DMCreateMatrix(da, &J));
    return J;
  }
  GRANULAR_PETSC_CHECK(DMSetMatrixPreallocateOnly(da, PETSC_TRUE));
  const PetscErrorCode ierr = DMCreateMatrix(da, &J);
  GRANULAR_PETSC_CHECK(DMSetMatrixPreallocateOnly(da, PETSC_FALSE));
  GRANULAR_PETSC_CHECK(ierr);
  {
    // The structure: the pattern's entries (and the diagonal) at every cell.
    const MappedGrid2D& g = *problem_.grid;
    std::vector<MatStencil> cols;
    std::vector<PetscScalar> zeros(static_cast<std::size_t>(25) * dof_, 0.0);
    for (int j = ys_; j < ys_ + ym_; ++j)
      for (int i = xs_; i < xs_ + xm_; ++i)
        for (int c = 0; c < dof_; ++c)
        {
          cols.clear();
          for (int dj = -2; dj <= 2; ++dj)
            for (int di = -2; di <= 2; ++di)
            {
              const int ci = i + di, cj = j + dj;
              if (cj < 0 || cj >= g.ny() || (!g.periodic_i() && (ci < 0 || ci >= g.nx())))
                continue;
              for (int m = 0; m < dof_; ++m)
                if (pattern[pattern_index(di, dj, c, m)] || (di == 0 && dj == 0 && m == c))
                {
                  MatStencil col{};
                  col.i = ci, col.j = cj, col.c = m;
                  cols.push_back(col);
                }
            }
          MatStencil row{};
          row.i = i, row.j = j, row.c = c;
          GRANULAR_PETSC_CHECK(MatSetValuesStencil(J, 1, &row, static_cast<PetscInt>(cols.size()), cols.data(),
                                                   zeros.data(), ADD_VALUES));
        }
    GRANULAR_PETSC_CHECK(MatAssemblyBegin(J, MAT_FINAL_ASSEMBLY));
    GRANULAR_PETSC_CHECK(MatAssemblyEnd(J, MAT_FINAL_ASSEMBLY));
  }
  // Not the DMDA's promise that each row comes whole in one call: an
  // equation's entries come in one call, but added up (periodic wrap).
  GRANULAR_PETSC_CHECK(MatSetOption(J, MAT_SORTED_FULL, PETSC_FALSE));
  GRANULAR_PETSC_CHECK(MatSetOption(J, MAT_IGNORE_ZERO_ENTRIES, PETSC_TRUE));
  GRANULAR_PETSC_CHECK(MatSetOption(J, MAT_NEW_NONZERO_LOCATION_ERR, PETSC_FALSE));
  GRANULAR_PETSC_CHECK(MatSetOption(J, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
  return J;
}

MatFDColoring FlowSolver2D::make_fd_colouring(Mat B) const
{
  // The DMDA's colouring, or the matrix graph's on a periodic grid whose nx
  // is not a multiple of 5 (the DMDA colouring of a periodic direction
  // needs one).
  ISColoring iscoloring;
  if (problem_.grid->periodic_i() && problem_.grid->nx() % 5 != 0)
  {
    MatColoring mc;
    GRANULAR_PETSC_CHECK(MatColoringCreate(B, &mc));
    GRANULAR_PETSC_CHECK(MatColoringSetDistance(mc, 2));
    GRANULAR_PETSC_CHECK(MatColoringSetType(mc, MATCOLORINGSL));
    GRANULAR_PETSC_CHECK(MatColoringApply(mc, &iscoloring));
    MatColoringDestroy(&mc);
  }
  else
    GRANULAR_PETSC_CHECK(DMCreateColoring(da_, IS_COLORING_GLOBAL, &iscoloring));
  MatFDColoring fdc;
  GRANULAR_PETSC_CHECK(MatFDColoringCreate(B, iscoloring, &fdc));
  GRANULAR_PETSC_CHECK(MatFDColoringSetFunction(
      fdc, reinterpret_cast<PetscErrorCode (*)(void)>(reinterpret_cast<void (*)(void)>(&FlowSolver2D::form_function)),
      const_cast<FlowSolver2D*>(this)));
  GRANULAR_PETSC_CHECK(MatFDColoringSetUp(B, iscoloring, fdc));
  ISColoringDestroy(&iscoloring);
  return fdc;
}

double FlowSolver2D::time_jacobian(int repeats, bool exact)
{
  if (exact)
  {
    assemble_jacobian(X_, J_, 0.0);
    const double t0 = MPI_Wtime();
    for (int r = 0; r < repeats; ++r)
      assemble_jacobian(X_, J_, 0.0);
    return (MPI_Wtime() - t0) / std::max(repeats, 1);
  }
  // Coloured differences as SNES computes them (the colouring made once;
  // the residual evaluations of each application are what is timed).
  Mat B;
  GRANULAR_PETSC_CHECK(DMCreateMatrix(da_, &B));
  MatFDColoring fdc = make_fd_colouring(B);
  GRANULAR_PETSC_CHECK(MatFDColoringApply(B, fdc, X_, nullptr));
  const double t0 = MPI_Wtime();
  for (int r = 0; r < repeats; ++r)
    GRANULAR_PETSC_CHECK(MatFDColoringApply(B, fdc, X_, nullptr));
  const double t = (MPI_Wtime() - t0) / std::max(repeats, 1);
  MatFDColoringDestroy(&fdc);
  MatDestroy(&B);
  return t;
}

double FlowSolver2D::jacobian_discrepancy()
{
  Mat A, B;
  GRANULAR_PETSC_CHECK(DMCreateMatrix(da_, &A));
  GRANULAR_PETSC_CHECK(DMCreateMatrix(da_, &B));
  assemble_jacobian(X_, A, 0.0);
  // Coloured differences of the same residual.
  MatFDColoring fdc = make_fd_colouring(B);
  GRANULAR_PETSC_CHECK(MatFDColoringApply(B, fdc, X_, nullptr));
  MatFDColoringDestroy(&fdc);

  // max over rows of max |A - B| / max |B| within the row.
  PetscInt r0, r1;
  GRANULAR_PETSC_CHECK(MatGetOwnershipRange(B, &r0, &r1));
  double worst = 0.0;
  for (PetscInt r = r0; r < r1; ++r)
  {
    PetscInt na, nb;
    const PetscInt *ca, *cb;
    const PetscScalar *va, *vb;
    GRANULAR_PETSC_CHECK(MatGetRow(B, r, &nb, &cb, &vb));
    double scale = 0.0;
    std::vector<std::pair<PetscInt, double>> fd;
    for (PetscInt k = 0; k < nb; ++k)
      scale = std::max(scale, std::abs(vb[k])), fd.emplace_back(cb[k], vb[k]);
    GRANULAR_PETSC_CHECK(MatRestoreRow(B, r, &nb, &cb, &vb));
    GRANULAR_PETSC_CHECK(MatGetRow(A, r, &na, &ca, &va));
    std::vector<std::pair<PetscInt, double>> ex;
    for (PetscInt k = 0; k < na; ++k)
      ex.emplace_back(ca[k], va[k]);
    GRANULAR_PETSC_CHECK(MatRestoreRow(A, r, &na, &ca, &va));
    // Both rows are sorted by column: merge.
    std::size_t p = 0, q = 0;
    double diff = 0.0;
    while (p < ex.size() || q < fd.size())
    {
      if (q == fd.size() || (p < ex.size() && ex[p].first < fd[q].first))
        diff = std::max(diff, std::abs(ex[p++].second));
      else if (p == ex.size() || fd[q].first < ex[p].first)
        diff = std::max(diff, std::abs(fd[q++].second));
      else
        diff = std::max(diff, std::abs(ex[p++].second - fd[q++].second));
    }
    const double rel = scale > 0.0 ? diff / scale : (diff > 0.0 ? 1.0 : 0.0);
    worst = std::max(worst, rel);
  }
  MatDestroy(&A);
  MatDestroy(&B);
  double all = 0.0;
  MPI_Allreduce(&worst, &all, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return all;
}

} // namespace granular::fv
