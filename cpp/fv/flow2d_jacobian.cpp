// The exact Jacobian of the 2D flow solver: residual_kernel with dual
// numbers. Each unknown is seeded in the direction (colour of its cell) x
// dof + (its component), 25 cell colours so that no two cells within the
// box stencil of a residual share one; the derivative of a cell's residual
// in a direction then belongs to the one cell of that colour within two
// cells of it. One pass of the kernel gives the whole matrix.
//
// Once the structure is known (stencil_pattern: about a third of the box
// is coupled), directions that no equation sees together are merged
// (compress_colouring): the pass then carries fewer derivatives per value
// (Dual<32>, <48> or <64> instead of <75> or <100>), and each equation
// reads its entries back from the merged directions.
#include "fv/flow2d_residual.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace granular::fv
{

template <int K>
void FlowSolver2D::assemble_jacobian_colours(Vec X, Mat P, double shift, std::vector<char>* pattern) const
{
  using T = core::Dual<K>;
  const MappedGrid2D& g = *problem_.grid;
  const int nx = g.nx(), ny = g.ny(), dof = dof_;
  const detail::KernelInputs in(da_, X, xdot_, !xdot_ && ptc_dt_ > 0.0 ? Xprev_.get() : nullptr);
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
    if (pattern)
    {
      // Which (offset, equation, unknown) entries are nonzero anywhere:
      // the box colouring (one direction per colour and unknown).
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
      for (int b = 0; b < ncells; ++b)
        for (int m = 0; m < dof; ++m)
          if (r.d[colours[b] * dof + m] != 0.0)
            (*pattern)[pattern_index(cells[b].i - i, cells[b].j - j, c, m)] = 1;
      return;
    }
    // The entries the structure holds for this equation, each read from
    // its unknown's direction (no two of a row share one).
    int n = 0;
    for (const Entry& e : row_entries_[c])
    {
      const int ci = i + e.di, cj = j + e.dj;
      if (cj < 0 || cj >= ny || (!g.periodic_i() && (ci < 0 || ci >= nx)))
        continue;
      const double v = r.d[seed_direction(ci, cj, e.m)];
      const bool diagonal = e.m == c && e.di == 0 && e.dj == 0;
      if (v == 0.0 && !diagonal)
        continue;
      cols[n] = MatStencil{};
      cols[n].i = ci, cols[n].j = cj, cols[n].c = e.m, vals[n++] = v;
    }
    MatStencil row{};
    row.i = i, row.j = j, row.c = c;
    // Added, not inserted: on a periodic grid narrower than the stencil a
    // cell can be reached along two ways round, and both contribute.
    GRANULAR_PETSC_CHECK(MatSetValuesStencil(P, 1, &row, n, cols.data(), vals.data(), ADD_VALUES));
  };
  residual_kernel<T>(in.x, in.xdot, shift, in.xprev, emit, nullptr);
  if (pattern)
    return;
  GRANULAR_PETSC_CHECK(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  GRANULAR_PETSC_CHECK(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
}

void FlowSolver2D::assemble_jacobian(Vec X, Mat P, double shift, std::vector<char>* pattern) const
{
  // The box colouring finds the structure; the merged directions fill it.
  const int n = pattern ? 25 * dof_ : jacobian_directions();
  if (!pattern && row_entries_[0].empty())
    throw core::InvalidArgument("FlowSolver2D: the Jacobian's structure is not set up");
  if (n <= 32)
    assemble_jacobian_colours<32>(X, P, shift, pattern);
  else if (n <= 48)
    assemble_jacobian_colours<48>(X, P, shift, pattern);
  else if (n <= 64)
    assemble_jacobian_colours<64>(X, P, shift, pattern);
  else if (n <= 75)
    assemble_jacobian_colours<75>(X, P, shift, pattern);
  else
    assemble_jacobian_colours<100>(X, P, shift, pattern);
}

void FlowSolver2D::compress_colouring()
{
  // The rows' entries (the pattern's, and the whole box without one).
  const int nd = 25 * dof_;
  for (int c = 0; c < dof_; ++c)
  {
    row_entries_[c].clear();
    for (int dj = -2; dj <= 2; ++dj)
      for (int di = -2; di <= 2; ++di)
        for (int m = 0; m < dof_; ++m)
          if (!pattern_known_ || pattern_[pattern_index(di, dj, c, m)] || (di == 0 && dj == 0 && m == c))
            row_entries_[c].push_back({di, dj, m});
  }
  seed_.clear();
  directions_ = nd;
  PetscBool merge = PETSC_TRUE;
  GRANULAR_PETSC_CHECK(
      PetscOptionsGetBool(nullptr, prefix_.c_str(), "-jacobian_merge_directions", &merge, nullptr));
  if (!pattern_known_ || !merge)
    return; // the box colouring as it is (the whole box, or as asked)

  // Unknown m is seeded periodically with the smallest period (pi, pj),
  // 3 to 5 each way, under which the cells it couples into any one
  // equation fall in distinct classes (u, v and theta couple a 3 x 3
  // block: 9 classes; the pressure, which the Rhie-Chow flux reaches two
  // cells out, 25).
  int classes = 0;
  for (int m = 0; m < dof_; ++m)
  {
    std::array<int, 2> best{5, 5};
    for (int pi = 3; pi <= 5; ++pi)
      for (int pj = 3; pj <= 5; ++pj)
      {
        if (pi * pj >= best[0] * best[1])
          continue;
        bool distinct = true;
        for (int c = 0; c < dof_ && distinct; ++c)
          for (const Entry& a : row_entries_[c])
            for (const Entry& b : row_entries_[c])
              if (a.m == m && b.m == m && (a.di != b.di || a.dj != b.dj) && (a.di - b.di) % pi == 0 &&
                  (a.dj - b.dj) % pj == 0)
                distinct = false;
        if (distinct)
          best = {pi, pj};
      }
    period_[m] = best;
    class_base_[m] = classes;
    classes += best[0] * best[1];
  }
  // Classes are the vertices of a graph whose edges join two that some
  // equation couples together: over one common period of all unknowns,
  // each equation of each cell position joins the classes of its entries.
  // A greedy colouring of that graph (most constrained first) merges the
  // rest. The pattern is the same on every rank, and so is the result.
  auto lcm = [](int a, int b) { return a / std::gcd(a, b) * b; };
  int li = 1, lj = 1;
  for (int m = 0; m < dof_; ++m)
    li = lcm(li, period_[m][0]), lj = lcm(lj, period_[m][1]);
  auto wrap = [](int a, int p) { return ((a % p) + p) % p; };
  auto class_of = [&](int i, int j, int m) {
    const int pi = period_[m][0], pj = period_[m][1];
    return class_base_[m] + wrap(i, pi) + pi * wrap(j, pj);
  };
  std::vector<std::vector<char>> conflict(classes, std::vector<char>(classes, 0));
  for (int c = 0; c < dof_; ++c)
    for (int j = 0; j < lj; ++j)
      for (int i = 0; i < li; ++i)
      {
        const auto& row = row_entries_[c];
        for (std::size_t a = 0; a < row.size(); ++a)
          for (std::size_t b = a + 1; b < row.size(); ++b)
          {
            const int u = class_of(i + row[a].di, j + row[a].dj, row[a].m);
            const int v = class_of(i + row[b].di, j + row[b].dj, row[b].m);
            conflict[u][v] = conflict[v][u] = 1;
          }
      }
  std::vector<int> order(classes), degree(classes, 0);
  for (int u = 0; u < classes; ++u)
  {
    order[u] = u;
    for (int v = 0; v < classes; ++v)
      degree[u] += conflict[u][v];
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return degree[a] > degree[b]; });
  seed_.assign(classes, -1);
  directions_ = 0;
  for (const int u : order)
  {
    std::vector<char> taken(classes + 1, 0);
    for (int v = 0; v < classes; ++v)
      if (conflict[u][v] && seed_[v] >= 0)
        taken[seed_[v]] = 1;
    int colour = 0;
    while (taken[colour])
      ++colour;
    seed_[u] = colour;
    directions_ = std::max(directions_, colour + 1);
  }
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
  core::PetscHandle<Vec, VecDestroy> G;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, G.out()));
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
    assemble_jacobian(G, nullptr, 0.0, &pattern);
  }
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
    self->update_schur_preconditioner(snes, P, X);
  }
  catch (const core::PETScError& e)
  {
    return e.code();
  }
  catch (const std::exception& e)
  {
    if (A != P)
    {
      PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
      PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
    }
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

Mat FlowSolver2D::create_newton_matrix(DM da)
{
  Mat J;
  if (row_entries_[0].empty())
  {
    // The structure, found once (the steady and the transient matrices
    // share it; the comparison with coloured differences needs it too).
    try
    {
      pattern_ = stencil_pattern();
      pattern_known_ = true;
    }
    catch (const std::exception&)
    {
      pattern_known_ = false; // a law refused the generic states: the whole box
    }
    compress_colouring();
  }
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
  // factorisation and its fill then see; only its entries are computed
  // (in merged directions) and only the nonzero ones entered. The generic
  // states take every branch that couples more unknowns (both upwind
  // directions, loaded walls, viscosities below their caps); the branches
  // they miss (rest, caps, unloaded walls) couple fewer.
  if (!pattern_known_)
  {
    GRANULAR_PETSC_CHECK(DMCreateMatrix(da, &J));
    return J;
  }
  GRANULAR_PETSC_CHECK(DMSetMatrixPreallocateOnly(da, PETSC_TRUE));
  const PetscErrorCode ierr = DMCreateMatrix(da, &J);
  GRANULAR_PETSC_CHECK(DMSetMatrixPreallocateOnly(da, PETSC_FALSE));
  GRANULAR_PETSC_CHECK(ierr);
  {
    // The structure: each equation's entries (row_entries_: the pattern's,
    // and the diagonal) at every cell.
    const MappedGrid2D& g = *problem_.grid;
    std::vector<MatStencil> cols;
    std::vector<PetscScalar> zeros(static_cast<std::size_t>(25) * dof_, 0.0);
    for (int j = ys_; j < ys_ + ym_; ++j)
      for (int i = xs_; i < xs_ + xm_; ++i)
        for (int c = 0; c < dof_; ++c)
        {
          cols.clear();
          for (const Entry& e : row_entries_[c])
          {
            const int ci = i + e.di, cj = j + e.dj;
            if (cj < 0 || cj >= g.ny() || (!g.periodic_i() && (ci < 0 || ci >= g.nx())))
              continue;
            MatStencil col{};
            col.i = ci, col.j = cj, col.c = e.m;
            cols.push_back(col);
          }
          MatStencil row{};
          row.i = i, row.j = j, row.c = c;
          GRANULAR_PETSC_CHECK(MatSetValuesStencil(J, 1, &row, static_cast<PetscInt>(cols.size()),
                                                   cols.data(), zeros.data(), ADD_VALUES));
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

FlowSolver2D::FdColouring FlowSolver2D::make_fd_colouring(Mat B) const
{
  // The DMDA's colouring, or the matrix graph's on a periodic grid whose nx
  // is not a multiple of 5 (the DMDA colouring of a periodic direction
  // needs one).
  core::PetscHandle<ISColoring, ISColoringDestroy> iscoloring;
  if (problem_.grid->periodic_i() && problem_.grid->nx() % 5 != 0)
  {
    core::PetscHandle<MatColoring, MatColoringDestroy> mc;
    GRANULAR_PETSC_CHECK(MatColoringCreate(B, mc.out()));
    GRANULAR_PETSC_CHECK(MatColoringSetDistance(mc, 2));
    GRANULAR_PETSC_CHECK(MatColoringSetType(mc, MATCOLORINGSL));
    GRANULAR_PETSC_CHECK(MatColoringApply(mc, iscoloring.out()));
  }
  else
    GRANULAR_PETSC_CHECK(DMCreateColoring(da_, IS_COLORING_GLOBAL, iscoloring.out()));
  core::PetscHandle<MatFDColoring, MatFDColoringDestroy> fdc;
  GRANULAR_PETSC_CHECK(MatFDColoringCreate(B, iscoloring, fdc.out()));
  GRANULAR_PETSC_CHECK(
      MatFDColoringSetFunction(fdc,
                               reinterpret_cast<PetscErrorCode (*)(void)>(
                                   reinterpret_cast<void (*)(void)>(&FlowSolver2D::form_function)),
                               const_cast<FlowSolver2D*>(this)));
  GRANULAR_PETSC_CHECK(MatFDColoringSetUp(B, iscoloring, fdc));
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
  core::PetscHandle<Mat, MatDestroy> B;
  GRANULAR_PETSC_CHECK(DMCreateMatrix(da_, B.out()));
  const FdColouring fdc = make_fd_colouring(B);
  GRANULAR_PETSC_CHECK(MatFDColoringApply(B, fdc, X_, nullptr));
  const double t0 = MPI_Wtime();
  for (int r = 0; r < repeats; ++r)
    GRANULAR_PETSC_CHECK(MatFDColoringApply(B, fdc, X_, nullptr));
  return (MPI_Wtime() - t0) / std::max(repeats, 1);
}

double FlowSolver2D::jacobian_discrepancy()
{
  core::PetscHandle<Mat, MatDestroy> A, B;
  GRANULAR_PETSC_CHECK(DMCreateMatrix(da_, A.out()));
  GRANULAR_PETSC_CHECK(DMCreateMatrix(da_, B.out()));
  assemble_jacobian(X_, A, 0.0);
  // Coloured differences of the same residual.
  GRANULAR_PETSC_CHECK(MatFDColoringApply(B, make_fd_colouring(B), X_, nullptr));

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
  double all = 0.0;
  MPI_Allreduce(&worst, &all, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return all;
}

} // namespace granular::fv
