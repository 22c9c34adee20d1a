// The residual of the 2D flow equations, written once as a template over
// its scalar type (FlowSolver2D::residual_kernel): with double it is the
// residual (flow2d_residual.cpp), with core::Dual<K> seeded by a colouring
// of the unknowns it gives the exact Jacobian (flow2d_jacobian.cpp). Only
// the translation units that instantiate it include this file.
//
// Per owned cell the kernel sums the fluxes through its four faces
// (pressure and viscous stress; the mass flux with its Rhie-Chow
// correction; convected and conducted heat), plus the volume terms (hoop
// stress, body force, heating less cooling, the transient's mass terms
// and the pseudo-transient relaxation), and hands each equation's value to
// `emit(i, j, component, value)`, the components of a cell one after the
// other in order.
#pragma once

#include "core/dual.h"
#include "core/error.h"
#include "fv/flow2d.h"

#include <cmath>
#include <vector>

namespace granular::fv
{
namespace detail
{

/// A vector of scalars of type T (velocity or field gradients).
template <class T>
struct V2
{
  T x{}, y{};
};

template <class T>
T dot(Point2 a, const V2<T>& b)
{
  return a.x * b.x + a.y * b.y;
}

/// gradient_from_two_differences for any scalar (it is linear in d1, d2).
template <class T>
V2<T> gradient_from_two_differences(Point2 e1, const T& d1, Point2 e2, const T& d2)
{
  const double det = e1.x * e2.y - e1.y * e2.x;
  return {(d1 * e2.y - d2 * e1.y) / det, (e1.x * d2 - e2.x * d1) / det};
}

/// The Eyring viscosity of the temperature model (rheology::
/// EyringTemperatureModel, smooth cap: one law for the 1D and the 2D
/// solvers) as a function of the unknown ln theta; ln theta is floored at
/// -700 so that theta stays a positive double (the cap holds there).
template <class T>
T thermal_viscosity(const rheology::EyringTemperatureModel& model, const T& ln_theta)
{
  const double theta = std::exp(std::max(core::value(ln_theta), -700.0));
  const rheology::Value2 eta = model.viscosity(theta);
  return core::apply(ln_theta, eta.value, eta.d_a * theta);
}

/// Precedence of boundary values at a vertex shared by two kinds of
/// boundary: imposed velocities win over slip, slip over symmetry, symmetry
/// over a free surface.
inline int precedence(BoundaryKind k)
{
  switch (k)
  {
  case BoundaryKind::velocity: return 3;
  case BoundaryKind::navier_slip: return 2;
  case BoundaryKind::friction: return 2;
  case BoundaryKind::symmetry: return 1;
  case BoundaryKind::traction: return 0;
  }
  return 0;
}

inline double factor_or_one(const std::vector<double>& f, std::size_t k) { return f.empty() ? 1.0 : f[k]; }

/// A root x of f found in the values (by bisection, say) becomes, for dual
/// scalars, a function of the inputs by the implicit-function theorem:
/// dx = -df / (df/dx), with df the derivatives of f at fixed x.
inline double implicit_root(double x, double, double) { return x; }
template <int K>
core::Dual<K> implicit_root(double x, const core::Dual<K>& f_at_root, double df_dx)
{
  return f_at_root.chain(x, -1.0 / df_dx);
}

/// The arrays the kernel reads, held for one evaluation and given back
/// however it ends: the state with its ghosts (a local vector of the DM),
/// and while they are on the transient's time derivative or the
/// pseudo-transient's previous state (owned cells of global vectors).
class KernelInputs
{
public:
  KernelInputs(DM da, Vec state, Vec time_derivative, Vec previous_state)
      : da_(da), xdot_vec_(time_derivative), xprev_vec_(previous_state)
  {
    GRANULAR_PETSC_CHECK(DMGetLocalVector(da_, &local_));
    GRANULAR_PETSC_CHECK(DMGlobalToLocalBegin(da_, state, INSERT_VALUES, local_));
    GRANULAR_PETSC_CHECK(DMGlobalToLocalEnd(da_, state, INSERT_VALUES, local_));
    GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOFRead(da_, local_, &x));
    if (xdot_vec_)
      GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOFRead(da_, xdot_vec_, &xdot));
    if (xprev_vec_)
      GRANULAR_PETSC_CHECK(DMDAVecGetArrayDOFRead(da_, xprev_vec_, &xprev));
  }
  ~KernelInputs()
  {
    if (xprev)
      DMDAVecRestoreArrayDOFRead(da_, xprev_vec_, &xprev);
    if (xdot)
      DMDAVecRestoreArrayDOFRead(da_, xdot_vec_, &xdot);
    if (x)
      DMDAVecRestoreArrayDOFRead(da_, local_, &x);
    DMRestoreLocalVector(da_, &local_);
  }
  KernelInputs(const KernelInputs&) = delete;
  KernelInputs& operator=(const KernelInputs&) = delete;

  PetscScalar*** x = nullptr;
  PetscScalar*** xdot = nullptr;
  PetscScalar*** xprev = nullptr;

private:
  DM da_;
  Vec local_ = nullptr, xdot_vec_, xprev_vec_;
};

} // namespace detail

template <class T, class Emit>
void FlowSolver2D::residual_kernel(PetscScalar*** x, PetscScalar*** xdot, double shift, PetscScalar*** xprev,
                                   Emit&& emit, const KernelRecord* record) const
{
  using core::max_of;
  using core::value;
  using detail::V2;
  using std::abs;
  using std::exp;
  using std::log;
  using std::sqrt;
  constexpr bool dual = core::is_dual<T>::value;

  const MappedGrid2D& g = *problem_.grid;
  const int nx = g.nx(), ny = g.ny();
  const bool axi = g.axisymmetric();
  const rheology::GeneralizedNewtonian& visc = problem_.viscosity;
  const TemperatureModel2D& tm = problem_.temperature;
  const bool thermal = tm.enabled;
  const int nf = 3; // fields with cell gradients: u, v, p (theta's face gradients come from two differences)
  const double eta_floor = 1e-12 * problem_.reference_viscosity;
  const double theta_floor = thermal ? 1e-6 * tm.theta_star : 0.0;
  const double conductivity = thermal ? tm.rho * tm.d * tm.d * tm.k_0 : 0.0;
  const double rho_inertia = problem_.inertia ? (thermal ? tm.rho : problem_.density) : 0.0;

  const std::size_t patch = static_cast<std::size_t>(gxm_) * gym_;
  auto pidx = [&](int i, int j) { return static_cast<std::size_t>(j - gys_) * gxm_ + (i - gxs_); };

  // The unknowns: read as they are, or as independent variables seeded by
  // their cell's colour (patch-wide, so that each is made once).
  std::vector<std::array<T, 4>> seeded;
  if constexpr (dual)
  {
    seeded.resize(patch);
    for (int j = gys_; j < gys_ + gym_; ++j)
      for (int i = gxs_; i < gxs_ + gxm_; ++i)
      {
        if (!g.has_cell(i, j))
          continue;
        for (int k = 0; k < dof_; ++k)
          seeded[pidx(i, j)][k] = T::variable(x[j][i][k], seed_direction(i, j, k));
      }
  }
  auto X = [&](int i, int j, int k) -> const T& {
    if constexpr (dual)
      return seeded[pidx(i, j)][k];
    else
      return x[j][i][k];
  };
  // d/dt of an unknown of an owned cell; for TS's Jacobian the shift of
  // the method times the seed (dXdot/dX = shift).
  auto Xdot = [&](int i, int j, int k) -> T {
    if constexpr (dual)
      return T::variable(xdot[j][i][k], seed_direction(i, j, k), shift);
    else
      return xdot[j][i][k];
  };

  // Cell gradients (least squares) where they are needed.
  std::vector<std::array<V2<T>, 3>> grad(patch);
  for (int j = gys_; j < gys_ + gym_; ++j)
    for (int i = gxs_; i < gxs_ + gxm_; ++i)
    {
      const CellGeometry& c = geom(i, j);
      if (!c.has_lsq)
        continue;
      for (int k = 0; k < nf; ++k)
      {
        T rx(0.0), ry(0.0);
        const T& xc = X(i, j, k);
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di)
          {
            if ((di == 0 && dj == 0) || !fluid(i + di, j + dj))
              continue;
            const Point2 e = geom(i + di, j + dj).c - c.c;
            const T w = (X(i + di, j + dj, k) - xc) / dot(e, e);
            rx += w * e.x, ry += w * e.y;
          }
        grad[pidx(i, j)][k] = {c.lsq[0] * rx + c.lsq[1] * ry, c.lsq[1] * rx + c.lsq[2] * ry};
      }
    }

  // Viscous stress at a point from the velocity gradient (and the hoop
  // strain rate u_r / r when axisymmetric).
  struct Stress
  {
    T eta, dxx, dxy, dyy, gd; // eta, the strain-rate tensor D and |gd|
  };
  auto viscosity_of = [&](const T& gd, const T& p, const T& ln_theta) -> T {
    return thermal ? detail::thermal_viscosity(*eyring_, ln_theta) : visc(gd, p);
  };
  auto stress = [&](const V2<T>& gu, const V2<T>& gv, const T& hoop, const T& p, double factor,
                    const T& ln_theta) -> Stress {
    const T dxx = gu.x, dyy = gv.y, dxy = 0.5 * (gu.y + gv.x);
    const T gd = sqrt(2.0 * (dxx * dxx + dyy * dyy + 2.0 * dxy * dxy + hoop * hoop));
    return {factor * viscosity_of(gd, p, ln_theta), dxx, dxy, dyy, gd};
  };

  // Cell-centre viscosities where gradients are known (owned cells and
  // their neighbours): the hoop stress, the shear heating, and the
  // Rhie-Chow coefficient, which must see the stiffer of the two cells so
  // that a pressure jump at a viscosity contrast drives no spurious mass
  // flux.
  std::vector<Stress> cell_stress(patch, Stress{T(0.0), T(0.0), T(0.0), T(0.0), T(0.0)});
  for (int j = gys_; j < gys_ + gym_; ++j)
    for (int i = gxs_; i < gxs_ + gxm_; ++i)
    {
      const CellGeometry& c = geom(i, j);
      if (!c.has_lsq)
        continue;
      const int iw = g.periodic_i() ? ((i % nx) + nx) % nx : i;
      const double factor =
          detail::factor_or_one(problem_.viscosity_factor_cells, static_cast<std::size_t>(j) * nx + iw);
      const auto& gr = grad[pidx(i, j)];
      cell_stress[pidx(i, j)] = stress(gr[0], gr[1], axi ? T(X(i, j, 0) / c.c.x) : T(0.0), X(i, j, 2), factor,
                                       thermal ? X(i, j, 3) : T(0.0));
    }
  if (record && record->cell_viscosity)
  {
    record->cell_viscosity->assign(static_cast<std::size_t>(xm_) * ym_, 0.0);
    for (int j = ys_; j < ys_ + ym_; ++j)
      for (int i = xs_; i < xs_ + xm_; ++i)
        (*record->cell_viscosity)[static_cast<std::size_t>(j - ys_) * xm_ + (i - xs_)] =
            value(cell_stress[pidx(i, j)].eta);
  }

  // The normal stress on a wall face: the pressure there, not below zero.
  auto wall_normal_stress = [&](int i, int j, const Face& fc) -> T {
    return max_of(X(i, j, 2) + detail::dot(fc.mid - geom(i, j).c, grad[pidx(i, j)][2]), 0.0);
  };
  // The friction a wall face passes, mu_w sigma_n in the direction of the
  // slip ub (regularised at rest relative to the cell's velocity up): the
  // constant mu_w or the wall law's mu_w(v', I), I from the cell's |gd|.
  // Generic in its scalar S: the kernel's, or a one-derivative dual for
  // d/d(ub) in the friction wall's implicit slip.
  auto friction_shear = [&](const BoundaryFace& bf, auto sigma, auto ub, auto up, auto gd_cell) {
    using S = decltype(sigma);
    if (value(sigma) == 0.0 || value(ub) == 0.0)
      return S(0.0);
    S mu(bf.wall_friction);
    if (bf.wall_friction == 0.0)
    {
      const S scale = sqrt(sigma / bf.grain_density);
      const S I = bf.grain_size > 0.0 ? gd_cell * bf.grain_size / scale : S(0.0);
      const S v = abs(ub) / scale;
      const rheology::Value2 law = problem_.wall_law->friction(value(v), value(I));
      mu = core::apply2(v, I, law.value, law.d_a, law.d_b);
    }
    const S vreg = 1e-6 * abs(up) + 1e-300;
    return mu * sigma * ub / sqrt(ub * ub + vreg * vreg);
  };
  // The velocity on a boundary face of cell (i, j).
  auto boundary_velocity = [&](int i, int j, const BoundaryFace& bf, const Face& fc) -> V2<T> {
    const V2<T> uP{X(i, j, 0), X(i, j, 1)};
    const Point2 t{-fc.normal.y, fc.normal.x};
    switch (bf.kind)
    {
    case BoundaryKind::velocity: return {T(bf.velocity.x), T(bf.velocity.y)};
    case BoundaryKind::navier_slip:
    {
      // u_t at the wall = lambda du_t/dn (one-sided, inward): eliminated
      // exactly with the centre value.
      const double delta = dot(fc.mid - geom(i, j).c, fc.normal);
      const double uw = dot(bf.velocity, t);
      const T up = detail::dot(t, uP);
      const T ub = uw + (up - uw) * (bf.slip_length / (bf.slip_length + delta));
      return {ub * t.x, ub * t.y};
    }
    case BoundaryKind::symmetry:
    {
      const T up = detail::dot(t, uP);
      return {up * t.x, up * t.y};
    }
    case BoundaryKind::friction:
    {
      // The shear the cell passes to the wall, eta (u_P - u_b) / delta,
      // equals the friction mu_w sigma_n against the slip u_b: one root
      // between rest and u_P, by bisection on the values; its derivatives
      // by the implicit-function theorem.
      const double delta = dot(fc.mid - geom(i, j).c, fc.normal);
      const T up = detail::dot(t, uP);
      const T sigma = wall_normal_stress(i, j, fc);
      const T k = max_of(cell_stress[pidx(i, j)].eta, eta_floor) / delta;
      const T& gd_cell = cell_stress[pidx(i, j)].gd;
      if (value(up) == 0.0 || value(sigma) == 0.0)
        return {up * t.x, up * t.y};
      const double upv = value(up), sv = value(sigma), kv = value(k), gv = value(gd_cell);
      auto f = [&](double ub) { return kv * (upv - ub) - friction_shear(bf, sv, ub, upv, gv); };
      double lo = 0.0, hi = upv;
      for (int it = 0; it < 60; ++it)
      {
        const double mid = 0.5 * (lo + hi);
        if ((f(mid) > 0.0) == (upv > 0.0))
          lo = mid;
        else
          hi = mid;
      }
      const double ubv = 0.5 * (lo + hi);
      T ub(ubv);
      if constexpr (dual)
      {
        using D1 = core::Dual<1>;
        const double df_dub = -kv - friction_shear(bf, D1(sv), D1::variable(ubv, 0), D1(upv), D1(gv)).d[0];
        const T f_at_root = k * (up - ubv) - friction_shear(bf, sigma, T(ubv), up, gd_cell);
        if (df_dub != 0.0)
          ub = detail::implicit_root(ubv, f_at_root, df_dub);
      }
      return {ub * t.x, ub * t.y};
    }
    case BoundaryKind::traction:
    {
      const auto& gr = grad[pidx(i, j)];
      const Point2 r = fc.mid - geom(i, j).c;
      return {uP.x + detail::dot(r, gr[0]), uP.y + detail::dot(r, gr[1])};
    }
    }
    return uP;
  };
  // theta on a boundary face: the fixed value, the wall law's at the
  // face's slip and normal stress, or the cell's (insulated).
  auto boundary_theta = [&](int i, int j, const BoundaryFace& bf, const Face& fc) -> T {
    switch (bf.theta_kind)
    {
    case ThetaBoundaryKind::fixed: return T(bf.theta);
    case ThetaBoundaryKind::wall_law:
    {
      // theta_w = (sigma_n / rho_p) theta_w'(v'), v' = v_s / sqrt(sigma_n / rho_p);
      // floored (a wall without load has no fluctuations to speak of, but
      // ln theta must stay finite).
      const V2<T> ub = boundary_velocity(i, j, bf, fc);
      const T scale = wall_normal_stress(i, j, fc) / bf.grain_density;
      const T v = value(scale) > 0.0 ? sqrt(ub.x * ub.x + ub.y * ub.y) / sqrt(scale) : T(0.0);
      const rheology::Value1 th = problem_.wall_law->temperature(value(v));
      return max_of(scale * core::apply(v, th.value, th.derivative), theta_floor);
    }
    case ThetaBoundaryKind::insulated: break;
    }
    return exp(X(i, j, 3));
  };
  // Faces whose theta is given (fixed or by the wall law) conduct heat and
  // set the vertex theta before insulated ones.
  auto theta_given = [](const BoundaryFace& bf) { return bf.theta_kind != ThetaBoundaryKind::insulated; };
  auto boundary_face = [&](Side side, int i, int j) -> const BoundaryFace& {
    // Cells left or right of the owned range wrap round on a periodic grid.
    const int k =
        (side == Side::west || side == Side::east) ? j : (g.periodic_i() ? ((i % nx) + nx) % nx : i);
    return problem_.boundary[static_cast<int>(side)][k];
  };

  // Vertex values of the velocity (and theta) for the vertices of owned cells.
  struct VertexValue
  {
    T u{}, v{}, theta{};
  };
  const int vxm = xm_ + 1, vym = ym_ + 1;
  std::vector<VertexValue> vert(static_cast<std::size_t>(vxm) * vym);
  for (int vj = ys_; vj <= ys_ + ym_; ++vj)
    for (int vi = xs_; vi <= xs_ + xm_; ++vi)
    {
      VertexValue sum{T(0.0), T(0.0), T(0.0)};
      int best = -1, count = 0, tbest = -1, tcount = 0;
      T tsum(0.0);
      auto offer = [&](const V2<T>& val, int prio) {
        if (prio > best)
          best = prio, sum.u = val.x, sum.v = val.y, count = 1;
        else if (prio == best)
          sum.u += val.x, sum.v += val.y, ++count;
      };
      auto offer_theta = [&](const T& th, int prio) {
        if (prio > tbest)
          tbest = prio, tsum = th, tcount = 1;
        else if (prio == tbest)
          tsum += th, ++tcount;
      };
      auto offer_face = [&](int i, int j, Side side) {
        if (!fluid(i, j))
          return;
        const BoundaryFace& bf = boundary_face(side, i, j);
        offer(boundary_velocity(i, j, bf, g.face(i, j, side)), detail::precedence(bf.kind));
        if (thermal)
          offer_theta(boundary_theta(i, j, bf, g.face(i, j, side)), theta_given(bf) ? 1 : 0);
      };
      // Faces towards masked cells that meet at this vertex.
      if (!problem_.mask.empty())
      {
        const struct
        {
          int di, dj;
          Side a, b;
        } around[4] = {{-1, -1, Side::east, Side::north},
                       {0, -1, Side::west, Side::north},
                       {-1, 0, Side::east, Side::south},
                       {0, 0, Side::west, Side::south}};
        for (const auto& c : around)
        {
          const int ci = vi + c.di, cj = vj + c.dj;
          if (!fluid(ci, cj))
            continue;
          for (Side sd : {c.a, c.b})
          {
            const int ni = ci + (sd == Side::east) - (sd == Side::west);
            const int nj = cj + (sd == Side::north) - (sd == Side::south);
            if (!masked(ni, nj))
              continue;
            const BoundaryFace& bf = problem_.mask_boundary;
            offer(boundary_velocity(ci, cj, bf, g.face(ci, cj, sd)), detail::precedence(bf.kind));
            if (thermal)
              offer_theta(boundary_theta(ci, cj, bf, g.face(ci, cj, sd)), theta_given(bf) ? 1 : 0);
          }
        }
      }
      const bool on_west = !g.periodic_i() && vi == 0, on_east = !g.periodic_i() && vi == nx;
      const bool on_south = vj == 0, on_north = vj == ny;
      if (on_south)
        offer_face(vi - 1, 0, Side::south), offer_face(vi, 0, Side::south);
      if (on_north)
        offer_face(vi - 1, ny - 1, Side::north), offer_face(vi, ny - 1, Side::north);
      if (on_west)
        offer_face(0, vj - 1, Side::west), offer_face(0, vj, Side::west);
      if (on_east)
        offer_face(nx - 1, vj - 1, Side::east), offer_face(nx - 1, vj, Side::east);
      if (count == 0)
        for (int dj = -1; dj <= 0; ++dj)
          for (int di = -1; di <= 0; ++di)
          {
            if (!fluid(vi + di, vj + dj))
              continue;
            offer({X(vi + di, vj + dj, 0), X(vi + di, vj + dj, 1)}, 0);
            if (thermal)
              offer_theta(exp(X(vi + di, vj + dj, 3)), 0);
          }
      if (count == 0) // inside the solid: not used by any material face
        count = 1, sum = {T(0.0), T(0.0), T(0.0)}, tcount = 1, tsum = T(1.0);
      vert[static_cast<std::size_t>(vj - ys_) * vxm + (vi - xs_)] = {
          sum.u / double(count), sum.v / double(count), thermal ? tsum / double(tcount) : T(0.0)};
    }
  auto vertex_value = [&](int vi, int vj) -> const VertexValue& {
    return vert[static_cast<std::size_t>(vj - ys_) * vxm + (vi - xs_)];
  };

  const double beta = problem_.pressure_stabilisation;
  // A face between two fluid cells is computed once, by the cell west or
  // south of it; the cell on its other side takes the fluxes with the
  // opposite sign: the east face's from the previous cell of the row, the
  // north face's from the row below (one slot per column).
  struct FaceFlux
  {
    T u, v, m, e; // momentum x, y, volume and heat out of the cell
  };
  std::vector<FaceFlux> north_flux(static_cast<std::size_t>(xm_));
  std::vector<char> north_known(static_cast<std::size_t>(xm_), 0);
  FaceFlux east_flux;
  for (int j = ys_; j < ys_ + ym_; ++j)
  {
    bool east_known = false;
    for (int i = xs_; i < xs_ + xm_; ++i)
    {
      const CellGeometry& cP = geom(i, j);
      const bool from_west = east_known, from_south = north_known[i - xs_] != 0;
      east_known = false, north_known[i - xs_] = 0;
      if (masked(i, j))
      {
        // Solid: the unknowns are decoupled and held at zero.
        for (int c = 0; c < dof_; ++c)
          emit(i, j, c,
               X(i, j, c) * (c == 2 ? cP.volume / std::sqrt(cP.area)
                                    : problem_.reference_viscosity * cP.volume / cP.area));
        continue;
      }
      const T uP = X(i, j, 0), vP = X(i, j, 1), pP = X(i, j, 2);
      const T sP = thermal ? X(i, j, 3) : T(0.0);
      const T thP = thermal ? exp(sP) : T(0.0);
      const auto& gP = grad[pidx(i, j)];
      T Ru(0.0), Rv(0.0), Rm(0.0), Re(0.0);
      for (int s = 0; s < 4; ++s)
      {
        const Side side = static_cast<Side>(s);
        if ((side == Side::west && from_west) || (side == Side::south && from_south))
        {
          const FaceFlux& F = side == Side::west ? east_flux : north_flux[i - xs_];
          Ru -= F.u, Rv -= F.v, Rm -= F.m;
          if (thermal)
            Re -= F.e;
          continue;
        }
        const Face fc = g.face(i, j, side);
        if (fc.area == 0.0 && axi)
          continue; // a face on the axis carries nothing
        int in = i, jn = j, va_i, va_j, vb_i, vb_j;
        switch (side)
        {
        case Side::south: jn = j - 1, va_i = i, va_j = j, vb_i = i + 1, vb_j = j; break;
        case Side::east: in = i + 1, va_i = i + 1, va_j = j, vb_i = i + 1, vb_j = j + 1; break;
        case Side::north: jn = j + 1, va_i = i + 1, va_j = j + 1, vb_i = i, vb_j = j + 1; break;
        default: in = i - 1, va_i = i, va_j = j + 1, vb_i = i, vb_j = j; break;
        }
        const VertexValue& Va = vertex_value(va_i, va_j);
        const VertexValue& Vb = vertex_value(vb_i, vb_j);
        const Point2 e2 = fc.b - fc.a;
        // Viscosity factor of this face.
        double factor = 1.0;
        {
          const bool iface = side == Side::west || side == Side::east;
          const int fi = side == Side::east ? i + 1 : i, fj = side == Side::north ? j + 1 : j;
          if (iface)
          {
            const int fw = g.periodic_i() ? ((fi % nx) + nx) % nx : fi;
            factor = detail::factor_or_one(problem_.viscosity_factor_i_faces,
                                           static_cast<std::size_t>(fj) * (nx + 1) + fw);
          }
          else
            factor = detail::factor_or_one(problem_.viscosity_factor_j_faces,
                                           static_cast<std::size_t>(fj) * nx + i);
        }
        const double rf = fc.mid.x;
        if (fluid(in, jn))
        {
          const CellGeometry& cN = geom(in, jn);
          const T uN = X(in, jn, 0), vN = X(in, jn, 1), pN = X(in, jn, 2);
          const Point2 e1 = cN.c - cP.c;
          const V2<T> gu = detail::gradient_from_two_differences(e1, uN - uP, e2, Vb.u - Va.u);
          const V2<T> gv = detail::gradient_from_two_differences(e1, vN - vP, e2, Vb.v - Va.v);
          // Face values weighted by distance. The pressure is first carried
          // to the face midpoint by each cell's gradient, which makes it
          // exact for linear pressures on skewed grids (a hydrostatic state
          // is then exact); the velocity is not, because its gradient jumps
          // where the viscosity does, and carrying it across such a kink
          // would break the discrete incompressibility next to stiff zones.
          const Point2 rP = fc.mid - cP.c, rN = fc.mid - cN.c;
          const double dP = norm(rP), dN = norm(rN);
          const double wP = dN / (dP + dN), wN = 1.0 - wP;
          const auto& gNc = grad[pidx(in, jn)];
          const T uf = wP * uP + wN * uN, vf = wP * vP + wN * vN;
          const T pf = wP * (pP + detail::dot(rP, gP[2])) + wN * (pN + detail::dot(rN, gNc[2]));
          const T sf = thermal ? wP * sP + wN * X(in, jn, 3) : T(0.0);
          const T hoop = axi ? (rf > 0.0 ? uf / rf : gu.x) : T(0.0);
          const Stress st = stress(gu, gv, hoop, pf, factor, sf);
          const T tx = 2.0 * st.eta * (st.dxx * fc.normal.x + st.dxy * fc.normal.y);
          const T ty = 2.0 * st.eta * (st.dxy * fc.normal.x + st.dyy * fc.normal.y);
          FaceFlux F{(pf * fc.normal.x - tx) * fc.area, (pf * fc.normal.y - ty) * fc.area, T(0.0), T(0.0)};
          // Rhie-Chow: the compact pressure difference against the one the
          // cell gradients predict.
          const double delta = norm(e1);
          const Point2 ehat = (1.0 / delta) * e1;
          const T predicted = 0.5 * (detail::dot(ehat, gP[2]) + detail::dot(ehat, gNc[2]));
          T eta_rc = max_of(
              max_of(max_of(st.eta, cell_stress[pidx(i, j)].eta), cell_stress[pidx(in, jn)].eta), eta_floor);
          // With inertia the momentum equation's own coefficient holds the
          // convective part rho |v| delta too (as 1 / a_P of a SIMPLE
          // scheme): where the viscosity vanishes (free fall at an orifice)
          // the stabilisation stays bounded instead of growing as 1 / eta.
          if (rho_inertia > 0.0)
            eta_rc = eta_rc + rho_inertia * delta * sqrt(uf * uf + vf * vf + 1e-300);
          const T df = (beta * delta * delta) / eta_rc;
          const T flux = (uf * fc.normal.x + vf * fc.normal.y -
                          df * ((pN - pP) / delta - predicted) * dot(ehat, fc.normal)) *
                         fc.area;
          F.m = flux;
          if (rho_inertia > 0.0)
          {
            // Convected momentum rho v (v . n) A out of the cell.
            F.u += rho_inertia * flux * uf;
            F.v += rho_inertia * flux * vf;
          }
          if (thermal)
          {
            const T thN = exp(X(in, jn, 3));
            const V2<T> gth = detail::gradient_from_two_differences(e1, thN - thP, e2, Vb.theta - Va.theta);
            const T& upwind = value(flux) > 0.0 ? thP : thN;
            F.e = tm.heat_capacity * tm.rho * upwind * flux -
                  conductivity * detail::dot(fc.normal, gth) * fc.area;
          }
          Ru += F.u, Rv += F.v, Rm += F.m;
          if (thermal)
            Re += F.e;
          if (side == Side::east)
            east_flux = std::move(F), east_known = true;
          else if (side == Side::north)
            north_flux[i - xs_] = std::move(F), north_known[i - xs_] = 1;
        }
        else
        {
          const bool obstacle = g.has_cell(in, jn); // a masked neighbour
          const BoundaryFace& bf = obstacle ? problem_.mask_boundary : boundary_face(side, i, j);
          const V2<T> ub = boundary_velocity(i, j, bf, fc);
          const Point2 e1 = fc.mid - cP.c;
          const V2<T> gu = detail::gradient_from_two_differences(e1, ub.x - uP, e2, Vb.u - Va.u);
          const V2<T> gv = detail::gradient_from_two_differences(e1, ub.y - vP, e2, Vb.v - Va.v);
          const T pb = pP + detail::dot(e1, gP[2]);
          const T thb = thermal ? boundary_theta(i, j, bf, fc) : T(0.0);
          T tx(0.0), ty(0.0), flux(0.0);
          if (bf.kind == BoundaryKind::traction)
          {
            tx = T(bf.traction.x), ty = T(bf.traction.y);
            Ru -= bf.traction.x * fc.area;
            Rv -= bf.traction.y * fc.area;
            flux = (ub.x * fc.normal.x + ub.y * fc.normal.y) * fc.area;
          }
          else
          {
            const T hoop = axi ? (rf > 0.0 ? ub.x / rf : gu.x) : T(0.0);
            const Stress st = stress(gu, gv, hoop, pb, factor, thermal ? log(thb) : T(0.0));
            const T vx = 2.0 * st.eta * (st.dxx * fc.normal.x + st.dxy * fc.normal.y);
            const T vy = 2.0 * st.eta * (st.dxy * fc.normal.x + st.dyy * fc.normal.y);
            if (bf.kind == BoundaryKind::symmetry)
            {
              // Normal traction only.
              const T tn = vx * fc.normal.x + vy * fc.normal.y;
              tx = (tn - pb) * fc.normal.x, ty = (tn - pb) * fc.normal.y;
            }
            else
            {
              tx = vx - pb * fc.normal.x, ty = vy - pb * fc.normal.y;
              flux = (ub.x * fc.normal.x + ub.y * fc.normal.y) * fc.area;
            }
            if (bf.kind == BoundaryKind::friction)
            {
              // The tangential traction is the friction itself (a flux
              // condition: the wall's share of the force balance is mu_w
              // sigma_n exactly, whatever the viscosity next to it); the
              // normal one comes from the stress.
              const Point2 tt{-fc.normal.y, fc.normal.x};
              const T tn = tx * fc.normal.x + ty * fc.normal.y;
              const T ut = ub.x * tt.x + ub.y * tt.y;
              const T up = uP * tt.x + vP * tt.y;
              const T tau =
                  -friction_shear(bf, wall_normal_stress(i, j, fc), ut, up, cell_stress[pidx(i, j)].gd);
              tx = tn * fc.normal.x + tau * tt.x, ty = tn * fc.normal.y + tau * tt.y;
            }
            Ru -= tx * fc.area;
            Rv -= ty * fc.area;
          }
          Rm += flux;
          if (rho_inertia > 0.0)
          {
            Ru += rho_inertia * flux * ub.x;
            Rv += rho_inertia * flux * ub.y;
          }
          if (thermal)
          {
            // Inflow brings the boundary's theta (the cell's when insulated);
            // conduction only through faces of given theta.
            Re += tm.heat_capacity * tm.rho * (value(flux) > 0.0 ? thP : thb) * flux;
            if (theta_given(bf))
            {
              const V2<T> gth = detail::gradient_from_two_differences(e1, thb - thP, e2, Vb.theta - Va.theta);
              Re -= conductivity * detail::dot(fc.normal, gth) * fc.area;
            }
          }
          if (record && record->boundary && side == record->side && !obstacle)
          {
            const int k = (side == Side::west || side == Side::east) ? j : i;
            double* r = record->boundary->data() + 6 * static_cast<std::size_t>(k);
            r[0] = value(ub.x), r[1] = value(ub.y), r[2] = value(pb), r[3] = value(tx), r[4] = value(ty);
            r[5] = thermal ? value(thb) : 0.0;
          }
        }
      }
      const std::size_t k = static_cast<std::size_t>(j) * nx + i;
      const Stress& sc = cell_stress[pidx(i, j)];
      if (axi)
        // The hoop stress sigma_tt = -p + 2 eta u_r / r acts on the r balance.
        Ru += (-pP + 2.0 * sc.eta * uP / cP.c.x) * cP.area;
      if (!problem_.body_force.empty())
      {
        Ru -= problem_.body_force[2 * k] * cP.volume;
        Rv -= problem_.body_force[2 * k + 1] * cP.volume;
      }
      const double scale = problem_.reference_viscosity / std::sqrt(cP.area);
      T Rmass = Rm * scale;
      if (problem_.pin_pressure && i == 0 && j == 0)
        Rmass = (pP - problem_.pressure_reference) * (cP.volume / std::sqrt(cP.area));
      T Rtheta(0.0);
      if (thermal)
      {
        // Shear heating less frictional cooling, |gd| (tau - mu p).
        const T gd_smooth = sqrt(sc.gd * sc.gd + tm.shear_rate_min * tm.shear_rate_min) - tm.shear_rate_min;
        const T Q = sc.eta * sc.gd * sc.gd - tm.friction * max_of(pP, 0.0) * gd_smooth;
        Rtheta = Re - Q * cP.volume;
      }
      if (xdot)
      {
        // The transient's mass terms: rho du/dt and (3/2) rho dtheta/dt
        // = (3/2) rho theta d(ln theta)/dt over the cell.
        const double rho = thermal ? tm.rho : problem_.density;
        Ru += rho * cP.volume * Xdot(i, j, 0);
        Rv += rho * cP.volume * Xdot(i, j, 1);
        if (thermal)
          Rtheta += tm.heat_capacity * tm.rho * cP.volume * thP * Xdot(i, j, 3);
      }
      else if (xprev)
      {
        // Pseudo-transient relaxation, in units of the viscous (momentum)
        // and conduction (energy) times of the cell.
        const double w = cP.volume / cP.area / ptc_dt_;
        Ru += problem_.reference_viscosity * w * (uP - xprev[j][i][0]);
        Rv += problem_.reference_viscosity * w * (vP - xprev[j][i][1]);
        if (thermal)
          Rtheta += conductivity * w * (thP - std::exp(xprev[j][i][3]));
      }
      emit(i, j, 0, Ru);
      emit(i, j, 1, Rv);
      emit(i, j, 2, Rmass);
      if (thermal)
        emit(i, j, 3, Rtheta);
    }
  }
}

} // namespace granular::fv
