#include "fv/vertical_chute.h"

#include "core/error.h"
#include "core/roots.h"
#include "fv/grid1d.h"
#include "fv/quadrature.h"
#include "fv/validation.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace granular::fv
{
using core::fmt;
using core::require;
using Problem = VerticalChuteProblem;

namespace
{

void validate(const Problem& pr)
{
  require(std::isfinite(pr.half_width) && pr.half_width > 0.0, "width", pr.half_width, "(0, inf) m");
  if (!pr.law)
    throw core::InvalidArgument("vertical chute: a friction law is required");
  require_grains_and_grid(pr.d, pr.rho_p, pr.cells);
  if (pr.model == Problem::Model::incompressible)
    require_solid_fraction(pr.phi);
  else
  {
    require(pr.phi_max > 0.0 && pr.phi_max <= 1.0, "phi_max", pr.phi_max, "(0, 1]");
    require(pr.phi_min > 0.0 && pr.phi_min < pr.phi_max, "phi_min", pr.phi_min, "(0, phi_max)");
    require(std::isfinite(pr.dilatancy_slope) && pr.dilatancy_slope >= 0.0, "dilatancy_slope",
            pr.dilatancy_slope, "[0, inf) (0: phi_max - phi_min)");
  }
  require(std::isfinite(pr.g) && pr.g > 0.0, "g", pr.g, "(0, inf) m/s^2");
  if (pr.wall == Problem::Wall::coulomb)
    require(std::isfinite(pr.mu_w) && pr.mu_w > 0.0, "wall_friction", pr.mu_w, "(0, inf)");
  if (pr.wall == Problem::Wall::navier)
    require(std::isfinite(pr.slip_length) && pr.slip_length >= 0.0, "slip_length", pr.slip_length,
            "[0, inf) m");
  if (pr.wall == Problem::Wall::law && !pr.wall_law)
    throw core::InvalidArgument("vertical chute: wall = law needs a wall law object");
}

// The stress and shear-rate profiles at one pressure.
struct Profile
{
  const Problem* pr = nullptr;
  double p = 0.0, vel_scale = 0.0, c = 1.0, tau_w = 0.0, plug = 0.0;
  bool compressible = false;
  std::vector<double> y, t, dt; ///< closure: tau and dtau/dy on a fine table

  double slope() const { return pr->dilatancy_slope > 0.0 ? pr->dilatancy_slope : pr->phi_max - pr->phi_min; }
  double phi_of(double mu_star) const
  {
    if (!compressible)
      return pr->phi;
    const double I = pr->law->inertial_number(mu_star);
    const double I_max = (pr->phi_max - pr->phi_min) / slope();
    if (I > I_max)
      throw core::SolverError("vertical chute (phi closure): I = " + fmt(I) + " > " + fmt(I_max) +
                              ", looser than phi_min: the closure does not hold");
    return pr->phi_max - slope() * I;
  }
  // Net downward body force per volume at solid fraction phi.
  double body_force(double phi) const { return pr->rho_p * phi * pr->g - pr->gas_pressure_gradient; }
  double tau(double yy) const
  {
    if (!compressible)
      return body_force(pr->phi) * c * yy;
    // Cubic Hermite between table points, with the slopes from the ODE.
    const auto it = std::upper_bound(y.begin(), y.end(), yy);
    const std::size_t k = std::clamp<std::size_t>(it - y.begin(), 1, y.size() - 1) - 1;
    const double h = y[k + 1] - y[k], s = (yy - y[k]) / h;
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * t[k] + (s3 - 2 * s2 + s) * h * dt[k] + (-2 * s3 + 3 * s2) * t[k + 1] +
           (s3 - s2) * h * dt[k + 1];
  }
  double shear_rate(double yy) const { return pr->law->inertial_number(tau(yy) / p) * vel_scale / pr->d; }
  double phi(double yy) const { return phi_of(tau(yy) / p); }
  /// Mass inside y per unit depth (slot) or per radian (pipe), times g:
  /// (a tau)' = a (rho_p phi g - G), a = 1 (slot) or r (pipe), so the mass
  /// is (a tau + G int a) / g.
  double flux_weight(double yy) const
  {
    const bool slot = pr->geometry == Problem::Geometry::slot;
    return tau(yy) * (slot ? 1.0 : yy) + pr->gas_pressure_gradient * (slot ? yy : 0.5 * yy * yy);
  }
};

// d tau/dy = rho_p phi g (slot); d tau/dr = rho_p phi g - tau/r (pipe).
double stress_slope(const Profile& prof, double yy, double tt)
{
  const Problem& pr = *prof.pr;
  const double w = prof.body_force(prof.phi_of(tt / prof.p));
  if (pr.geometry == Problem::Geometry::slot)
    return w;
  return yy > 0.0 ? w - tt / yy : 0.5 * w;
}

Profile make_profile(const Problem& pr, double p)
{
  Profile prof;
  prof.pr = &pr;
  prof.p = p;
  prof.vel_scale = std::sqrt(p / pr.rho_p);
  prof.c = pr.geometry == Problem::Geometry::slot ? 1.0 : 0.5;
  prof.compressible = pr.model == Problem::Model::phi_closure;
  const double mu_s = pr.law->mu_static();
  if (!prof.compressible)
  {
    prof.tau_w = prof.tau(pr.half_width);
    prof.plug = std::min(pr.half_width, mu_s * p / (prof.body_force(pr.phi) * prof.c));
    return prof;
  }
  // Integrate the stress from the centre (tau = 0) by RK4 on a fine table.
  const int n = 4 * std::max(pr.cells, 50);
  const double h = pr.half_width / n;
  prof.y.resize(n + 1);
  prof.t.resize(n + 1);
  prof.dt.resize(n + 1);
  double tt = 0.0;
  for (int k = 0; k <= n; ++k)
  {
    const double yy = k * h;
    prof.y[k] = yy;
    prof.t[k] = tt;
    prof.dt[k] = stress_slope(prof, yy, tt);
    if (k == n)
      break;
    // In the pipe tau ~ r near the axis; the slope's tau/r form is regular.
    const double k1 = prof.dt[k];
    const double k2 = stress_slope(prof, yy + 0.5 * h, tt + 0.5 * h * k1);
    const double k3 = stress_slope(prof, yy + 0.5 * h, tt + 0.5 * h * k2);
    const double k4 = stress_slope(prof, yy + h, tt + h * k3);
    tt += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0;
  }
  prof.tau_w = prof.t.back();
  // Plug edge: where tau/p first exceeds mu_s.
  prof.plug = pr.half_width;
  for (int k = 1; k <= n; ++k)
    if (prof.t[k] / p > mu_s)
    {
      prof.plug = core::brent([&](double yy) { return prof.tau(yy) / p - mu_s; }, prof.y[k - 1], prof.y[k],
                              "vertical chute: plug edge")
                      .x;
      break;
    }
  return prof;
}

// int gd dy and int gd(s) m(s) ds over the section, m(s) = mass inside s
// (per unit g): the flow rate follows by integrating by parts.
struct Moments
{
  double A, B;
};

Moments moments(const Profile& prof, const Grid1D& grid)
{
  const std::vector<double> brk{prof.plug};
  Moments m{0.0, 0.0};
  for (std::size_t i = 0; i + 1 < grid.faces.size(); ++i)
  {
    const double a = grid.faces[i], b = grid.faces[i + 1];
    if (b <= brk[0])
      continue; // inside the plug: no shear
    m.A += gauss5_split([&](double y) { return prof.shear_rate(y); }, a, b, brk);
    m.B += gauss5_split([&](double y) { return prof.flux_weight(y) * prof.shear_rate(y); }, a, b, brk);
  }
  return m;
}

double flow_rate_of(const Problem& pr, const Profile& prof, double u_w, const Moments& m)
{
  // Q = int rho u dA with u = u_w + int_y^b gd: by parts, the inner mass
  // m(s) = tau(s) a(s) / g weights the shear rate.
  const double b = pr.half_width;
  const double factor = pr.geometry == Problem::Geometry::slot ? 2.0 : 2.0 * M_PI;
  return factor * (u_w * prof.flux_weight(b) + m.B) / pr.g;
}

// Slip velocity for walls that set it from the state at the wall;
// +inf where the wall cannot hold the stress (no steady state).
double wall_velocity(const Problem& pr, const Profile& prof)
{
  switch (pr.wall)
  {
  case Problem::Wall::no_slip: return 0.0;
  case Problem::Wall::navier: return pr.slip_length * prof.shear_rate(pr.half_width);
  case Problem::Wall::law:
  {
    const double target = prof.tau_w / prof.p;
    const double I_w = prof.shear_rate(pr.half_width) * pr.d / prof.vel_scale;
    auto excess = [&](double v) { return pr.wall_law->friction(v, I_w).value - target; };
    if (excess(0.0) >= 0.0)
      return 0.0;
    double hi = 1e-6;
    while (excess(hi) < 0.0)
    {
      hi *= 4.0;
      if (hi > 1e12)
        return std::numeric_limits<double>::infinity();
    }
    return core::brent(excess, 0.0, hi, "wall law: slip velocity").x * prof.vel_scale;
  }
  case Problem::Wall::coulomb: break;
  }
  return 0.0;
}

} // namespace

VerticalChuteSolution solve_vertical_chute(const Problem& pr, ChuteConstraint constraint, double value)
{
  validate(pr);
  require(std::isfinite(value) && value > 0.0,
          constraint == ChuteConstraint::flow_rate
              ? "flow_rate"
              : (constraint == ChuteConstraint::plug_velocity ? "plug_velocity" : "pressure"),
          value, "(0, inf)");
  const Grid1D grid = graded_grid(pr.half_width, pr.cells, Cluster::end, pr.grading);
  const bool compressible = pr.model == Problem::Model::phi_closure;
  const double c = pr.geometry == Problem::Geometry::slot ? 1.0 : 0.5;
  // Wall stress bounds: exact for the incompressible model; for the
  // closure, between the loosest and the densest column.
  const double phi_hi = compressible ? pr.phi_max : pr.phi;
  const double phi_lo = compressible ? pr.phi_min : pr.phi;
  // With gas the loosest column must still weigh more than the gas carries.
  const double G = pr.gas_pressure_gradient;
  require(std::isfinite(G) && G >= 0.0, "gas_pressure_gradient", G, "[0, inf) Pa/m");
  if (!(pr.rho_p * phi_lo * pr.g - G > 0.0))
    throw core::SolverError(
        "vertical chute: the gas pressure gradient " + fmt(G) +
        " Pa/m reaches the weight of the loosest packing, rho_p phi g = " + fmt(pr.rho_p * phi_lo * pr.g) +
        " Pa/m: the bed fluidises (below "
        "fluidisation only)");
  const double tau_w_max = (pr.rho_p * phi_hi * pr.g - G) * c * pr.half_width;
  const double tau_w_min = (pr.rho_p * phi_lo * pr.g - G) * c * pr.half_width;
  const double mu_sup = pr.law->mu_sup();
  int evaluations = 0;

  double p = 0.0, u_w = 0.0;
  auto no_steady = [&](double ratio) {
    return core::SolverError("vertical chute: no steady fully developed flow: the wall stress ratio "
                             "tau_w/p = " +
                             fmt(ratio) + " reaches the largest friction of mu(I), " + fmt(mu_sup) +
                             " (the material accelerates)");
  };
  auto check_wall_ratio = [&](double pp) {
    if (tau_w_min / pp >= mu_sup)
      throw no_steady(tau_w_min / pp);
  };

  if (pr.wall == Problem::Wall::coulomb)
  {
    if (constraint == ChuteConstraint::pressure)
      throw core::InvalidArgument("with a Coulomb wall the pressure follows from the wall friction "
                                  "(p = tau_w / mu_w); impose flow_rate or plug_velocity instead");
    if (pr.mu_w >= mu_sup)
      throw no_steady(pr.mu_w);
    if (!compressible)
      p = tau_w_max / pr.mu_w;
    else
    {
      // tau_w(p) = mu_w p, tau_w between the loosest and densest columns.
      auto F = [&](double pp) {
        try
        {
          return make_profile(pr, pp).tau_w / pp - pr.mu_w;
        }
        catch (const std::exception&)
        {
          return 1.0; // too loose for the closure: the ratio is too high
        }
      };
      // A dense plug (mu_w below mu_s) sits at the upper end of the
      // bracket, where F vanishes to round-off: take it as it is. The
      // round-off is that of the stress table's 4 cells RK4 steps (1e-13
      // of mu_w at 200 cells, of either sign: a tolerance of a few
      // epsilon refused smooth walls at some gas gradients).
      const double p_dense = tau_w_max / pr.mu_w;
      const double F_dense = F(p_dense);
      if (std::abs(F_dense) <= 1e-10 * pr.mu_w)
        p = p_dense;
      else
      {
        const auto no_state = [&] {
          return core::ClosureLimitError(
              "vertical chute (phi closure): no state at the Coulomb wall friction mu_w = " + fmt(pr.mu_w) +
              ": the wall layer would have to loosen past phi_min = " + fmt(pr.phi_min) +
              ", where mu(I) reaches only " +
              fmt(pr.law->mu((pr.phi_max - pr.phi_min) /
                             (pr.dilatancy_slope > 0.0 ? pr.dilatancy_slope : pr.phi_max - pr.phi_min))));
        };
        if (F(tau_w_min / pr.mu_w) > 0.0 && F_dense > 0.0)
          throw no_state();
        p = core::brent(F, tau_w_min / pr.mu_w, p_dense,
                        "vertical chute (phi closure): pressure at the Coulomb wall", 0.0, 4e-16)
                .x;
        // The bracket may close on the edge where the closure stops (F
        // jumps there) rather than on a root: a wall friction above the
        // friction of the loosest packing has no state within the closure.
        if (!(std::abs(F(p)) <= 1e-8 * pr.mu_w))
          throw no_state();
      }
    }
    const Profile prof = make_profile(pr, p);
    const Moments m = moments(prof, grid);
    ++evaluations;
    if (constraint == ChuteConstraint::flow_rate)
    {
      const double shear_part = flow_rate_of(pr, prof, 0.0, m);
      const double wall_factor = flow_rate_of(pr, prof, 1.0, m) - shear_part;
      u_w = (value - shear_part) / wall_factor;
      if (u_w < 0.0)
        throw core::NegativeSlipError("flow_rate = " + fmt(value) +
                                      " would need a negative slip velocity: "
                                      "with this wall friction the shear zone alone carries " +
                                      fmt(shear_part) + "; the flow rate must be at least that");
    }
    else
    {
      u_w = value - m.A;
      if (u_w < 0.0)
        throw core::NegativeSlipError("plug_velocity = " + fmt(value) +
                                      " would need a negative slip velocity: "
                                      "the shear zone alone gives " +
                                      fmt(m.A) + " m/s");
    }
  }
  else
  {
    // Target quantity at a trial pressure: decreases as p grows.
    auto target_at = [&](double pp) {
      Profile prof;
      try
      {
        prof = make_profile(pr, pp);
      }
      catch (const core::SolverError&)
      {
        return std::numeric_limits<double>::infinity(); // beyond the closure
      }
      const double uw = wall_velocity(pr, prof);
      if (!std::isfinite(uw))
        return std::numeric_limits<double>::infinity();
      const Moments m = moments(prof, grid);
      ++evaluations;
      return constraint == ChuteConstraint::flow_rate ? flow_rate_of(pr, prof, uw, m) : uw + m.A;
    };
    if (constraint == ChuteConstraint::pressure)
      p = value;
    else
    {
      // Bracket in log p: at p_hi the section is a plug (no shear; only slip).
      const double p_hi_plug = tau_w_max / pr.law->mu_static();
      double lo = std::isfinite(mu_sup) ? std::log(tau_w_min / mu_sup) + 1e-12 : std::log(p_hi_plug) - 2.0;
      double hi = std::log(p_hi_plug) + 1e-9;
      auto F = [&](double lp) {
        const double t = target_at(std::exp(lp));
        return std::isfinite(t) ? std::log(t / value) : 700.0;
      };
      // The plug end may still carry slip (Navier, wall law): move up.
      for (int k = 0; k < 200 && F(hi) > 0.0; ++k)
        hi += 1.0;
      // Move down until the target is exceeded (a bounded mu(I) starts at
      // its limit already, where the shear rate diverges).
      if (!std::isfinite(mu_sup))
        for (int k = 0; k < 200 && F(lo) < 0.0; ++k)
          lo -= 1.0;
      if (F(lo) < 0.0)
        throw core::SolverError("vertical chute: the imposed value is out of reach: even at the largest "
                                "admissible stress ratio the section delivers less");
      if (F(hi) > 0.0)
        throw core::SolverError("vertical chute: could not bracket the pressure");
      p = std::exp(core::brent(F, lo, hi, "vertical chute: pressure from the constraint", 1e-16, 4e-16).x);
      // The bracket may close on the edge where the closure stops (phi
      // reaching phi_min at the wall) rather than on a root: refuse that.
      const double reached = target_at(p);
      if (!(std::abs(reached / value - 1.0) < 1e-6))
        throw core::SolverError(
            "vertical chute: the imposed " +
            std::string(constraint == ChuteConstraint::flow_rate ? "flow_rate" : "plug_velocity") + " = " +
            fmt(value) + " is out of reach: the closest the section comes is about " +
            fmt(std::isfinite(reached) ? reached : target_at(p * (1.0 + 1e-9))) + " (at p = " + fmt(p) +
            " Pa)" +
            (compressible ? "; beyond it the phi closure would loosen the wall layer past phi_min" : ""));
    }
    check_wall_ratio(p);
    const Profile prof = make_profile(pr, p);
    u_w = wall_velocity(pr, prof);
    if (!std::isfinite(u_w))
      throw core::SolverError("vertical chute: the wall law cannot hold tau_w/p = " + fmt(prof.tau_w / p) +
                              ": no steady state at this pressure");
  }

  // The profile on the faces.
  const Profile prof = make_profile(pr, p);
  if (prof.tau_w / p >= mu_sup)
    throw no_steady(prof.tau_w / p);
  const std::vector<double> brk{prof.plug};
  const int n = grid.cells();
  VerticalChuteSolution s;
  s.y = grid.faces;
  s.u.assign(n + 1, 0.0);
  s.u[n] = u_w;
  for (int i = n - 1; i >= 0; --i)
  {
    const double a = grid.faces[i], b = grid.faces[i + 1];
    const double piece =
        b <= brk[0] ? 0.0 : gauss5_split([&](double y) { return prof.shear_rate(y); }, a, b, brk);
    s.u[i] = s.u[i + 1] + piece;
  }
  for (double y : s.y)
  {
    s.tau.push_back(prof.tau(y));
    s.mu_star.push_back(prof.tau(y) / p);
    s.shear_rate.push_back(prof.shear_rate(y));
    s.I.push_back(s.shear_rate.back() * pr.d / prof.vel_scale);
    s.phi.push_back(prof.phi(y));
  }
  const Moments m = moments(prof, grid);
  s.p = p;
  s.u_wall = u_w;
  s.u_plug = s.u[0];
  s.flow_rate = flow_rate_of(pr, prof, u_w, m);
  s.shear_flow_rate = flow_rate_of(pr, prof, 0.0, m);
  s.plug_edge = brk[0];
  s.wall_shear_rate = s.shear_rate.back();
  s.evaluations = evaluations + 1;
  return s;
}

} // namespace granular::fv
