#include "fv/temperature_shear_cell.h"

#include "core/error.h"
#include "fv/grid1d.h"
#include "fv/pseudo_transient.h"

#include <algorithm>
#include <cmath>

namespace granular::fv
{
using core::require;
using Problem = TemperatureShearCellProblem;
using Boundary = TemperatureShearCellProblem::Boundary;

namespace
{

// Unknowns, interleaved for a narrow band: sigma_zx at face j is 3j, u and
// ln theta of cell i are 3i + 1 and 3i + 2 (3n + 1 in all). Rows: 3j the
// kinematics of face j, 3i + 1 the stress balance of cell i, 3i + 2 its
// theta balance.
struct Layer
{
  const Problem& pr;
  const rheology::EyringTemperatureModel& m;
  Grid1D grid;
  int n;
  double rho, k, stress_scale, flux_scale;
  std::vector<double> h, dz, szz_c;

  Layer(const Problem& p)
      : pr(p), m(*p.model), grid(graded_grid(p.height, p.cells, Cluster::both, p.grading)), n(p.cells)
  {
    rho = m.rho();
    k = m.conductivity().value;
    stress_scale = p.pressure + rho * p.g * p.height;
    flux_scale = k * m.theta_star() / p.height;
    h = cell_widths(grid);
    dz = face_distances(grid);
    for (int i = 0; i < n; ++i)
      szz_c.push_back(normal_stress(grid.centres[i]));
  }

  double normal_stress(double z) const { return pr.pressure + rho * pr.g * (pr.height - z); }

  double theta_face(int j, const double* x) const
  {
    if (j == 0)
      return pr.bottom == Boundary::fixed ? pr.theta_bottom : std::exp(x[2]);
    if (j == n)
      return pr.top == Boundary::fixed ? pr.theta_top : std::exp(x[3 * n - 1]);
    return std::exp(0.5 * (x[3 * j - 1] + x[3 * j + 2]));
  }

  double shear_rate(int j, const double* x) const { return x[3 * j] / m.viscosity(theta_face(j, x)).value; }

  // k dtheta/dz across face j (0 at an insulated wall).
  double gradient_flux(int j, const double* x) const
  {
    double lo, hi;
    if (j == 0)
    {
      if (pr.bottom == Boundary::insulated)
        return 0.0;
      lo = pr.theta_bottom;
      hi = std::exp(x[2]);
    }
    else if (j == n)
    {
      if (pr.top == Boundary::insulated)
        return 0.0;
      lo = std::exp(x[3 * n - 1]);
      hi = pr.theta_top;
    }
    else
    {
      lo = std::exp(x[3 * j - 1]);
      hi = std::exp(x[3 * j + 2]);
    }
    return k * (hi - lo) / dz[j];
  }

  // Sidewall shear stress mu_w(v, I) K sigma_zz of cell i, odd in u.
  double sidewall_shear(int i, double u, double gd) const
  {
    if (!pr.sidewall)
      return 0.0;
    const double wall_normal = pr.lateral_ratio * szz_c[i];
    const double v = std::abs(u) / std::sqrt(wall_normal / pr.rho_p);
    const double I = std::abs(gd) * pr.d / std::sqrt(szz_c[i] / pr.rho_p);
    const double mu_w = pr.sidewall->friction(v, I).value;
    return (u < 0.0 ? -mu_w : mu_w) * wall_normal;
  }

  double source(int i, const double* x, double gd_lo, double gd_hi) const
  {
    const double work = 0.5 * (x[3 * i] * gd_lo + x[3 * i + 3] * gd_hi);
    return work - m.mu() * szz_c[i] * 0.5 * (std::abs(gd_lo) + std::abs(gd_hi));
  }

  int residual(const double* x, double* f, const double* x_old, double dt) const
  {
    for (int i = 0; i < n; ++i)
      if (!(x[3 * i + 2] > -60.0 && x[3 * i + 2] < 60.0))
        return 1;
    std::vector<double> gd(n + 1);
    for (int j = 0; j <= n; ++j)
      gd[j] = shear_rate(j, x);
    const double V = pr.velocity;
    for (int j = 0; j <= n; ++j)
    {
      const double below = j == 0 ? V : x[3 * j - 2];
      const double above = j == n ? 0.0 : x[3 * j + 1];
      f[3 * j] = (above - below + gd[j] * dz[j]) / V;
    }
    for (int i = 0; i < n; ++i)
    {
      const double gd_c = 0.5 * (gd[i] + gd[i + 1]);
      f[3 * i + 1] =
          (x[3 * i + 3] - x[3 * i] + (2.0 / pr.gap) * sidewall_shear(i, x[3 * i + 1], gd_c) * h[i]) /
          stress_scale;
      double r = gradient_flux(i + 1, x) - gradient_flux(i, x) + source(i, x, gd[i], gd[i + 1]) * h[i];
      if (x_old)
        r -= 1.5 * rho * h[i] * (std::exp(x[3 * i + 2]) - std::exp(x_old[3 * i + 2])) / dt;
      f[3 * i + 2] = r / flux_scale;
    }
    return 0;
  }
};

void validate(const Problem& pr)
{
  auto positive = [](double v, const char* name, const char* range) {
    require(std::isfinite(v) && v > 0.0, name, v, range);
  };
  positive(pr.height, "height", "(0, inf) m");
  positive(pr.gap, "gap", "(0, inf) m");
  positive(pr.velocity, "velocity", "(0, inf) m/s");
  positive(pr.pressure, "pressure", "(0, inf) Pa");
  positive(pr.lateral_ratio, "lateral_ratio", "(0, inf)");
  positive(pr.d, "d", "(0, inf) m");
  positive(pr.rho_p, "rho_p", "(0, inf) kg/m^3");
  positive(pr.g, "g", "(0, inf) m/s^2");
  if (!pr.model)
    throw core::InvalidArgument("temperature shear cell: a granular-temperature model is required");
  require(pr.cells >= 4, "cells", pr.cells, "[4, inf)");
  if (pr.bottom == Boundary::fixed)
    positive(pr.theta_bottom, "theta_bottom", "(0, inf) m^2/s^2");
  if (pr.top == Boundary::fixed)
    positive(pr.theta_top, "theta_top", "(0, inf) m^2/s^2");
  if (pr.bottom == Boundary::insulated && pr.top == Boundary::insulated)
    throw core::InvalidArgument("temperature shear cell: insulated bottom and top leave the level of "
                                "theta free (int Q dz = 0 fixes no pressure here): fix theta on a wall");
}

// Initial state by grid sequencing: the solution on half the cells (itself
// so seeded), interpolated (ln theta linearly); at or below 32 cells, or if
// the coarse solve fails, a uniform theta at the fixed wall value, a linear
// velocity and the uniform shear stress that carries it at that viscosity.
// From a uniform guess fine grids need long pseudo-transient marches (the
// moving-wall band is a grain thick); from the coarse state Newton converges
// directly.
std::vector<double> initial_guess(const Problem& pr, const Layer& L)
{
  const int n = L.n;
  std::vector<double> x(3 * n + 1);
  if (n > 32)
  {
    Problem coarse = pr;
    coarse.cells = n / 2;
    try
    {
      const TemperatureShearCellSolution c = solve_temperature_shear_cell(coarse);
      std::vector<double> log_theta;
      for (double t : c.theta_centres)
        log_theta.push_back(std::log(t));
      for (int j = 0; j <= n; ++j)
        x[3 * j] = interpolate(L.grid.faces[j], c.z, c.sigma_zx);
      for (int i = 0; i < n; ++i)
      {
        x[3 * i + 1] = interpolate(L.grid.centres[i], c.z_centres, c.u_centres);
        x[3 * i + 2] = interpolate(L.grid.centres[i], c.z_centres, log_theta);
      }
      return x;
    }
    catch (const core::SolverError&)
    {}
  }
  const double theta0 = pr.bottom == Boundary::fixed ? pr.theta_bottom : pr.theta_top;
  const double tau0 = L.m.viscosity(theta0).value * pr.velocity / pr.height;
  for (int j = 0; j <= n; ++j)
    x[3 * j] = tau0;
  for (int i = 0; i < n; ++i)
  {
    x[3 * i + 1] = pr.velocity * (1.0 - L.grid.centres[i] / pr.height);
    x[3 * i + 2] = std::log(theta0);
  }
  return x;
}

} // namespace

TemperatureShearCellSolution solve_temperature_shear_cell(const Problem& pr)
{
  validate(pr);
  const Layer L(pr);
  const int n = L.n, N = 3 * n + 1;
  std::vector<double> x = initial_guess(pr, L);
  const double diffusion_time = 1.5 * L.rho * pr.height * pr.height / L.k;
  SteadySolveStatistics st;
  try
  {
    st = solve_steady(
        N, 4, 4,
        [&](const double* a, double* f, const double* old, double dt) { return L.residual(a, f, old, dt); },
        x, pr.newton, diffusion_time, "temperature shear cell");
  }
  catch (const core::SolverError& e)
  {
    core::SolverError::Iterate last{
        {"z", L.grid.faces}, {"sigma_zx", {}}, {"z_centres", L.grid.centres}, {"u", {}}, {"theta", {}}};
    for (int j = 0; j <= n; ++j)
      last[1].second.push_back(x[3 * j]);
    for (int i = 0; i < n; ++i)
    {
      last[3].second.push_back(x[3 * i + 1]);
      last[4].second.push_back(std::exp(x[3 * i + 2]));
    }
    throw core::SolverError(e.what(), std::move(last));
  }

  TemperatureShearCellSolution out;
  out.newton_iterations = st.newton_iterations;
  out.residual_evaluations = st.residual_evaluations;
  out.continuation_steps = st.continuation_steps;
  out.z = L.grid.faces;
  out.z_centres = L.grid.centres;
  std::vector<double> gd(n + 1);
  for (int j = 0; j <= n; ++j)
  {
    gd[j] = L.shear_rate(j, x.data());
    out.sigma_zx.push_back(x[3 * j]);
    out.sigma_zz.push_back(L.normal_stress(L.grid.faces[j]));
    out.theta.push_back(L.theta_face(j, x.data()));
    out.shear_rate.push_back(gd[j]);
  }
  for (int i = 0; i < n; ++i)
  {
    out.u_centres.push_back(x[3 * i + 1]);
    out.theta_centres.push_back(std::exp(x[3 * i + 2]));
  }
  out.u.push_back(pr.velocity);
  for (int j = 1; j < n; ++j)
    out.u.push_back(0.5 * (x[3 * j - 2] + x[3 * j + 1]));
  out.u.push_back(0.0);
  for (int j = 0; j <= n; ++j)
  {
    const int i = std::min(j, n - 1);
    out.sidewall_shear.push_back(L.sidewall_shear(i, out.u[j], gd[j]));
  }
  out.bottom_shear_stress = x[0];
  out.top_shear_stress = x[3 * n];
  out.bottom_heat_flux = -L.gradient_flux(0, x.data());
  out.top_heat_flux = L.gradient_flux(n, x.data());
  double q_abs = 0.0;
  for (int i = 0; i < n; ++i)
  {
    const double q = L.source(i, x.data(), gd[i], gd[i + 1]) * L.h[i];
    out.source_integral += q;
    q_abs += std::abs(q);
  }
  out.energy_residual =
      q_abs > 0.0 ? (out.bottom_heat_flux + out.top_heat_flux + out.source_integral) / q_abs : 0.0;
  return out;
}

} // namespace granular::fv
