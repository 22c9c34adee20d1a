// The 2D solver's state and fields on every rank: the state, the residual,
// cell viscosities and boundary values (for output and diagnostics).
#include "fv/flow2d_residual.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>

namespace granular::fv
{

std::vector<double> FlowSolver2D::boundary_values(Side side) const
{
  const MappedGrid2D& g = *problem_.grid;
  if (g.periodic_i() && (side == Side::west || side == Side::east))
    throw core::InvalidArgument("side: a grid periodic in i has no west or east boundary");
  std::vector<double> mine(6 * static_cast<std::size_t>(g.side_faces(side)), 0.0), all(mine.size());
  evaluate(X_, nullptr, &mine, side);
  // Each face belongs to one rank: the others contribute zeros.
  MPI_Allreduce(mine.data(), all.data(), static_cast<int>(mine.size()), MPI_DOUBLE, MPI_SUM, comm_);
  return all;
}

std::vector<double> FlowSolver2D::gather_natural(Vec v) const
{
  core::PetscHandle<Vec, VecDestroy> nat, all;
  core::PetscHandle<VecScatter, VecScatterDestroy> sc;
  GRANULAR_PETSC_CHECK(DMDACreateNaturalVector(da_, nat.out()));
  GRANULAR_PETSC_CHECK(DMDAGlobalToNaturalBegin(da_, v, INSERT_VALUES, nat));
  GRANULAR_PETSC_CHECK(DMDAGlobalToNaturalEnd(da_, v, INSERT_VALUES, nat));
  GRANULAR_PETSC_CHECK(VecScatterCreateToAll(nat, sc.out(), all.out()));
  GRANULAR_PETSC_CHECK(VecScatterBegin(sc, nat, all, INSERT_VALUES, SCATTER_FORWARD));
  GRANULAR_PETSC_CHECK(VecScatterEnd(sc, nat, all, INSERT_VALUES, SCATTER_FORWARD));
  PetscInt n;
  const PetscScalar* a;
  GRANULAR_PETSC_CHECK(VecGetSize(all, &n));
  GRANULAR_PETSC_CHECK(VecGetArrayRead(all, &a));
  std::vector<double> out(a, a + n);
  GRANULAR_PETSC_CHECK(VecRestoreArrayRead(all, &a));
  return out;
}

std::vector<double> FlowSolver2D::state() const { return gather_natural(X_); }

void FlowSolver2D::set_state(const std::vector<double>& natural)
{
  const int nx = problem_.grid->nx(), ny = problem_.grid->ny();
  if (natural.size() != static_cast<std::size_t>(dof_) * nx * ny)
    throw core::InvalidArgument("state: " + std::to_string(natural.size()) + " values given, " +
                                std::to_string(dof_ * nx * ny) + " needed");
  PetscScalar*** x;
  GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOF(da_, X_, &x));
  for (int j = ys_; j < ys_ + ym_; ++j)
    for (int i = xs_; i < xs_ + xm_; ++i)
      for (int c = 0; c < dof_; ++c)
        x[j][i][c] = natural[(static_cast<std::size_t>(j) * nx + i) * dof_ + c];
  GRANULAR_PETSC_CHECK(DMDAVecRestoreArrayDOF(da_, X_, &x));
}

std::vector<double> FlowSolver2D::residual() const
{
  core::PetscHandle<Vec, VecDestroy> F;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, F.out()));
  evaluate(X_, F);
  return gather_natural(F);
}

std::vector<double> FlowSolver2D::cell_viscosity() const
{
  // Centre viscosities from the least-squares gradients: a diagnostic, so
  // computed on the gathered state with the owned-range geometry avoided.
  const std::vector<double> s = state();
  const MappedGrid2D& g = *problem_.grid;
  const int nx = g.nx(), ny = g.ny();
  std::vector<double> eta(static_cast<std::size_t>(nx) * ny);
  auto at = [&](int i, int j, int c) {
    const int iw = g.periodic_i() ? ((i % nx) + nx) % nx : i;
    return s[(static_cast<std::size_t>(j) * nx + iw) * dof_ + c];
  };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
    {
      if (masked(i, j))
        continue; // solid: no viscosity
      const Point2 c = g.centroid(i, j);
      double a = 0, b = 0, d = 0, r[2][2] = {{0, 0}, {0, 0}};
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di)
        {
          if ((di == 0 && dj == 0) || !fluid(i + di, j + dj))
            continue;
          const Point2 e = g.centroid(i + di, j + dj) - c;
          const double w = 1.0 / dot(e, e);
          a += w * e.x * e.x, b += w * e.x * e.y, d += w * e.y * e.y;
          for (int k = 0; k < 2; ++k)
          {
            const double dv = (at(i + di, j + dj, k) - at(i, j, k)) * w;
            r[k][0] += dv * e.x, r[k][1] += dv * e.y;
          }
        }
      const double det = a * d - b * b;
      Point2 gr[2];
      for (int k = 0; k < 2; ++k)
        gr[k] = {(d * r[k][0] - b * r[k][1]) / det, (-b * r[k][0] + a * r[k][1]) / det};
      const double dxx = gr[0].x, dyy = gr[1].y, dxy = 0.5 * (gr[0].y + gr[1].x);
      const double hoop = g.axisymmetric() ? at(i, j, 0) / c.x : 0.0;
      const double gd = std::sqrt(2.0 * (dxx * dxx + dyy * dyy + 2.0 * dxy * dxy + hoop * hoop));
      const std::size_t k = static_cast<std::size_t>(j) * nx + i;
      eta[k] = detail::factor_or_one(problem_.viscosity_factor_cells, k) *
               (dof_ == 4 ? detail::thermal_viscosity(*eyring_, at(i, j, 3))
                          : problem_.viscosity(gd, at(i, j, 2)));
    }
  return eta;
}

double FlowSolver2D::time_residual(int repeats) const
{
  core::PetscHandle<Vec, VecDestroy> F;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, F.out()));
  evaluate(X_, F);
  const double t0 = MPI_Wtime();
  for (int r = 0; r < repeats; ++r)
    evaluate(X_, F);
  return (MPI_Wtime() - t0) / std::max(repeats, 1);
}

} // namespace granular::fv
