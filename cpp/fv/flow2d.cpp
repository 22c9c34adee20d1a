#include "fv/flow2d.h"
#include "fv/flow2d_residual.h"

#include "core/context.h"
#include "core/error.h"

#include <algorithm>
#include <cmath>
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
  if (f.kind != BoundaryKind::friction || f.wall_friction != 0.0 || !law)
    throw core::InvalidArgument(
        "theta boundary: a theta from the wall law needs a friction wall with a wall law");
  if (!law->has_temperature())
    throw core::InvalidArgument("theta boundary: the wall law " + law->name() + " gives no wall temperature");
}

void check_size(const std::vector<double>& v, std::size_t n, const char* name)
{
  if (!v.empty() && v.size() != n)
    throw core::InvalidArgument(std::string(name) + ": " + std::to_string(v.size()) + " values given, " +
                                std::to_string(n) + " needed");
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
    for (auto [name, v] : {std::pair{"rho", tm.rho},
                           {"d", tm.d},
                           {"eta_0", tm.eta_0},
                           {"k_0", tm.k_0},
                           {"theta_star", tm.theta_star},
                           {"heat_capacity", tm.heat_capacity}})
      core::require(v > 0.0 && std::isfinite(v), name, v, "(0, inf)");
    core::require(tm.friction >= 0.0 && std::isfinite(tm.friction), "friction", tm.friction, "[0, inf)");
    core::require(tm.shear_rate_min > 0.0 && std::isfinite(tm.shear_rate_min), "shear_rate_min",
                  tm.shear_rate_min, "(0, inf) 1/s");
    make_eyring();
    dof_ = 4;
  }
  else
    problem_.viscosity.validate();
  check_size(problem_.body_force, 2u * nx * ny, "body_force");
  check_size(problem_.viscosity_factor_cells, std::size_t(nx) * ny, "viscosity_factor_cells");
  check_size(problem_.viscosity_factor_i_faces, std::size_t(nx + 1) * ny, "viscosity_factor_i_faces");
  check_size(problem_.viscosity_factor_j_faces, std::size_t(nx) * (ny + 1), "viscosity_factor_j_faces");
  if (!problem_.mask.empty() && problem_.mask.size() != static_cast<std::size_t>(nx) * ny)
    throw core::InvalidArgument("mask: " + std::to_string(problem_.mask.size()) + " values given, " +
                                std::to_string(nx * ny) + " needed");
  if (!problem_.mask.empty() && (problem_.mask_boundary.kind == BoundaryKind::traction ||
                                 problem_.mask_boundary.kind == BoundaryKind::symmetry))
    throw core::InvalidArgument(
        "mask_boundary: an obstacle's faces take a velocity, Navier or friction wall");
  const char* names[4] = {"boundary west", "boundary east", "boundary south", "boundary north"};
  for (int s = 0; s < 4; ++s)
  {
    const Side side = static_cast<Side>(s);
    if (g.periodic_i() && (side == Side::west || side == Side::east))
      continue;
    const std::size_t n = g.side_faces(side);
    if (problem_.boundary[s].size() != n)
      throw core::InvalidArgument(std::string(names[s]) + ": " + std::to_string(problem_.boundary[s].size()) +
                                  " faces given, " + std::to_string(n) + " needed");
    for (const BoundaryFace& f : problem_.boundary[s])
    {
      if (f.kind == BoundaryKind::navier_slip)
        core::require(f.slip_length > 0.0 && std::isfinite(f.slip_length), "slip_length", f.slip_length,
                      "(0, inf) m (use a velocity boundary for no slip)");
      if (f.kind == BoundaryKind::friction)
      {
        core::require(f.wall_friction >= 0.0 && std::isfinite(f.wall_friction), "wall_friction",
                      f.wall_friction, "[0, inf) (0: the problem's wall law)");
        if (f.wall_friction == 0.0 && !problem_.wall_law)
          throw core::InvalidArgument(
              "wall_law: a friction wall without a constant friction needs a wall law");
        if (f.wall_friction == 0.0)
          core::require(f.grain_density > 0.0 && std::isfinite(f.grain_density), "rho_p", f.grain_density,
                        "(0, inf) kg/m^3 for a wall law");
        core::require(f.grain_size >= 0.0 && std::isfinite(f.grain_size), "d", f.grain_size,
                      "[0, inf) m (0: I = 0)");
      }
      if (tm.enabled && f.theta_kind == ThetaBoundaryKind::fixed)
        core::require(f.theta > 0.0 && std::isfinite(f.theta), "theta", f.theta,
                      "(0, inf) m^2/s^2 on a boundary of fixed theta");
      if (tm.enabled)
        check_theta_wall_law(f, problem_.wall_law.get());
    }
  }
  if (problem_.inertia && !tm.enabled)
    core::require(problem_.density > 0.0 && std::isfinite(problem_.density), "density", problem_.density,
                  "(0, inf) kg/m^3 with inertia");
  core::require(problem_.pressure_stabilisation > 0.0, "pressure_stabilisation",
                problem_.pressure_stabilisation, "(0, inf)");
  core::require(problem_.reference_viscosity > 0.0 && std::isfinite(problem_.reference_viscosity),
                "reference_viscosity", problem_.reference_viscosity, "(0, inf) Pa s");

  core::hold_communicator(comm_);
  GRANULAR_PETSC_CHECK(DMDACreate2d(comm_, g.periodic_i() ? DM_BOUNDARY_PERIODIC : DM_BOUNDARY_NONE,
                                    DM_BOUNDARY_NONE, DMDA_STENCIL_BOX, nx, ny, PETSC_DECIDE, PETSC_DECIDE,
                                    dof_, 2, nullptr, nullptr, da_.out()));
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

  GRANULAR_PETSC_CHECK(DMCreateGlobalVector(da_, X_.out()));
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, R_.out()));
  GRANULAR_PETSC_CHECK(VecDuplicate(X_, Xprev_.out()));
  GRANULAR_PETSC_CHECK(VecSet(X_, 0.0));
  GRANULAR_PETSC_CHECK(SNESCreate(comm_, snes_.out()));
  GRANULAR_PETSC_CHECK(SNESSetOptionsPrefix(snes_, prefix.c_str()));
  GRANULAR_PETSC_CHECK(SNESSetDM(snes_, da_));
  GRANULAR_PETSC_CHECK(SNESSetFunction(snes_, R_, &FlowSolver2D::form_function, this));
  {
    // The exact Jacobian unless -<prefix>jacobian fd asks for coloured
    // finite differences.
    char kind[16] = "exact";
    PetscBool set = PETSC_FALSE;
    GRANULAR_PETSC_CHECK(
        PetscOptionsGetString(nullptr, prefix.c_str(), "-jacobian", kind, sizeof kind, &set));
    const std::string k(kind);
    if (k != "exact" && k != "fd")
      throw core::InvalidArgument("-" + prefix + "jacobian = " + k + ": exact or fd");
    exact_jacobian_ = k == "exact";
  }
  choose_linear_solver();
  J_.reset(create_newton_matrix(da_));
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
  configure_newton(snes_, true);
  GRANULAR_PETSC_CHECK(SNESSetFromOptions(snes_));
}

PetscErrorCode FlowSolver2D::converged_at_round_off(SNES snes, PetscInt it, PetscReal xnorm, PetscReal snorm,
                                                    PetscReal fnorm, SNESConvergedReason* reason, void* ctx)
{
  // PETSc's tests first (rtol 1e-10, the forcing's abstol, iterations).
  PetscCall(SNESConvergedDefault(snes, it, xnorm, snorm, fnorm, reason, nullptr));
  // With the exact Jacobian Newton converges quadratically down to the
  // residual's round-off floor, which the cancellation of large terms
  // (hydrostatic pressures, capped viscosities) can put above rtol times
  // the first residual, or to where an unknown hardly matters any more
  // (ln theta in a cold jammed zone); there the line search only crawls.
  // A residual a millionth of the first that the last step lowered by
  // less than a tenth is that floor: converged.
  auto* self = static_cast<FlowSolver2D*>(ctx);
  if (it == 0)
    self->newton_initial_norm_ = fnorm;
  else if (*reason == SNES_CONVERGED_ITERATING && fnorm <= 1e-6 * self->newton_initial_norm_ &&
           fnorm >= 0.9 * self->newton_last_norm_)
    *reason = SNES_CONVERGED_FNORM_RELATIVE;
  self->newton_last_norm_ = fnorm;
  (void)snorm;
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
  for (SNES s : {snes_.get(), ts_snes})
    if (s)
      reset_preconditioner(s);
}

void reset_preconditioner(SNES snes)
{
  KSP ksp;
  PC pc;
  GRANULAR_PETSC_CHECK(SNESGetKSP(snes, &ksp));
  GRANULAR_PETSC_CHECK(KSPGetPC(ksp, &pc));
  GRANULAR_PETSC_CHECK(PCReset(pc));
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

FlowSolver2D::~FlowSolver2D() = default; // the handles destroy their objects (unless PETSc is finalised)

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

bool FlowSolver2D::fluid(int i, int j) const { return problem_.grid->has_cell(i, j) && !masked(i, j); }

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
      core::require(f.slip_length > 0.0 && std::isfinite(f.slip_length), "slip_length", f.slip_length,
                    "(0, inf) m");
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
  const TemperatureModel2D previous = problem_.temperature;
  problem_.temperature = temperature;
  try
  {
    make_eyring();
  }
  catch (...)
  {
    problem_.temperature = previous;
    throw;
  }
}

void FlowSolver2D::make_eyring()
{
  const TemperatureModel2D& tm = problem_.temperature;
  rheology::Regularization reg;
  reg.eta_max = tm.viscosity_max;
  reg.cap_form = rheology::CapForm::smooth;
  core::require(std::isfinite(tm.viscosity_max) && tm.viscosity_max > 0.0, "viscosity_max", tm.viscosity_max,
                "(rho d^2 eta_0, inf) Pa s: the Eyring viscosity is always capped");
  eyring_ = std::make_unique<rheology::EyringTemperatureModel>(tm.rho, tm.d, tm.eta_0, tm.k_0, tm.theta_star,
                                                               tm.friction, reg);
}

void FlowSolver2D::set_viscosity(const rheology::GeneralizedNewtonian& viscosity)
{
  viscosity.validate();
  problem_.viscosity = viscosity;
}

} // namespace granular::fv
