#include "fv/yield_stress_chute.h"

#include "core/error.h"
#include "fv/grid1d.h"
#include "fv/pseudo_transient.h"

#include <algorithm>
#include <cmath>

namespace granular::fv
{
using core::fmt;
using core::require;
using Problem = YieldStressChuteProblem;
using Boundary = YieldStressChuteProblem::EnergyBoundary;

namespace
{

// The discretised layer; velocities scale with sqrt(g d), times with
// sqrt(d/g).
struct Column
{
  const Problem& pr;
  const rheology::YieldStressModel& m;
  Grid1D grid;
  int n;
  double rho, d, U, ts;
  double sin_t, cos_t, B0, k_coef, gd_min, T_floor;
  std::vector<double> h, dz, tau_f, p_f, p_c;

  Column(const Problem& p, const rheology::YieldStressModel& model)
      : pr(p), m(model), grid(graded_grid(p.depth, p.cells, Cluster::both, p.grading)), n(p.cells)
  {
    rho = m.rho();
    d = m.d();
    U = std::sqrt(p.g * d);
    ts = std::sqrt(d / p.g);
    sin_t = std::sin(p.angle);
    cos_t = std::cos(p.angle);
    B0 = rho * d * d * m.eta_0();
    k_coef = m.k_0() * rho * d * d;
    gd_min = m.regularization().gd_min;
    T_floor = p.T_floor > 0.0 ? p.T_floor : 1e-8 * p.g * d;
    h = cell_widths(grid);
    dz = face_distances(grid);
    for (int i = 0; i < n; ++i)
      p_c.push_back(pressure(grid.centres[i]));
    for (int j = 0; j <= n; ++j)
    {
      tau_f.push_back(shear(grid.faces[j]));
      p_f.push_back(pressure(grid.faces[j]));
    }
    tau_f[n] = 0.0;
  }

  double shear(double z) const { return rho * pr.g * sin_t * (pr.depth - z); }
  double pressure(double z) const { return rho * pr.g * cos_t * (pr.depth - z + pr.z0); }

  // The regularised law: odd in gd, strictly increasing.
  double stress(double p, double gd, double T) const
  {
    const double ge = std::hypot(gd, gd_min);
    return m.mu_y() * p * gd / ge + B0 * m.f().value(T) * gd * ge;
  }

  // Its inverse for tau >= 0, by Newton safeguarded by bisection on
  // [0, sqrt(tau/B)] (B gd ge >= B gd^2), to round-off: the outer Newton
  // differentiates through it.
  double shear_rate(double tau, double p, double T) const
  {
    if (tau <= 0.0)
      return 0.0;
    const double A = m.mu_y() * p, B = B0 * m.f().value(T);
    double lo = 0.0, hi = std::sqrt(tau / B);
    double x = tau > A ? std::sqrt((tau - A) / B) : std::min(hi, gd_min * tau / std::max(A, 1e-300));
    x = std::clamp(x, lo, hi);
    for (int it = 0; it < 200; ++it)
    {
      const double ge = std::hypot(x, gd_min);
      const double phi = A * x / ge + B * x * ge - tau;
      if (phi == 0.0)
        return x;
      (phi > 0.0 ? hi : lo) = x;
      const double dphi = A * gd_min * gd_min / (ge * ge * ge) + B * (ge + x * x / ge);
      double next = x - phi / dphi;
      if (!(next > lo && next < hi))
        next = 0.5 * (lo + hi);
      if (std::abs(next - x) <= 1e-15 * next || hi - lo <= 1e-15 * hi)
        return next;
      x = next;
    }
    return x;
  }

  double conductivity(double gd) const { return k_coef * std::hypot(gd, gd_min); }
  double cooling_switch(double T) const { return T / (T + T_floor); }

  double T_face(int j, const double* s) const
  {
    if (j == 0)
      return pr.base_energy == Boundary::fixed ? pr.T_base : std::exp(s[0]);
    if (j == n)
      return pr.surface_energy == Boundary::fixed ? pr.T_surface : std::exp(s[n - 1]);
    return std::exp(0.5 * (s[j - 1] + s[j]));
  }

  // k dT/dz across face j (0 for an insulated boundary).
  double gradient_flux(int j, const double* s, const double* gd) const
  {
    double left, right;
    if (j == 0)
    {
      if (pr.base_energy == Boundary::insulated)
        return 0.0;
      left = pr.T_base;
      right = std::exp(s[0]);
    }
    else if (j == n)
    {
      if (pr.surface_energy == Boundary::insulated)
        return 0.0;
      left = std::exp(s[n - 1]);
      right = pr.T_surface;
    }
    else
    {
      left = std::exp(s[j - 1]);
      right = std::exp(s[j]);
    }
    return conductivity(gd[j]) * (right - left) / dz[j];
  }

  // Shear heating minus frictional cooling in cell i [W/m^3], from the
  // face shear rates and stresses (the work tau gd averaged over the two
  // faces, consistent with the momentum fluxes).
  double source(int i, const double* s, const double* gd, const double* tau) const
  {
    const double work = 0.5 * (tau[i] * gd[i] + tau[i + 1] * gd[i + 1]);
    const double rate = 0.5 * (std::abs(gd[i]) + std::abs(gd[i + 1]));
    return work - m.mu() * p_c[i] * rate * cooling_switch(std::exp(s[i]));
  }

  // Energy residual of cell i, scaled by rho (g d)^(3/2) h/d; Tdot_h =
  // (3/2) rho h dT/dt. Constant scaling keeps it smooth and linear in T'
  // (IDA). Every term vanishes with T, so a converged cold state is only
  // as accurate as the tolerance allows: results classify such states as
  // jammed rather than report their profiles as flow.
  double energy_residual(int i, const double* s, const double* gd, const double* tau, double Tdot_h) const
  {
    return (gradient_flux(i + 1, s, gd) - gradient_flux(i, s, gd) + source(i, s, gd, tau) * h[i] - Tdot_h) /
           (rho * U * U * U * h[i] / d);
  }

  // Face shear rates of the steady state: the exact momentum balance gives
  // tau at the faces, the law gives gd.
  void steady_shear_rates(const double* s, std::vector<double>& gd) const
  {
    gd.assign(n + 1, 0.0);
    for (int j = 0; j < n; ++j)
      gd[j] = shear_rate(tau_f[j], p_f[j], T_face(j, s));
  }
};

void validate(const Problem& pr)
{
  require(std::isfinite(pr.depth) && pr.depth > 0.0, "depth", pr.depth, "(0, inf) m");
  require(std::isfinite(pr.angle) && pr.angle > 0.0 && pr.angle < 0.5 * M_PI, "angle", pr.angle,
          "(0, pi/2) rad");
  require(std::isfinite(pr.z0) && pr.z0 >= 0.0, "z0", pr.z0, "[0, inf) m");
  require(std::isfinite(pr.g) && pr.g > 0.0, "g", pr.g, "(0, inf) m/s^2");
  if (!pr.model)
    throw core::InvalidArgument("yield-stress chute: a YieldStressModel is required");
  require(pr.model->regularization().gd_min > 0.0, "gd_min", pr.model->regularization().gd_min,
          "(0, inf) 1/s (the chute needs a minimum shear rate: jammed layers)");
  require(pr.cells >= 4, "cells", pr.cells, "[4, inf)");
  require(std::isfinite(pr.T_floor) && pr.T_floor >= 0.0, "T_floor", pr.T_floor, "[0, inf) m^2/s^2");
  if (pr.base_energy == Boundary::fixed)
    require(std::isfinite(pr.T_base) && pr.T_base > 0.0, "T_base", pr.T_base, "(0, inf) m^2/s^2");
  if (pr.surface_energy == Boundary::fixed)
    require(std::isfinite(pr.T_surface) && pr.T_surface > 0.0, "T_surface", pr.T_surface, "(0, inf) m^2/s^2");
}

// Heights where tau/p crosses a friction coefficient (tau/p falls with z).
double crossing_height(const Column& c, double friction)
{
  // tan(theta) (H - z) = friction (H - z + z0)
  const double t = std::tan(c.pr.angle);
  if (t <= friction)
    return 0.0;
  return std::clamp(c.pr.depth - friction * c.pr.z0 / (t - friction), 0.0, c.pr.depth);
}

} // namespace

YieldStressChuteSolution yield_stress_chute_fields(const Problem& pr, const YieldStressChuteState& st)
{
  validate(pr);
  const Column c(pr, *pr.model);
  const int n = c.n;
  if (static_cast<int>(st.T.size()) != n || static_cast<int>(st.u.size()) != n)
    throw core::InvalidArgument("yield-stress chute: the state has " + std::to_string(st.T.size()) +
                                " values of T and " + std::to_string(st.u.size()) + " of u, the grid " +
                                std::to_string(n) + " cells");
  std::vector<double> s(n);
  for (int i = 0; i < n; ++i)
  {
    require(std::isfinite(st.T[i]) && st.T[i] > 0.0, "T", st.T[i], "(0, inf) m^2/s^2");
    s[i] = std::log(st.T[i]);
  }
  YieldStressChuteSolution out;
  out.z_centres = c.grid.centres;
  out.u_centres = st.u;
  out.T = st.T;
  out.z = c.grid.faces;
  out.p = c.p_f;
  std::vector<double> gd(n + 1, 0.0), tau(n + 1, 0.0);
  gd[0] = st.u[0] / c.dz[0];
  for (int j = 1; j < n; ++j)
    gd[j] = (st.u[j] - st.u[j - 1]) / c.dz[j];
  for (int j = 0; j < n; ++j)
    tau[j] = c.stress(c.p_f[j], gd[j], c.T_face(j, s.data()));
  out.shear_rate = gd;
  out.tau = tau;
  out.u.push_back(0.0);
  for (int j = 1; j < n; ++j)
    out.u.push_back(0.5 * (st.u[j - 1] + st.u[j]));
  out.u.push_back(st.u[n - 1]);
  for (int j = 0; j <= n; ++j)
    out.T_faces.push_back(c.T_face(j, s.data()));
  out.u_surface = st.u[n - 1];
  double q_abs = 0.0;
  for (int i = 0; i < n; ++i)
  {
    out.flow_rate += c.rho * st.u[i] * c.h[i];
    const double q = c.source(i, s.data(), gd.data(), tau.data()) * c.h[i];
    out.source_integral += q;
    q_abs += std::abs(q);
  }
  out.base_heat_flux = -c.gradient_flux(0, s.data(), gd.data());
  out.surface_heat_flux = c.gradient_flux(n, s.data(), gd.data());
  out.energy_residual =
      q_abs > 0.0 ? (out.base_heat_flux + out.surface_heat_flux + out.source_integral) / q_abs : 0.0;
  out.yield_height = crossing_height(c, pr.model->mu_y());
  out.heating_height = crossing_height(c, pr.model->mu());
  return out;
}

YieldStressChuteSolution solve_yield_stress_chute(const Problem& pr, const std::vector<double>& T_initial)
{
  validate(pr);
  const Column c(pr, *pr.model);
  const int n = c.n;
  std::vector<double> s(n);
  if (!T_initial.empty())
  {
    if (static_cast<int>(T_initial.size()) != n)
      throw core::InvalidArgument("T_initial has " + std::to_string(T_initial.size()) + " values, the grid " +
                                  std::to_string(n) + " cells");
    for (int i = 0; i < n; ++i)
    {
      require(std::isfinite(T_initial[i]) && T_initial[i] > 0.0, "T_initial", T_initial[i],
              "(0, inf) m^2/s^2");
      s[i] = std::log(T_initial[i]);
    }
  }
  else
  {
    const double T0 = pr.base_energy == Boundary::fixed      ? pr.T_base
                      : pr.surface_energy == Boundary::fixed ? pr.T_surface
                                                             : 0.1 * pr.g * c.d;
    s.assign(n, std::log(T0));
    // Grid sequencing: the steady state on half the cells (itself so
    // seeded), ln T interpolated. From a uniform guess Newton fails on fine
    // grids (the plug's T falls by orders of magnitude over a few cells);
    // from the coarse state it converges in a few iterations.
    if (n > 32)
    {
      Problem coarse = pr;
      coarse.cells = n / 2;
      try
      {
        const YieldStressChuteSolution cs = solve_yield_stress_chute(coarse);
        std::vector<double> log_T;
        for (double T : cs.T)
          log_T.push_back(std::log(T));
        for (int i = 0; i < n; ++i)
          s[i] = interpolate(c.grid.centres[i], cs.z_centres, log_T);
      }
      catch (const core::SolverError&)
      {}
    }
  }
  auto residual = [&](const double* x, double* f, const double* x_old, double dt) {
    for (int i = 0; i < n; ++i)
      if (!(x[i] > -80.0 && x[i] < 40.0))
        return 1; // T out of any physical range: shorten the step
    std::vector<double> gd;
    c.steady_shear_rates(x, gd);
    for (int i = 0; i < n; ++i)
    {
      const double Tdot_h = x_old ? 1.5 * c.rho * c.h[i] * (std::exp(x[i]) - std::exp(x_old[i])) / dt : 0.0;
      f[i] = c.energy_residual(i, x, gd.data(), c.tau_f.data(), Tdot_h);
    }
    return 0;
  };
  // Pseudo-time scale: conduction across the layer at the shear rate of
  // a Bagnold layer, (3/2) H^2 / (k_0 d^2 sqrt(g/d)).
  const double time_scale = 1.5 * pr.depth * pr.depth / (pr.model->k_0() * c.d * c.d / c.ts);
  SteadySolveStatistics st;
  try
  {
    st = solve_steady(n, 1, 1, residual, s, pr.newton, time_scale, "yield-stress chute");
  }
  catch (const core::SolverError& e)
  {
    core::SolverError::Iterate last{{"z_centres", c.grid.centres}, {"T", {}}};
    for (double v : s)
      last[1].second.push_back(std::exp(v));
    throw core::SolverError(e.what(), std::move(last));
  }
  std::vector<double> gd;
  c.steady_shear_rates(s.data(), gd);
  YieldStressChuteState state;
  double u = 0.0;
  for (int i = 0; i < n; ++i)
  {
    u += gd[i] * c.dz[i];
    state.u.push_back(u);
    state.T.push_back(std::exp(s[i]));
  }
  YieldStressChuteSolution out = yield_stress_chute_fields(pr, state);
  out.newton_iterations = st.newton_iterations;
  out.residual_evaluations = st.residual_evaluations;
  out.continuation_steps = st.continuation_steps;
  return out;
}

YieldStressTransient run_yield_stress_transient(const Problem& pr, const std::vector<double>& T_initial,
                                                const YieldStressTransientOptions& opt)
{
  validate(pr);
  const Column c(pr, *pr.model);
  const int n = c.n;
  require(std::isfinite(opt.t_end) && opt.t_end > 0.0, "t_end", opt.t_end, "(0, inf) s");
  require(opt.outputs >= 2, "outputs", opt.outputs, "[2, inf)");
  if (static_cast<int>(T_initial.size()) != n)
    throw core::InvalidArgument("T_initial needs " + std::to_string(n) + " values (cell centres), got " +
                                std::to_string(T_initial.size()));
  std::vector<double> y(n);
  for (int i = 0; i < n; ++i)
  {
    require(std::isfinite(T_initial[i]) && T_initial[i] > 0.0, "T_initial", T_initial[i], "(0, inf) m^2/s^2");
    y[i] = std::log(T_initial[i]);
  }
  const double ts = c.ts;
  std::vector<double> gd;
  auto residual = [&](double, const double* s, const double* sp, double* r) {
    for (int i = 0; i < n; ++i)
      if (!(s[i] > -80.0 && s[i] < 40.0))
        return 1;
    c.steady_shear_rates(s, gd);
    for (int i = 0; i < n; ++i)
      r[i] = c.energy_residual(i, s, gd.data(), c.tau_f.data(),
                               1.5 * c.rho * c.h[i] * std::exp(s[i]) * sp[i] / ts);
    return 0;
  };
  const double t_end = opt.t_end / ts;
  std::vector<double> times;
  const double t_first = std::min(1e-2, 1e-3 * t_end);
  for (int k = 0; k < opt.outputs; ++k)
    times.push_back(t_first * std::pow(t_end / t_first, static_cast<double>(k) / (opt.outputs - 1)));
  // The regularised law creeps at about gd_min H or less where the layer is
  // jammed: ten times that is the default boundary of a stop.
  const double stop_u = opt.stop_velocity > 0.0 ? opt.stop_velocity : 10.0 * c.gd_min * pr.depth;
  const double runaway_u =
      opt.runaway_velocity > 0.0 ? opt.runaway_velocity : 1e3 * std::sqrt(pr.g * pr.depth);
  YieldStressTransient out;
  out.outcome = "undecided";
  auto monitor = [&](double t, const double* s, const double*) {
    c.steady_shear_rates(s, gd);
    double u = 0.0, Q = 0.0, Tmax = 0.0;
    for (int i = 0; i < n; ++i)
    {
      u += gd[i] * c.dz[i];
      Q += c.rho * u * c.h[i];
      Tmax = std::max(Tmax, std::exp(s[i]));
    }
    out.t.push_back(t * ts);
    out.u_surface.push_back(u);
    out.T_max.push_back(Tmax);
    out.T_base.push_back(std::exp(s[0]));
    out.flow_rate.push_back(Q);
    if (!(u < runaway_u))
    {
      out.outcome = "accelerating";
      return false;
    }
    const std::size_t k = out.t.size() - 1;
    // Decided only once the state has evolved for a while (t > 1 % of t_end).
    if (k == 0 || t < 1e-2 * t_end)
      return true;
    // Rates per unit of ln t (the output times are logarithmic).
    const double dlnt = std::log(out.t[k] / out.t[k - 1]);
    const double rate_u = std::log(u / out.u_surface[k - 1]) / dlnt;
    const double rate_T = std::abs(std::log(Tmax / out.T_max[k - 1])) / dlnt;
    // Stopped: slower than the stop velocity and not speeding up.
    if (u < stop_u && rate_u < opt.steady_rate)
    {
      out.outcome = "stopped";
      return false;
    }
    if (std::abs(rate_u) < opt.steady_rate && rate_T < opt.steady_rate)
    {
      out.outcome = "steady";
      return false;
    }
    return true;
  };
  TimeIntegrationOptions ida = opt.ida;
  ida.diagonal_mass = true;
  BandedIDA integrator(n, 1, 1, residual, ida);
  try
  {
    integrator.integrate(0.0, y, times, monitor, &out.statistics);
  }
  catch (const core::SolverError& e)
  {
    // A runaway (T growing without bound) makes IDA fail on the residual's
    // range check before the velocity bound is met: report it as
    // acceleration when the history shows T growing; otherwise re-raise.
    const auto& T = out.T_max;
    const bool growing = T.size() >= 3 && T.back() > 10.0 * T.front() && T.back() > T[T.size() - 2];
    if (!growing)
    {
      core::SolverError::Iterate last{
          {"z_centres", c.grid.centres}, {"T", {}}, {"t", {out.t.empty() ? 0.0 : out.t.back()}}};
      for (double v : y)
        last[1].second.push_back(std::exp(v));
      throw core::SolverError(e.what(), std::move(last));
    }
    out.outcome = "accelerating";
  }
  c.steady_shear_rates(y.data(), gd);
  double u = 0.0;
  for (int i = 0; i < n; ++i)
  {
    u += gd[i] * c.dz[i];
    out.final_state.u.push_back(u);
    out.final_state.T.push_back(std::exp(y[i]));
  }
  return out;
}

} // namespace granular::fv
