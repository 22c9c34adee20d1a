// Steady incompressible generalised-Newtonian flow on a mapped 2D grid
// (planar or axisymmetric), distributed with a PETSc DMDA and solved by
// Newton (SNES).
//
// Discretisation: cell-centred finite volumes, u, v, p collocated at the
// cell centroids (three degrees of freedom per DMDA node). Viscous fluxes
// use the face gradient from two differences (centre to centre across the
// face, vertex to vertex along it; vertex values are cell averages, or the
// boundary values on the boundary), so that non-orthogonal grids keep second
// order; the viscosity is evaluated at the face from that gradient. Mass
// fluxes carry a Rhie-Chow pressure correction, which removes checkerboard
// pressure modes and vanishes (to third order) for smooth pressures. The
// stencil reaches two cells (the correction uses the neighbour's pressure
// gradient), so the DMDA has a box stencil of width 2. The Jacobian is
// exact: the residual is one template (flow2d_residual.h) differentiated
// in forward mode with dual numbers seeded by a colouring of that stencil
// (flow2d_jacobian.cpp); coloured finite differences remain an option.
//
// The residual is assembled from per-face fluxes so that more fields (theta,
// phi) can be added as further degrees of freedom per node.
#pragma once

#include "core/petsc_handle.h"
#include "fv/mapped_grid2d.h"
#include "rheology/generalized_newtonian.h"
#include "rheology/temperature_model.h"
#include "rheology/wall_laws.h"

#include <petscdmda.h>
#include <petscsnes.h>
#include <petscts.h>

#include <array>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace granular::fv
{

enum class BoundaryKind
{
  velocity = 0,    ///< the imposed velocity (walls, inlets, outlets)
  navier_slip = 1, ///< u_t - u_w,t = slip_length du_t/dn against the wall's velocity, no normal flow
  traction = 2,    ///< the imposed traction sigma.n (0: a stress-free surface)
  symmetry = 3,    ///< no normal velocity, no shear traction (also the axis r = 0)
  friction = 4     ///< impermeable, tau_w = mu_w sigma_n against the slip: the constant
                   ///< wall_friction, or (wall_friction 0) the problem's wall law
                   ///< mu_w(v', I), v' = v_s / sqrt(sigma_n / grain_density)
};

/// Conditions on the granular temperature theta at a boundary face.
enum class ThetaBoundaryKind
{
  insulated = 0, ///< no conducted flux (and inflow brings the cell's theta)
  fixed = 1,     ///< theta = the given value (also the theta of inflow)
  wall_law = 2   ///< theta = (sigma_n / rho_p) theta_w'(v') of the problem's wall law (friction walls)
};

/// The condition on one boundary face: its kind and the data that kind
/// reads, each member with one meaning (the others stay zero).
struct BoundaryFace
{
  BoundaryKind kind = BoundaryKind::velocity;
  /// velocity: the imposed velocity; navier_slip: the wall's velocity (its
  /// tangential part counts) [m/s].
  Point2 velocity{};
  double slip_length = 0.0;   ///< navier_slip: lambda [m], > 0
  Point2 traction{};          ///< traction: the imposed sigma.n [Pa]
  double wall_friction = 0.0; ///< friction: the constant mu_w; 0: the problem's wall law
  double grain_density = 0.0; ///< friction with the wall law: rho_p of v' [kg/m^3]
  double grain_size =
      0.0; ///< friction with the wall law: d of I = |gd| d / sqrt(sigma_n / rho_p) (0: I = 0) [m]
  ThetaBoundaryKind theta_kind = ThetaBoundaryKind::insulated;
  double theta = 0.0; ///< fixed theta [m^2/s^2]
};

/// The fluctuating-energy model of MODELS 2.5 (incompressible form): the
/// viscosity eta = rho d^2 eta_0 exp(theta_star / theta) (capped smoothly at
/// viscosity_max: rheology::EyringTemperatureModel's), and
/// a fourth unknown, ln theta, with the balance
///   (3/2) rho v.grad theta = div(k grad theta) + |gd| (tau - mu p),
/// k = rho d^2 k_0, tau = eta |gd|. Convection is upwind.
struct TemperatureModel2D
{
  bool enabled = false;
  double rho = 1000.0, d = 3e-3, eta_0 = 1.0, k_0 = 1.0, theta_star = 10.0;
  double friction = 0.3;      ///< mu of the frictional cooling
  double viscosity_max = 1e6; ///< cap [Pa s], above rho d^2 eta_0 (the Eyring viscosity is always capped)
  double heat_capacity = 1.5; ///< the 3/2 of the balance
  /// The cooling mu p |gd| has a kink at |gd| = 0, which jammed zones sit
  /// on; it uses sqrt(|gd|^2 + gd_min^2) - gd_min instead (smooth, zero at
  /// rest, |gd| - gd_min beyond gd_min) [1/s].
  double shear_rate_min = 1e-3;
};

struct FlowProblem2D
{
  std::shared_ptr<const MappedGrid2D> grid;
  rheology::GeneralizedNewtonian viscosity; ///< unless the temperature model is on
  TemperatureModel2D temperature;
  /// The wall law of friction faces with wall_friction 0 (the 1D solvers' interface).
  std::shared_ptr<const rheology::WallLaw> wall_law;
  /// Body force per unit volume (f_x, f_y) per cell, natural order
  /// (j nx + i); empty: none [N/m^3].
  std::vector<double> body_force;
  /// Factors multiplying the viscosity at cell centres (nx ny), at i-faces
  /// ((nx + 1) ny, face (i, j) west of cell (i, j)) and at j-faces
  /// (nx (ny + 1)); empty: 1. For spatially varying fluids (inclusions,
  /// manufactured solutions).
  std::vector<double> viscosity_factor_cells, viscosity_factor_i_faces, viscosity_factor_j_faces;
  /// Boundary data per side (west, east, south, north), one entry per face;
  /// ignored on the west and east sides of a grid periodic in i.
  std::array<std::vector<BoundaryFace>, 4> boundary;
  /// Masked (solid) cells, nx ny in natural order, 1 = solid: internal
  /// obstacles. Their faces towards the material take mask_boundary (a
  /// velocity, Navier or friction wall; theta insulated or fixed); their
  /// own unknowns are decoupled (u = v = p = ln theta = 0). Empty: none.
  std::vector<char> mask;
  BoundaryFace mask_boundary;
  /// Without any traction boundary the pressure is fixed up to a constant:
  /// then the continuity equation of cell (0, 0) (redundant: the fluxes
  /// telescope) is replaced by p(0, 0) = pressure_reference.
  bool pin_pressure = false;
  double pressure_reference = 0.0;
  /// Density of the inertia in transients without the temperature model
  /// [kg/m^3] (the temperature model brings its own).
  double density = 0.0;
  /// Momentum inertia rho (v . grad) v in the steady residual and in
  /// transients (the convective flux rho v (v . n) through each face, v at
  /// the face by the same distance weights as the mass flux: second order;
  /// the mass flux with its Rhie-Chow correction); off: the Stokes limit.
  /// rho as for transients.
  bool inertia = false;
  /// Rhie-Chow coefficient beta of d_f = beta delta^2 / eta_f.
  double pressure_stabilisation = 0.25;
  /// Viscosity scaling the continuity rows (conditioning only) [Pa s].
  double reference_viscosity = 1.0;
};

struct FlowSolveReport
{
  bool converged = false;
  int newton_iterations = 0;
  int pseudo_transient_steps = 0;
  int linear_iterations = 0;
  double initial_residual_norm = 0.0;
  double residual_norm = 0.0;
  std::string reason;
  double time = 0.0;           ///< wall time [s]
  int time_steps = 0;          ///< advance(): steps taken
  int rejected_steps = 0;      ///< advance(): steps the adaptor rejected
  double simulated_time = 0.0; ///< advance(): the solver's time at the end [s]
  std::string linear_solver;   ///< solve(): "lu", or Krylov method and preconditioner
};

/// The linear solver a SNES runs: "lu", or e.g. "fgmres-fieldsplit".
std::string linear_solver_name(SNES snes);
/// Frees the preconditioner's data (LU factors; an error state after a
/// failed factorisation), keeping its type and options. Collective.
void reset_preconditioner(SNES snes);

/// A copy of a 2D solver's state (and its time), distributed as the
/// solver holds it: what continuation keeps to go back to, without
/// gathering the state anywhere.
struct FlowState2D
{
  core::PetscHandle<Vec, VecDestroy> x;
  double time = 0.0;
};

class FlowSolver2D
{
public:
  /// Grids of at least this many cells solve their steady states with the
  /// block preconditioner by default (-<prefix>linear_solver auto), smaller
  /// ones with LU. Measured (benchmarks/twod/bench_linear_solvers.py, one
  /// rank): on a Newtonian box LU is faster at 65k cells and 1.35x slower
  /// at 262k (with twice the memory: 7 GB); on the granular-temperature
  /// silo LU is still 1.8x faster at 82k cells (4.6 GB against 2.8 GB).
  static constexpr long FIELDSPLIT_MIN_CELLS = 200000;
  /// Collective on comm. `prefix` is the options prefix of the SNES (and so
  /// of its KSP and PC), e.g. "granular_flow_".
  FlowSolver2D(MPI_Comm comm, FlowProblem2D problem, const std::string& prefix);
  ~FlowSolver2D();
  FlowSolver2D(const FlowSolver2D&) = delete;
  FlowSolver2D& operator=(const FlowSolver2D&) = delete;

  /// Newton from the current state; if it fails, pseudo-transient
  /// continuation (a relaxation term M (x - x_prev) / dt on the momentum and
  /// energy rows, dt grown by switched evolution relaxation, Newton tried
  /// again as dt grows; options -<prefix>ptc_initial_dt, default 1e-2 in
  /// viscous/conduction time units, and -<prefix>ptc_max_steps, default 200;
  /// -<prefix>ptc_max_steps 0 turns it off). On failure the state goes back
  /// to what it was and a SolverError says why (reason, iterations,
  /// residual, the cell with the largest residual) and carries the failed
  /// iterate.
  /// `pseudo_transient_steps` >= 0 replaces -<prefix>ptc_max_steps for
  /// this solve (e.g. a few from a good initial guess, then give up).
  FlowSolveReport solve(int pseudo_transient_steps = -1);

  /// Integrates the transient equations over `duration` [s] from the
  /// current state with PETSc TS: rho du/dt on the momentum (rho =
  /// FlowProblem2D::density, or the temperature model's), (3/2) rho
  /// dtheta/dt on the energy (theta d(ln theta)/dt: the unknown is ln
  /// theta), continuity a constraint (an index-2 DAE in implicit form
  /// M(x) x' + R(x) = 0, R the steady residual). `method` is the TS type
  /// ("beuler", "bdf", ...; bdf of order 2 unless -<prefix>ts_bdf_order
  /// says otherwise), `dt` the step, fixed unless -<prefix>ts_adapt_type
  /// chooses an adaptor; the last step ends on the end time. Options: the
  /// TS has the solver's prefix (-<prefix>ts_type ...), its SNES, KSP and
  /// PC too, with the defaults of solve(). Multistep methods restart at
  /// each call (boundaries may have changed). On failure the state goes
  /// back to the start and a SolverError says why (reason, time reached).
  /// on_step(time, steps), if given, is called after each accepted step
  /// (progress); an exception from it stops the run like a failure (state
  /// back at the start) and is rethrown.
  FlowSolveReport advance(double duration, double dt, const std::string& method,
                          const std::function<void(double, int)>& on_step = {});
  /// One backward-Euler step of length dt [s]: advance(dt, dt, "beuler").
  FlowSolveReport step(double dt);
  /// The time of the transient [s] (advanced by advance() and step()).
  double time() const { return time_; }
  void set_time(double t) { time_ = t; }
  /// Replaces the viscosity law (regularisation continuation); collective.
  void set_viscosity(const rheology::GeneralizedNewtonian& viscosity);
  /// Replaces the boundary data of one side (same number of faces; e.g.
  /// the outlet velocity, for continuation); collective.
  void set_boundary(Side side, std::vector<BoundaryFace> faces);
  /// Replaces the temperature model's parameters (e.g. its viscosity cap,
  /// for continuation); only on a solver made with the model.
  void set_temperature(const TemperatureModel2D& temperature);

  /// Unknowns per cell: u, v, p (and ln theta with the temperature model).
  int dof() const { return dof_; }
  /// Fields per cell, natural order ((j nx + i) dof + c), on every rank.
  std::vector<double> state() const;
  /// On the faces of one side, on every rank: per face the velocity, the
  /// pressure, the traction sigma.n the material exerts (n out of the
  /// domain) and theta there: 6 values (u, v, p, t_x, t_y, theta) a face.
  std::vector<double> boundary_values(Side side) const;
  void set_state(const std::vector<double>& natural);
  /// The current state (and time), kept distributed; collective.
  std::shared_ptr<FlowState2D> snapshot() const;
  /// Back to a snapshot of this solver; collective.
  void restore(const FlowState2D& saved);
  /// Multiplies the velocity of every cell by factor (continuation in a
  /// boundary velocity: continuity and the velocity boundaries are linear in it).
  void scale_velocity(double factor);
  /// The state prolongated from a solver on the nested grid half as fine
  /// (bilinear in logical coordinates, as granular.flow2d.sequence.prolong),
  /// each rank fetching only the coarse cells it needs; collective.
  void prolong_from(const FlowSolver2D& coarse);
  /// The residual at the current state, natural order, on every rank.
  std::vector<double> residual() const;
  /// Viscosity at the cell centres of the current state, natural order.
  std::vector<double> cell_viscosity() const;
  /// Mean wall time of one residual evaluation over `repeats` [s].
  double time_residual(int repeats) const;
  /// Mean wall time of one Jacobian over `repeats` [s]: the exact
  /// assembly, or coloured finite differences (exact = false).
  double time_jacobian(int repeats, bool exact = true);
  /// The exact Jacobian against coloured finite differences at the current
  /// state: the largest difference of an entry, relative to the largest
  /// entry of its row (of the finite-difference Jacobian); collective.
  double jacobian_discrepancy();
  /// Directional derivatives the exact Jacobian carries per pass (the
  /// colours of its compressed columns): 25 dof before the structure is
  /// known, fewer after (compress_colouring).
  int jacobian_directions() const { return seed_.empty() ? 25 * dof_ : directions_; }
  /// Whether the Newton Jacobian is the exact one (else coloured differences).
  bool exact_jacobian() const { return exact_jacobian_; }

  const FlowProblem2D& problem() const { return problem_; }
  /// Owned cell range of this rank: xs, ys, xm, ym.
  std::array<int, 4> ownership() const;

private:
  struct CellGeometry
  {
    Point2 c;
    double volume = 0.0, area = 0.0;
    double lsq[3] = {0.0, 0.0, 0.0}; ///< inverse of the least-squares matrix
    bool has_lsq = false;
  };
  void setup_geometry();
  /// The residual F(X) (with the transient's or the pseudo-transient's
  /// terms while those are on), or only the boundary record (F null).
  void evaluate(Vec X, Vec F, std::vector<double>* boundary_record = nullptr,
                Side record_side = Side::west) const;
  /// What the residual kernel records beside the residual (each optional).
  struct KernelRecord
  {
    /// Per face of `side`: u, v, p, t_x, t_y, theta (boundary_values).
    std::vector<double>* boundary = nullptr;
    Side side = Side::west;
    /// The viscosity at the centre of each owned cell (row-major over the
    /// owned range; 0 where a cell has no gradient: masked, walled in).
    std::vector<double>* cell_viscosity = nullptr;
  };
  /// The residual of every owned cell, templated over its scalar T
  /// (flow2d_residual.h): double, or core::Dual<K> for the Jacobian.
  /// x: the ghosted state; xdot: the time derivative (owned cells) or
  /// null, with `shift` = d(xdot)/dx of the time integrator; xprev: the
  /// pseudo-transient's previous state or null. emit(i, j, c, value) takes
  /// each equation's residual; record (or null) what else is wanted.
  template <class T, class Emit>
  void residual_kernel(PetscScalar*** x, PetscScalar*** xdot, double shift, PetscScalar*** xprev, Emit&& emit,
                       const KernelRecord* record) const;
  /// The centre viscosity of the owned cells at state X (KernelRecord).
  std::vector<double> owned_cell_viscosity(Vec X) const;
  /// The exact Jacobian dF/dX (+ shift dF/dXdot while xdot_ is set) into P
  /// by forward-mode differentiation of residual_kernel, K = 25 dof
  /// columns compressed by the colouring of the box stencil (flow2d_jacobian.cpp).
  /// With pattern given, P is not touched: the entries nonzero at X are
  /// marked in it (pattern_index) instead.
  void assemble_jacobian(Vec X, Mat P, double shift, std::vector<char>* pattern = nullptr) const;
  /// The (offset, equation, unknown) entries of the Jacobian's stencil that
  /// the residual couples (see flow2d_jacobian.cpp).
  std::vector<char> stencil_pattern() const;
  std::size_t pattern_index(int di, int dj, int c, int m) const
  {
    return ((static_cast<std::size_t>(dj + 2) * 5 + (di + 2)) * dof_ + c) * dof_ + m;
  }
  template <int K>
  void assemble_jacobian_colours(Vec X, Mat P, double shift, std::vector<char>* pattern) const;
  /// Merges the 25 dof seed directions of the box colouring that no
  /// equation couples together (given pattern_) into fewer: seed_,
  /// directions_ and row_entries_.
  void compress_colouring();
  /// The seed direction of unknown k of cell (i, j).
  int seed_direction(int i, int j, int k) const
  {
    if (seed_.empty())
      return box_colour(i, j) * dof_ + k;
    const int pi = period_[k][0], pj = period_[k][1];
    return seed_[class_base_[k] + ((i % pi) + pi) % pi + pi * (((j % pj) + pj) % pj)];
  }
  /// The colour of cell (i, j) in the box colouring: cells closer than
  /// five in both directions differ in colour, so that the residual of a
  /// cell, which reaches two cells, sees each colour at most once.
  static int box_colour(int i, int j) { return ((i % 5) + 5) % 5 + 5 * (((j % 5) + 5) % 5); }
  /// Coloured finite differences of the residual into matrices like B
  /// (the comparison and the timing of the exact Jacobian).
  using FdColouring = core::PetscHandle<MatFDColoring, MatFDColoringDestroy>;
  FdColouring make_fd_colouring(Mat B) const;
  /// The matrix of Newton's Jacobian on da (the steady or the transient
  /// DM): sparse as the residual for the exact Jacobian, the box stencil
  /// for coloured differences.
  Mat create_newton_matrix(DM da);
  static PetscErrorCode form_function(SNES, Vec X, Vec F, void* ctx);
  /// PETSc's convergence test, and convergence at the residual's floor
  /// (below 1e-6 of the first residual and no longer falling by a tenth a step).
  static PetscErrorCode converged_at_round_off(SNES, PetscInt it, PetscReal xnorm, PetscReal snorm,
                                               PetscReal fnorm, SNESConvergedReason* reason, void*);
  static PetscErrorCode form_jacobian(SNES, Vec X, Mat A, Mat P, void* ctx);
  /// Records a law's refusal of the state while assembling P and flags it
  /// to snes as a Jacobian domain error.
  PetscErrorCode jacobian_domain_error(SNES snes, Mat P, const std::exception& e) const;
  static PetscErrorCode form_ifunction(TS, PetscReal t, Vec X, Vec Xdot, Vec F, void* ctx);
  /// TS's monitor: calls the running advance()'s on_step.
  static PetscErrorCode step_monitor(TS, PetscInt step, PetscReal t, Vec X, void* ctx);
  const std::function<void(double, int)>* on_step_ = nullptr; ///< while advance() runs
  std::exception_ptr on_step_error_;                          ///< what on_step threw
  static PetscErrorCode form_ijacobian(TS, PetscReal t, Vec X, Vec Xdot, PetscReal shift, Mat A, Mat P,
                                       void* ctx);
  /// Installs the Jacobian the options choose (-<prefix>jacobian exact|fd)
  /// on a SNES whose matrix is J.
  void set_jacobian(SNES snes, Mat J);
  /// Newton's defaults: a direct solve (MUMPS) inside a line search, or
  /// for steady solves on large grids FGMRES with the block preconditioner
  /// (flow2d_linear_solver.cpp).
  void configure_newton(SNES snes, bool steady) const;
  /// Reads -<prefix>linear_solver (auto, lu, fieldsplit) and makes the
  /// splits of the block preconditioner when it is chosen.
  void choose_linear_solver();
  /// The block preconditioner's approximation of the Schur complement at
  /// state X from the Jacobian P (when snes runs that preconditioner).
  void update_schur_preconditioner(SNES snes, Mat P, Vec X) const;
  /// On more than one rank: drops the LU factors, so that no collective
  /// MUMPS clean-up is left for the destructor (which the ranks may run
  /// at different times: Python's collector decides). Collective.
  void release_factorisation();
  /// Calls release_factorisation() when a solve ends, however it ends.
  struct FactorisationGuard
  {
    FlowSolver2D* solver;
    ~FactorisationGuard();
  };
  struct Attempt
  {
    bool converged = false;
    bool linear_solve_failed = false; ///< stopped by DIVERGED_LINEAR_SOLVE
    int its = 0, lits = 0;
    std::string reason;
  };
  /// Newton from X_ (with the block preconditioner, once more with LU if
  /// its Krylov solve fails), and one SNESSolve as it is configured.
  Attempt newton();
  Attempt newton_once();
  /// Switches the steady Newton from the block preconditioner to LU.
  void fall_back_to_lu();
  double residual_norm();
  std::vector<double> gather_natural(Vec v) const;
  const CellGeometry& geom(int i, int j) const;
  /// Cell (i, j) exists and is not masked.
  bool fluid(int i, int j) const;
  bool masked(int i, int j) const;

  MPI_Comm comm_;
  FlowProblem2D problem_;
  int dof_ = 3;
  // Owned PETSc objects (destroyed with the solver, or as soon as a
  // constructor that made them throws; reference counts order the rest).
  core::PetscHandle<DM, DMDestroy> da_;
  core::PetscHandle<DM, DMDestroy> da_ts_; ///< a clone for the transient (made with ts_)
  core::PetscHandle<SNES, SNESDestroy> snes_;
  core::PetscHandle<TS, TSDestroy> ts_; ///< made at the first advance()
  core::PetscHandle<Mat, MatDestroy> J_;
  core::PetscHandle<Mat, MatDestroy> Jts_; ///< the transient's Jacobian (made with ts_)
  core::PetscHandle<Vec, VecDestroy> X_, R_, Xprev_;
  double ptc_dt_ = 0.0;   ///< > 0 while a pseudo-transient step is solved
  Vec xdot_ = nullptr;    ///< the time derivative, while TS evaluates its residual
  double abstol_ = 1e-50; ///< Newton's absolute tolerance (from the forcing)
  double time_ = 0.0;
  std::string prefix_;
  /// The Eyring law of the temperature model (made from problem_.temperature).
  std::unique_ptr<rheology::EyringTemperatureModel> eyring_;
  void make_eyring();
  double newton_initial_norm_ = 0.0; ///< the residual Newton started from (convergence test)
  double newton_last_norm_ = 0.0;    ///< the residual of Newton's last iterate (convergence test)
  /// What a law said when it last refused a state in the residual or the
  /// Jacobian (a domain error for Newton), cleared at each solve.
  mutable std::string domain_error_;
  bool exact_jacobian_ = true; ///< -<prefix>jacobian exact (default) or fd (coloured differences)
  /// Steady solves by FGMRES with the block preconditioner (else LU);
  /// its splits (the unknowns other than p, and p) and Schur approximation.
  bool fieldsplit_ = false;
  bool lu_fallback_ = false; ///< the block preconditioner failed once: LU since
  core::PetscHandle<IS, ISDestroy> is_flow_, is_pressure_;
  mutable core::PetscHandle<Mat, MatDestroy> schur_pre_;
  int xs_ = 0, ys_ = 0, xm_ = 0, ym_ = 0, gxs_ = 0, gys_ = 0, gxm_ = 0, gym_ = 0;
  std::vector<CellGeometry> geometry_;
  /// The Jacobian's structure: (offset, equation, unknown) entries the
  /// residual couples (stencil_pattern), found once; empty: not yet, or
  /// the whole box (a law refused the generic states).
  std::vector<char> pattern_;
  bool pattern_known_ = false;
  /// Seed direction of each class (unknown k, cell position modulo the
  /// period of k: class_base_[k] + (i mod pi) + pi (j mod pj)); empty: the
  /// box colouring itself (25 dof directions); directions_ in all.
  std::vector<int> seed_;
  std::array<std::array<int, 2>, 4> period_{};
  std::array<int, 4> class_base_{};
  int directions_ = 0;
  struct Entry
  {
    int di, dj, m;
  };
  /// Per equation: the (offset, unknown) entries of a row to read back.
  std::array<std::vector<Entry>, 4> row_entries_;
};

} // namespace granular::fv
