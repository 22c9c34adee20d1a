#include "fv/flow2d.h"
#include "fv/flow2d_residual.h"

#include "core/context.h"
#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace granular::fv
{
namespace
{


// A theta from the wall law needs a friction wall under that law, and a law
// that gives a wall temperature.
void check_theta_wall_law(const BoundaryFace& f, const rheology::WallLaw* law)
{
  if (f.theta_kind != ThetaBoundaryKind::wall_law)
    return;
  if (f.kind != BoundaryKind::friction || f.a != 0.0 || !law)
    throw core::InvalidArgument("theta boundary: a theta from the wall law needs a friction wall with a wall law");
  if (!law->has_temperature())
    throw core::InvalidArgument("theta boundary: the wall law " + law->name() + " gives no wall temperature");
}

void check_size(const std::vector<double>& v, std::size_t n, const char* name)
{
  if (!v.empty() && v.size() != n)
    throw core::InvalidArgument(std::string(name) + ": " + std::to_string(v.size()) +
                                " values given, " + std::to_string(n) + " needed");
}

} // namespace

FlowSolver2D::FlowSolver2D(MPI_Comm comm, FlowProblem2D problem, const std::string& prefix)
    : comm_(comm), problem_(std::move(problem)), prefix_(prefix)
{
  if (!problem_.grid)
    throw core::InvalidArgument("grid: a flow problem needs a grid");
  const MappedGrid2D& g = *problem_.grid;
  const int nx = g.nx(), ny = g.ny();
  core::require(nx >= 2, "nx", nx, "[2, inf) for the 2D flow solver");
  core::require(ny >= 2, "ny", ny, "[2, inf) for the 2D flow solver");
  const TemperatureModel2D& tm = problem_.temperature;
  if (tm.enabled)
  {
    for (auto [name, v] : {std::pair{"rho", tm.rho}, {"d", tm.d}, {"eta_0", tm.eta_0}, {"k_0", tm.k_0},
                           {"theta_star", tm.theta_star}, {"heat_capacity", tm.heat_capacity}})
      core::require(v > 0.0 && std::isfinite(v), name, v, "(0, inf)");
    core::require(tm.friction >= 0.0 && std::isfinite(tm.friction), "friction", tm.friction, "[0, inf)");
    core::require(tm.shear_rate_min > 0.0 && std::isfinite(tm.shear_rate_min), "shear_rate_min",
                  tm.shear_rate_min, "(0, inf) 1/s");
    core::require(tm.viscosity_max >= 0.0 && std::isfinite(tm.viscosity_max), "viscosity_max",
                  tm.viscosity_max, "[0, inf) Pa s (0: no cap)");
    dof_ = 4;
  }
  else
    problem_.viscosity.validate();
  check_size(problem_.body_force, 2u * nx * ny, "body_force");
  check_size(problem_.viscosity_factor_cells, std::size_t(nx) * ny, "viscosity_factor_cells");
  check_size(problem_.viscosity_factor_i_faces, std::size_t(nx + 1) * ny,
             "viscosity_factor_i_faces");
  check_size(problem_.viscosity_factor_j_faces, std::size_t(nx) * (ny + 1),
             "viscosity_factor_j_faces");
  if (!problem_.mask.empty() && problem_.mask.size() != static_cast<std::size_t>(nx) * ny)
    throw core::InvalidArgument("mask: " + std::to_string(problem_.mask.size()) + " values given, " +
                                std::to_string(nx * ny) + " needed");
  if (!problem_.mask.empty() &&
      (problem_.mask_boundary.kind == BoundaryKind::traction || problem_.mask_boundary.kind == BoundaryKind::symmetry))
    throw core::InvalidArgument("mask_boundary: an obstacle's faces take a velocity, Navier or friction wall");
  const char* names[4] = {"boundary west", "boundary east", "boundary south", "boundary north"};
  for (int s = 0; s < 4; ++s)
  {
    const Side side = static_cast<Side>(s);
    if (g.periodic_i() && (side == Side::west || side == Side::east))
      continue;
    const std::size_t n = g.side_faces(side);
    if (problem_.boundary[s].size() != n)
      throw core::InvalidArgument(std::string(names[s]) + ": " +
                                  std::to_string(problem_.boundary[s].size()) +
                                  " faces given, " + std::to_string(n) + " needed");
    for (const BoundaryFace& f : problem_.boundary[s])
    {
      if (f.kind == BoundaryKind::navier_slip)
        core::require(f.a > 0.0 && std::isfinite(f.a), "slip_length", f.a,
                      "(0, inf) m (use a velocity boundary for no slip)");
      if (f.kind == BoundaryKind::friction)
      {
        core::require(f.a >= 0.0 && std::isfinite(f.a), "wall_friction", f.a,
                      "[0, inf) (0: the problem's wall law)");
        if (f.a == 0.0 && !problem_.wall_law)
          throw core::InvalidArgument("wall_law: a friction wall without a constant friction needs a wall law");
        if (f.a == 0.0)
          core::require(f.b > 0.0 && std::isfinite(f.b), "rho_p", f.b, "(0, inf) kg/m^3 for a wall law");
      }
      if (tm.enabled && f.theta_kind == ThetaBoundaryKind::fixed)
        core::require(f.theta > 0.0 && std::isfinite(f.theta), "theta", f.theta,
                      "(0, inf) m^2/s^2 on a boundary of fixed theta");
      if (tm.enabled)
        check_theta_wall_law(f, problem_.wall_law.get());
    }
  }
  core::require(problem_.pressure_stabilisation > 0.0, "pressure_stabilisation",
                problem_.pressure_stabilisation, "(0, inf)");
  core::require(problem_.reference_viscosity > 0.0 && std::isfinite(problem_.reference_viscosity),
                "reference_viscosity", problem_.reference_viscosity, "(0, inf) Pa s");

  core::hold_communicator(comm_);
  GRANULAR_PETSC_CHECK(DMDACreate2d(comm_, g.periodic_i() ? DM_BOUNDARY_PERIODIC : DM_BOUNDARY_NONE,
                                    DM_BOUNDARY_NONE, DMDA_STENCIL_BOX, nx, ny, PETSC_DECIDE,
                                    PETSC_DECIDE, dof_, 2, nullptr, nullptr, &da_));
  GRANULAR_PETSC_CHECK(DMSetOptionsPrefix(da_, prefix.c_str()));
  GRANULAR_PETSC_CHECK(DMSetUp(da_));
  GRANULAR_PETSC_CHECK(DMDASetFieldName(da_, 0, "u"));
  GRANULAR_PETSC_CHECK(DMDASetFieldName(da_, 1, "v"));
  GRANULAR_PETSC_CHECK(DMDASetFieldName(da_, 2, "p"));
  if (dof_ == 4)
    GRANULAR_PETSC_CHECK(DMDASetFieldName(da_, 3, "ln_theta"));
  PetscInt xs, ys, xm, ym, gxs, gys, gxm, gym;
  GRANULAR_PETSC_CHECK(DMDAGetCorners(da_, &xs, &ys, nullptr, &xm, &ym, nullptr));
  GRANULAR_PETSC_CHECK(DMDAGetGhostCorners(da_, &gxs, &gys, nullptr, &gxm, &gym, nullptr));
  xs_ = xs, ys_ = ys, xm_ = xm, ym_ = ym, gxs_ = gxs, gys_ = gys, gxm_ = gxm, gym_ = gym;
  setup_geometry();

  GRANULAR_PETSC_CHECK(DMCreateGlobalVector(da_, &X_));
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, &R_));
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, &Xprev_));
  GRANULAR_PETSC_CHECK(VecSet(X_, 0.0));
  GRANULAR_PETSC_CHECK(DMCreateMatrix(da_, &J_));
  GRANULAR_PETSC_CHECK(SNESCreate(comm_, &snes_));
  GRANULAR_PETSC_CHECK(SNESSetOptionsPrefix(snes_, prefix.c_str()));
  GRANULAR_PETSC_CHECK(SNESSetDM(snes_, da_));
  GRANULAR_PETSC_CHECK(SNESSetFunction(snes_, R_, &FlowSolver2D::form_function, this));
  {
    // The exact Jacobian unless -<prefix>jacobian fd asks for coloured
    // finite differences. The granular-temperature model keeps coloured
    // differences by default for now: from rest the silo's first
    // continuation step meets a direction its exact Jacobian barely sees
    // (Newton's steps stay large while the residual stalls at 2e-8 of the
    // first) and takes 64 iterations where differences take 5 (README).
    char kind[16] = "exact";
    if (tm.enabled)
      std::snprintf(kind, sizeof kind, "fd");
    PetscBool set = PETSC_FALSE;
    GRANULAR_PETSC_CHECK(PetscOptionsGetString(nullptr, prefix.c_str(), "-jacobian", kind, sizeof kind, &set));
    const std::string k(kind);
    if (k != "exact" && k != "fd")
      throw core::InvalidArgument("-" + prefix + "jacobian = " + k + ": exact or fd");
    exact_jacobian_ = k == "exact";
  }
  set_jacobian(snes_, J_);
  // MUMPS's workspace estimate does not foresee the fill that pivoting on
  // the saddle-point rows brings: give it room unless the user chose.
  {
    const std::string name = "-" + prefix + "mat_mumps_icntl_14";
    PetscBool set = PETSC_FALSE;
    GRANULAR_PETSC_CHECK(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &set));
    if (!set)
      GRANULAR_PETSC_CHECK(PetscOptionsSetValue(nullptr, name.c_str(), "200"));
  }
  // The DMDA colouring of a periodic direction needs nx divisible by
  // 2 width + 1 = 5; otherwise colour the matrix graph instead.
  if (g.periodic_i() && nx % 5 != 0)
    GRANULAR_PETSC_CHECK(
        PetscOptionsSetValue(nullptr, ("-" + prefix + "snes_fd_color_use_mat").c_str(), "1"));
  // Absolute tolerance: round-off level of the forcing (the residual at
  // rest holds the body forces and the imposed boundary data), so that a
  // continuation step starting close to its solution still stops.
  {
    GRANULAR_PETSC_CHECK(VecSet(X_, 0.0));
    evaluate(X_, R_);
    PetscReal forcing = 0.0;
    GRANULAR_PETSC_CHECK(VecNorm(R_, NORM_2, &forcing));
    abstol_ = forcing > 0.0 ? 1e-11 * forcing : 1e-50;
  }
  configure_newton(snes_);
  GRANULAR_PETSC_CHECK(SNESSetFromOptions(snes_));
}

void FlowSolver2D::configure_newton(SNES snes) const
{
  // Defaults that converge without user options: a direct solve (MUMPS
  // pivots, which the saddle-point rows need) inside a line-search Newton.
  KSP ksp;
  PC pc;
  GRANULAR_PETSC_CHECK(SNESGetKSP(snes, &ksp));
  GRANULAR_PETSC_CHECK(KSPSetType(ksp, KSPPREONLY));
  GRANULAR_PETSC_CHECK(KSPGetPC(ksp, &pc));
  GRANULAR_PETSC_CHECK(PCSetType(pc, PCLU));
  GRANULAR_PETSC_CHECK(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  GRANULAR_PETSC_CHECK(SNESSetTolerances(snes, abstol_, 1e-10, 0.0, 50, 100000));
  GRANULAR_PETSC_CHECK(SNESSetConvergenceTest(snes, &FlowSolver2D::converged_at_round_off,
                                              const_cast<FlowSolver2D*>(this), nullptr));
}

PetscErrorCode FlowSolver2D::converged_at_round_off(SNES snes, PetscInt it, PetscReal xnorm, PetscReal snorm,
                                                    PetscReal fnorm, SNESConvergedReason* reason, void* ctx)
{
  // PETSc's tests first (rtol 1e-10, the forcing's abstol, iterations).
  PetscCall(SNESConvergedDefault(snes, it, xnorm, snorm, fnorm, reason, nullptr));
  // With the exact Jacobian Newton converges quadratically down to the
  // residual's round-off floor, which the cancellation of large terms
  // (hydrostatic pressures, capped viscosities) can put above rtol times
  // the first residual; there the line search only crawls. A residual a
  // millionth of the first and a step that no longer moves the state in
  // its tenth digit is that floor: converged.
  auto* self = static_cast<FlowSolver2D*>(ctx);
  if (it == 0)
    self->newton_initial_norm_ = fnorm;
  else if (*reason == SNES_CONVERGED_ITERATING && fnorm <= 1e-6 * self->newton_initial_norm_ &&
           snorm <= 1e-10 * xnorm)
    *reason = SNES_CONVERGED_SNORM_RELATIVE;
  return 0;
}

void FlowSolver2D::release_factorisation()
{
  PetscMPIInt size = 1;
  MPI_Comm_size(comm_, &size);
  if (size == 1)
    return; // nothing collective in a serial clean-up: keep the symbolic factorisation
  SNES ts_snes = nullptr;
  if (ts_)
    GRANULAR_PETSC_CHECK(TSGetSNES(ts_, &ts_snes));
  for (SNES s : {snes_, ts_snes})
  {
    if (!s)
      continue;
    KSP ksp;
    PC pc;
    GRANULAR_PETSC_CHECK(SNESGetKSP(s, &ksp));
    GRANULAR_PETSC_CHECK(KSPGetPC(ksp, &pc));
    GRANULAR_PETSC_CHECK(PCReset(pc));
  }
}

FlowSolver2D::FactorisationGuard::~FactorisationGuard()
{
  try
  {
    solver->release_factorisation();
  }
  catch (...)
  {
    // Only on the way out of a failed solve, which reports its own error.
  }
}

FlowSolver2D::~FlowSolver2D()
{
  // After PetscFinalize (Python's exit handlers may run it before the last
  // solver is collected) PETSc objects are gone already.
  PetscBool finalized = PETSC_FALSE;
  PetscFinalized(&finalized);
  if (finalized)
    return;
  // Destruction order: the solvers hold references to the DM and matrix.
  TSDestroy(&ts_);
  SNESDestroy(&snes_);
  MatDestroy(&Jts_);
  MatDestroy(&J_);
  VecDestroy(&X_);
  VecDestroy(&R_);
  VecDestroy(&Xprev_);
  DMDestroy(&da_ts_);
  DMDestroy(&da_);
}

std::array<int, 4> FlowSolver2D::ownership() const { return {xs_, ys_, xm_, ym_}; }

const FlowSolver2D::CellGeometry& FlowSolver2D::geom(int i, int j) const
{
  return geometry_[static_cast<std::size_t>(j - gys_) * gxm_ + (i - gxs_)];
}

bool FlowSolver2D::masked(int i, int j) const
{
  const MappedGrid2D& g = *problem_.grid;
  if (problem_.mask.empty() || !g.has_cell(i, j))
    return false;
  const int nx = g.nx();
  const int iw = g.periodic_i() ? ((i % nx) + nx) % nx : i;
  return problem_.mask[static_cast<std::size_t>(j) * nx + iw] != 0;
}

bool FlowSolver2D::fluid(int i, int j) const
{
  return problem_.grid->has_cell(i, j) && !masked(i, j);
}

void FlowSolver2D::setup_geometry()
{
  const MappedGrid2D& g = *problem_.grid;
  geometry_.assign(static_cast<std::size_t>(gxm_) * gym_, CellGeometry{});
  for (int j = gys_; j < gys_ + gym_; ++j)
    for (int i = gxs_; i < gxs_ + gxm_; ++i)
    {
      if (!g.has_cell(i, j))
        continue;
      CellGeometry& c = geometry_[static_cast<std::size_t>(j - gys_) * gxm_ + (i - gxs_)];
      c.c = g.centroid(i, j);
      c.volume = g.volume(i, j);
      c.area = g.area(i, j);
    }
  // Least-squares gradients (weights 1/|d|^2 over the 3 x 3 neighbourhood)
  // for the cells within one of the owned range: their neighbours are all
  // in the ghosted patch.
  for (int j = std::max(gys_, ys_ - 1); j < std::min(gys_ + gym_, ys_ + ym_ + 1); ++j)
    for (int i = std::max(gxs_, xs_ - 1); i < std::min(gxs_ + gxm_, xs_ + xm_ + 1); ++i)
    {
      if (!fluid(i, j))
        continue;
      CellGeometry& c = geometry_[static_cast<std::size_t>(j - gys_) * gxm_ + (i - gxs_)];
      double a = 0.0, b = 0.0, d = 0.0;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di)
        {
          if ((di == 0 && dj == 0) || !fluid(i + di, j + dj))
            continue;
          const Point2 e = geom(i + di, j + dj).c - c.c;
          const double w = 1.0 / dot(e, e);
          a += w * e.x * e.x, b += w * e.x * e.y, d += w * e.y * e.y;
        }
      const double det = a * d - b * b;
      // A cell walled in by solid on all but one line of neighbours has no
      // two-dimensional least-squares gradient: it keeps a zero one.
      if (!(det > 1e-12 * (a + d) * (a + d)))
        continue;
      c.lsq[0] = d / det, c.lsq[1] = -b / det, c.lsq[2] = a / det;
      c.has_lsq = true;
    }
}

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

std::vector<double> FlowSolver2D::gather_natural(Vec v) const
{
  Vec nat, all;
  VecScatter sc;
  GRANULAR_PETSC_CHECK(DMDACreateNaturalVector(da_, &nat));
  GRANULAR_PETSC_CHECK(DMDAGlobalToNaturalBegin(da_, v, INSERT_VALUES, nat));
  GRANULAR_PETSC_CHECK(DMDAGlobalToNaturalEnd(da_, v, INSERT_VALUES, nat));
  GRANULAR_PETSC_CHECK(VecScatterCreateToAll(nat, &sc, &all));
  GRANULAR_PETSC_CHECK(VecScatterBegin(sc, nat, all, INSERT_VALUES, SCATTER_FORWARD));
  GRANULAR_PETSC_CHECK(VecScatterEnd(sc, nat, all, INSERT_VALUES, SCATTER_FORWARD));
  PetscInt n;
  const PetscScalar* a;
  GRANULAR_PETSC_CHECK(VecGetSize(all, &n));
  GRANULAR_PETSC_CHECK(VecGetArrayRead(all, &a));
  std::vector<double> out(a, a + n);
  GRANULAR_PETSC_CHECK(VecRestoreArrayRead(all, &a));
  VecScatterDestroy(&sc);
  VecDestroy(&all);
  VecDestroy(&nat);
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
  Vec F;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, &F));
  evaluate(X_, F);
  std::vector<double> out = gather_natural(F);
  VecDestroy(&F);
  return out;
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
               (dof_ == 4 ? detail::thermal_viscosity(problem_.temperature, at(i, j, 3))
                          : problem_.viscosity(gd, at(i, j, 2)));
    }
  return eta;
}

double FlowSolver2D::time_residual(int repeats) const
{
  Vec F;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, &F));
  evaluate(X_, F);
  const double t0 = MPI_Wtime();
  for (int r = 0; r < repeats; ++r)
    evaluate(X_, F);
  const double t = (MPI_Wtime() - t0) / std::max(repeats, 1);
  VecDestroy(&F);
  return t;
}

void FlowSolver2D::set_boundary(Side side, std::vector<BoundaryFace> faces)
{
  const MappedGrid2D& g = *problem_.grid;
  if (g.periodic_i() && (side == Side::west || side == Side::east))
    throw core::InvalidArgument("side: a grid periodic in i has no west or east boundary");
  if (faces.size() != static_cast<std::size_t>(g.side_faces(side)))
    throw core::InvalidArgument("boundary: " + std::to_string(faces.size()) + " faces given, " +
                                std::to_string(g.side_faces(side)) + " needed");
  for (const BoundaryFace& f : faces)
  {
    if (f.kind == BoundaryKind::navier_slip)
      core::require(f.a > 0.0 && std::isfinite(f.a), "slip_length", f.a, "(0, inf) m");
    if (problem_.temperature.enabled && f.theta_kind == ThetaBoundaryKind::fixed)
      core::require(f.theta > 0.0 && std::isfinite(f.theta), "theta", f.theta, "(0, inf) m^2/s^2");
    if (problem_.temperature.enabled)
      check_theta_wall_law(f, problem_.wall_law.get());
  }
  // A traction boundary fixes the pressure level: the pin must not change.
  const auto has_traction = [](const std::vector<BoundaryFace>& v) {
    for (const BoundaryFace& f : v)
      if (f.kind == BoundaryKind::traction)
        return true;
    return false;
  };
  if (has_traction(faces) != has_traction(problem_.boundary[static_cast<int>(side)]))
    throw core::InvalidArgument("boundary: set_boundary cannot add or remove traction faces");
  problem_.boundary[static_cast<int>(side)] = std::move(faces);
}

void FlowSolver2D::set_temperature(const TemperatureModel2D& temperature)
{
  if (!problem_.temperature.enabled || !temperature.enabled)
    throw core::InvalidArgument("temperature: the solver was made without (or with) the temperature model");
  core::require(temperature.viscosity_max >= 0.0 && std::isfinite(temperature.viscosity_max),
                "viscosity_max", temperature.viscosity_max, "[0, inf) Pa s (0: no cap)");
  problem_.temperature = temperature;
}

void FlowSolver2D::set_viscosity(const rheology::GeneralizedNewtonian& viscosity)
{
  viscosity.validate();
  problem_.viscosity = viscosity;
}

FlowSolver2D::Attempt FlowSolver2D::newton()
{
  Attempt a;
  const PetscErrorCode ierr = SNESSolve(snes_, nullptr, X_);
  SNESConvergedReason reason = SNES_DIVERGED_FUNCTION_DOMAIN;
  if (ierr == 0)
    GRANULAR_PETSC_CHECK(SNESGetConvergedReason(snes_, &reason));
  PetscInt its = 0, lits = 0;
  SNESGetIterationNumber(snes_, &its);
  SNESGetLinearSolveIterations(snes_, &lits);
  a.its = its, a.lits = lits;
  a.reason = ierr == 0 ? SNESConvergedReasons[reason] : "PETSc error in SNESSolve";
  a.converged = ierr == 0 && reason > 0;
  return a;
}

double FlowSolver2D::residual_norm()
{
  const double dt = ptc_dt_;
  ptc_dt_ = 0.0;
  evaluate(X_, R_);
  ptc_dt_ = dt;
  PetscReal n = 0.0;
  GRANULAR_PETSC_CHECK(VecNorm(R_, NORM_2, &n));
  return n;
}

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
  catch (const std::exception&)
  {
    // A law refused a state mid-step: a domain error, so that Newton's
    // line search backs off (and the step fails cleanly if it cannot).
    SNES snes;
    if (TSGetSNES(ts, &snes) == 0)
      SNESSetFunctionDomainError(snes);
  }
  self->xdot_ = nullptr;
  return ierr;
}

FlowSolveReport FlowSolver2D::step(double dt) { return advance(dt, dt, "beuler"); }

FlowSolveReport FlowSolver2D::advance(double duration, double dt, const std::string& method)
{
  core::require(duration > 0.0 && std::isfinite(duration), "duration", duration, "(0, inf) s");
  core::require(dt > 0.0 && std::isfinite(dt), "dt", dt, "(0, inf) s");
  if (!problem_.temperature.enabled)
    core::require(problem_.density > 0.0 && std::isfinite(problem_.density), "density", problem_.density,
                  "(0, inf) kg/m^3 for a transient");
  if (!ts_)
  {
    GRANULAR_PETSC_CHECK(TSCreate(comm_, &ts_));
    GRANULAR_PETSC_CHECK(TSSetOptionsPrefix(ts_, prefix_.c_str()));
    // A clone of the grid's DM: the DM stores its solver's nonlinear
    // function, and TS's would replace the steady solver's on a shared one.
    GRANULAR_PETSC_CHECK(DMClone(da_, &da_ts_));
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
    GRANULAR_PETSC_CHECK(DMCreateMatrix(da_ts_, &Jts_));
    if (exact_jacobian_)
      GRANULAR_PETSC_CHECK(TSSetIJacobian(ts_, Jts_, Jts_, &FlowSolver2D::form_ijacobian, this));
    else
      GRANULAR_PETSC_CHECK(SNESSetJacobian(snes, Jts_, Jts_, SNESComputeJacobianDefaultColor, nullptr));
    configure_newton(snes);
    TSAdapt adapt;
    GRANULAR_PETSC_CHECK(TSGetAdapt(ts_, &adapt));
    GRANULAR_PETSC_CHECK(TSAdaptSetType(adapt, TSADAPTNONE));
    // A failed step is reported (and the state restored), not a PETSc error.
    GRANULAR_PETSC_CHECK(TSSetErrorIfStepFails(ts_, PETSC_FALSE));
    GRANULAR_PETSC_CHECK(TSSetExactFinalTime(ts_, TS_EXACTFINALTIME_MATCHSTEP));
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
  const PetscErrorCode ierr = TSSolve(ts_, X_);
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
  rep.reason = ierr == 0 ? TSConvergedReasons[reason] : "PETSc error in TSSolve";
  PetscReal n = 0.0;
  if (ierr == 0)
    GRANULAR_PETSC_CHECK(VecNorm(X_, NORM_INFINITY, &n));
  rep.converged = ierr == 0 && reason > 0 && std::isfinite(n);
  rep.time = MPI_Wtime() - t0;
  if (!rep.converged)
  {
    GRANULAR_PETSC_CHECK(VecCopy(Xprev_, X_));
    throw core::SolverError("2D flow: the transient (" + method + ", dt " + core::fmt(dt) + " s) failed at t = " +
                            core::fmt(t_end) + " s, " + core::fmt(t_end - time_) + " s into the " +
                            core::fmt(duration) + " s asked for (" + rep.reason + ", " + std::to_string(steps) +
                            " steps, " + std::to_string(its) +
                            " Newton iterations); the state is left at the start: try a shorter step");
  }
  time_ += duration;
  rep.simulated_time = time_;
  // The end state's steady residual, for the report.
  rep.residual_norm = residual_norm();
  return rep;
}

FlowSolveReport FlowSolver2D::solve()
{
  const FactorisationGuard release{this};
  FlowSolveReport rep;
  const double t0 = MPI_Wtime();
  Vec good;
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, &good));
  GRANULAR_PETSC_CHECK(VecCopy(X_, good));
  rep.initial_residual_norm = residual_norm();
  Attempt a = newton();
  rep.newton_iterations = a.its, rep.linear_iterations = a.lits, rep.reason = a.reason;
  bool ok = a.converged && std::isfinite(rep.residual_norm = residual_norm());

  PetscReal dt0 = 1e-2;
  PetscInt max_steps = 200;
  GRANULAR_PETSC_CHECK(PetscOptionsGetReal(nullptr, prefix_.c_str(), "-ptc_initial_dt", &dt0, nullptr));
  GRANULAR_PETSC_CHECK(PetscOptionsGetInt(nullptr, prefix_.c_str(), "-ptc_max_steps", &max_steps, nullptr));
  if (!ok && max_steps > 0)
  {
    // Pseudo-transient continuation from the last good state.
    GRANULAR_PETSC_CHECK(VecCopy(good, X_));
    Vec trial;
    GRANULAR_PETSC_CHECK(VecDuplicate(X_, &trial));
    double dt = dt0, fnorm = rep.initial_residual_norm;
    for (int step = 0; step < max_steps && !ok; ++step)
    {
      GRANULAR_PETSC_CHECK(VecCopy(X_, Xprev_));
      ptc_dt_ = dt;
      const Attempt p = newton();
      ptc_dt_ = 0.0;
      rep.newton_iterations += p.its, rep.linear_iterations += p.lits;
      ++rep.pseudo_transient_steps;
      const double fn = p.converged ? residual_norm() : NAN;
      if (!std::isfinite(fn))
      {
        GRANULAR_PETSC_CHECK(VecCopy(Xprev_, X_));
        dt *= 0.2;
        if (dt < 1e-10 * dt0)
          break;
        continue;
      }
      // Switched evolution relaxation: dt grows as the residual falls.
      dt *= std::clamp(fnorm / fn, 0.5, 10.0) * 1.2;
      fnorm = fn;
      if (step % 4 == 3 || dt > 1e4)
      {
        // Newton from here; back to the relaxed state if it fails.
        GRANULAR_PETSC_CHECK(VecCopy(X_, trial));
        const Attempt q = newton();
        rep.newton_iterations += q.its, rep.linear_iterations += q.lits;
        rep.reason = q.reason;
        ok = q.converged && std::isfinite(rep.residual_norm = residual_norm());
        if (!ok)
          GRANULAR_PETSC_CHECK(VecCopy(trial, X_));
      }
    }
    VecDestroy(&trial);
    if (!ok)
      rep.residual_norm = residual_norm();
  }
  rep.time = MPI_Wtime() - t0;
  if (ok)
  {
    rep.converged = true;
    VecDestroy(&good);
    return rep;
  }
  const int its = rep.newton_iterations, lits = rep.linear_iterations;
  // Where the residual is largest, for the message (R_ holds the residual
  // of the failed iterate); then back to the last good state, carrying it.
  const std::vector<double> failed = state();
  std::vector<double> r = gather_natural(R_);
  GRANULAR_PETSC_CHECK(VecCopy(good, X_));
  VecDestroy(&good);
  std::ostringstream msg;
  msg << "2D flow: Newton did not converge (" << rep.reason << ") after " << its
      << " iterations and " << lits << " linear iterations";
  if (rep.pseudo_transient_steps > 0)
    msg << " (with " << rep.pseudo_transient_steps << " pseudo-transient steps)";
  msg << "; residual " << rep.residual_norm << " from " << rep.initial_residual_norm;
  const int nx = problem_.grid->nx();
  if (!r.empty())
  {
    std::size_t kmax = 0;
    for (std::size_t k = 1; k < r.size(); ++k)
      if (!(std::abs(r[k]) <= std::abs(r[kmax])))
        kmax = k;
    const int cell = static_cast<int>(kmax / dof_), comp = static_cast<int>(kmax % dof_);
    const int ci = cell % nx, cj = cell / nx;
    const Point2 c = problem_.grid->centroid(ci, cj);
    const char* eq[4] = {"x momentum", "y momentum", "continuity", "energy (ln theta)"};
    msg << "; largest residual in the " << eq[comp] << " of cell (" << ci << ", " << cj
        << ") at (" << c.x << ", " << c.y << ")";
  }
  msg << ". The state is left at the last converged one.";
  core::SolverError::Iterate it;
  const char* names[4] = {"u", "v", "p", "ln_theta"};
  for (int c = 0; c < dof_; ++c)
  {
    std::vector<double> field(failed.size() / dof_);
    for (std::size_t k = 0; k < field.size(); ++k)
      field[k] = failed[dof_ * k + c];
    it.emplace_back(names[c], std::move(field));
  }
  throw core::SolverError(msg.str(), std::move(it));
}

} // namespace granular::fv
