// The 2D solver's state kept distributed, for continuation and grid
// sequencing without a gather (memory per rank falls with the ranks):
// snapshots to go back to, the velocity scaled in place, and the state of
// a solver on the nested grid half as fine prolongated onto this solver's
// owned cells, each rank fetching only the coarse cells its own cells need
// (a scatter from the coarse solver's distributed state).
#include "fv/flow2d.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace granular::fv
{
namespace
{

/// The PETSc global index of unknown c of cell (i, j) of a DMDA: the
/// owning rank's first index plus the cell's place in its patch, from the
/// ownership ranges alone (no application ordering held on every rank).
class GlobalIndex
{
public:
  GlobalIndex(DM da, int dof) : dof_(dof)
  {
    const PetscInt *lx, *ly;
    PetscInt px, py;
    GRANULAR_PETSC_CHECK(DMDAGetInfo(da, nullptr, nullptr, nullptr, nullptr, &px, &py, nullptr, nullptr,
                                     nullptr, nullptr, nullptr, nullptr, nullptr));
    GRANULAR_PETSC_CHECK(DMDAGetOwnershipRanges(da, &lx, &ly, nullptr));
    xs_.assign(px + 1, 0), ys_.assign(py + 1, 0);
    for (PetscInt r = 0; r < px; ++r)
      xs_[r + 1] = xs_[r] + lx[r];
    for (PetscInt r = 0; r < py; ++r)
      ys_[r + 1] = ys_[r] + ly[r];
    start_.assign(px * py + 1, 0);
    for (PetscInt q = 0; q < py; ++q)
      for (PetscInt r = 0; r < px; ++r)
        start_[q * px + r + 1] = start_[q * px + r] + static_cast<PetscInt>(lx[r]) * ly[q] * dof;
    px_ = px;
  }
  PetscInt operator()(int i, int j, int c) const
  {
    const auto r = static_cast<PetscInt>(std::upper_bound(xs_.begin(), xs_.end(), i) - xs_.begin() - 1);
    const auto q = static_cast<PetscInt>(std::upper_bound(ys_.begin(), ys_.end(), j) - ys_.begin() - 1);
    const PetscInt w = xs_[r + 1] - xs_[r];
    return start_[q * px_ + r] + ((j - ys_[q]) * w + (i - xs_[r])) * dof_ + c;
  }

private:
  int dof_;
  PetscInt px_ = 1;
  std::vector<PetscInt> xs_, ys_, start_;
};

} // namespace

void FlowSolver2D::prolong_from(const FlowSolver2D& coarse)
{
  const MappedGrid2D &g = *problem_.grid, &gc = *coarse.problem_.grid;
  const int nxc = gc.nx(), nyc = gc.ny();
  if (g.nx() != 2 * nxc || g.ny() != 2 * nyc || coarse.dof_ != dof_ || g.periodic_i() != gc.periodic_i())
    throw core::InvalidArgument("coarse: a solver on the nested grid half as fine (" +
                                std::to_string(g.nx() / 2) + " x " + std::to_string(g.ny() / 2) +
                                " cells, the same unknowns and periodicity) is " + "needed, got " +
                                std::to_string(nxc) + " x " + std::to_string(nyc));
  int same = MPI_UNEQUAL;
  MPI_Comm_compare(comm_, coarse.comm_, &same);
  if (same != MPI_IDENT && same != MPI_CONGRUENT)
    throw core::InvalidArgument("coarse: the coarse solver runs on another communicator");
  const bool periodic = g.periodic_i();
  // The coarse cells of this rank's owned fine cells: each fine cell
  // (I, J) takes its coarse cell (I/2, J/2) and the neighbours on the side
  // of its half (constant beyond the boundary rows; round a periodic i).
  auto neighbour_j = [&](int J) { return std::clamp(J / 2 + (J % 2 ? 1 : -1), 0, nyc - 1); };
  auto wrap_i = [&](int i) { return periodic ? ((i % nxc) + nxc) % nxc : std::clamp(i, 0, nxc - 1); };
  const int j0 = std::max(ys_ / 2 - 1, 0), j1 = std::min((ys_ + ym_ - 1) / 2 + 1, nyc - 1);
  const int i0 = xs_ / 2 - 1, i1 = (xs_ + xm_ - 1) / 2 + 1; // wrapped or clamped when read
  const int ni = i1 - i0 + 1, nj = j1 - j0 + 1;
  std::vector<PetscInt> from(static_cast<std::size_t>(ni) * nj * dof_);
  const GlobalIndex index(coarse.da_, dof_);
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i)
      for (int c = 0; c < dof_; ++c)
        from[(static_cast<std::size_t>(j - j0) * ni + (i - i0)) * dof_ + c] = index(wrap_i(i), j, c);
  core::PetscHandle<Vec, VecDestroy> local;
  core::PetscHandle<IS, ISDestroy> is_from;
  core::PetscHandle<VecScatter, VecScatterDestroy> scatter;
  GRANULAR_PETSC_CHECK(VecCreateSeq(PETSC_COMM_SELF, static_cast<PetscInt>(from.size()), local.out()));
  GRANULAR_PETSC_CHECK(ISCreateGeneral(PETSC_COMM_SELF, static_cast<PetscInt>(from.size()), from.data(),
                                       PETSC_USE_POINTER, is_from.out()));
  GRANULAR_PETSC_CHECK(VecScatterCreate(coarse.X_, is_from, local, nullptr, scatter.out()));
  GRANULAR_PETSC_CHECK(VecScatterBegin(scatter, coarse.X_, local, INSERT_VALUES, SCATTER_FORWARD));
  GRANULAR_PETSC_CHECK(VecScatterEnd(scatter, coarse.X_, local, INSERT_VALUES, SCATTER_FORWARD));
  const PetscScalar* a;
  GRANULAR_PETSC_CHECK(VecGetArrayRead(local, &a));
  // i as the fine cell gives it (I/2 or its neighbour, not yet wrapped or
  // clamped: the block holds the wrapped or clamped cell's values there).
  auto at = [&](int i, int j, int c) {
    return a[(static_cast<std::size_t>(j - j0) * ni + (i - i0)) * dof_ + c];
  };
  PetscScalar*** x;
  GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOF(da_, X_, &x));
  for (int J = ys_; J < ys_ + ym_; ++J)
    for (int I = xs_; I < xs_ + xm_; ++I)
    {
      // Bilinear in logical coordinates: 3/4 and 1/4 along j, then along i
      // (weights 9/16, 3/16, 3/16, 1/16), in the order of
      // granular.flow2d.sequence.prolong.
      const int jc = J / 2, jn = neighbour_j(J);
      const int ic = I / 2, in = I / 2 + (I % 2 ? 1 : -1);
      for (int c = 0; c < dof_; ++c)
      {
        const double here = 0.75 * at(ic, jc, c) + 0.25 * at(ic, jn, c);
        const double there = 0.75 * at(in, jc, c) + 0.25 * at(in, jn, c);
        x[J][I][c] = 0.75 * here + 0.25 * there;
      }
    }
  GRANULAR_PETSC_CHECK(DMDAVecRestoreArrayDOF(da_, X_, &x));
  GRANULAR_PETSC_CHECK(VecRestoreArrayRead(local, &a));
}

} // namespace granular::fv

namespace granular::fv
{

std::shared_ptr<FlowState2D> FlowSolver2D::snapshot() const
{
  auto s = std::make_shared<FlowState2D>();
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, s->x.out()));
  GRANULAR_PETSC_CHECK(VecCopy(X_, s->x));
  s->time = time_;
  return s;
}

void FlowSolver2D::restore(const FlowState2D& saved)
{
  PetscInt n = 0, m = 0;
  GRANULAR_PETSC_CHECK(VecGetSize(X_, &n));
  if (saved.x)
    GRANULAR_PETSC_CHECK(VecGetSize(saved.x, &m));
  PetscInt nl = 0, ml = 0;
  GRANULAR_PETSC_CHECK(VecGetLocalSize(X_, &nl));
  if (saved.x)
    GRANULAR_PETSC_CHECK(VecGetLocalSize(saved.x, &ml));
  int differs = n != m || nl != ml, any = 0;
  MPI_Allreduce(&differs, &any, 1, MPI_INT, MPI_MAX, comm_);
  if (any)
    throw core::InvalidArgument("state: a snapshot of another solver (" + std::to_string(m) + " unknowns, " +
                                std::to_string(n) + " here)");
  GRANULAR_PETSC_CHECK(VecCopy(saved.x, X_));
  time_ = saved.time;
}

void FlowSolver2D::scale_velocity(double factor)
{
  core::require(std::isfinite(factor), "factor", factor, "a finite number");
  // u and v are the first two of each cell's unknowns.
  PetscInt n = 0;
  PetscScalar* a;
  GRANULAR_PETSC_CHECK(VecGetLocalSize(X_, &n));
  GRANULAR_PETSC_CHECK(VecGetArray(X_, &a));
  for (PetscInt k = 0; k < n; k += dof_)
    a[k] *= factor, a[k + 1] *= factor;
  GRANULAR_PETSC_CHECK(VecRestoreArray(X_, &a));
}

} // namespace granular::fv
