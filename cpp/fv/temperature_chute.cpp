#include "fv/temperature_chute.h"

#include "core/error.h"
#include "fv/grid1d.h"
#include "fv/pseudo_transient.h"
#include "fv/quadrature.h"

#include <algorithm>
#include <cmath>

namespace granular::fv
{
using core::fmt;
using core::require;
using Problem = TemperatureChuteProblem;

namespace
{

struct Discretisation
{
  const Problem& pr;
  const rheology::EyringTemperatureModel& model;
  Grid1D grid;
  std::vector<double> area;   ///< face areas per unit depth (1 slot, r pipe)
  std::vector<double> volume; ///< cell volumes (dy or r dr)
  double rho, c, k, scale;

  Discretisation(const Problem& p, const rheology::EyringTemperatureModel& m)
      : pr(p), model(m), grid(graded_grid(p.half_width, p.cells, Cluster::end, p.grading))
  {
    rho = m.rho();
    c = p.geometry == Problem::Geometry::slot ? 1.0 : 0.5;
    k = m.conductivity().value;
    const int n = grid.cells();
    for (int j = 0; j <= n; ++j)
      area.push_back(p.geometry == Problem::Geometry::slot ? 1.0 : grid.faces[j]);
    for (int i = 0; i < n; ++i)
    {
      const double a = grid.faces[i], b = grid.faces[i + 1];
      volume.push_back(p.geometry == Problem::Geometry::slot ? b - a : 0.5 * (b * b - a * a));
    }
    // Residuals are scaled by the diffusive flux scale k theta_star / b.
    scale = k * m.theta_star() / p.half_width;
  }

  double tau(double y) const { return rho * pr.g * c * y; }
  double source(double y, double theta, double p) const
  {
    return model.energy_source(tau(y) / model.viscosity(theta).value, p, theta).value;
  }

  // theta at y: linear between centres, constant towards the centre line,
  // to the wall value (fixed) or constant (insulated) at the wall.
  double theta_at(const double* theta, double y) const
  {
    const int n = grid.cells();
    const double theta_w =
        pr.wall_temperature == Problem::WallTemperature::fixed ? pr.theta_wall : theta[n - 1];
    if (y <= grid.centres.front())
      return theta[0];
    if (y >= grid.centres.back())
    {
      const double t = (y - grid.centres.back()) / (grid.faces.back() - grid.centres.back());
      return theta[n - 1] + t * (theta_w - theta[n - 1]);
    }
    const auto it = std::upper_bound(grid.centres.begin(), grid.centres.end(), y);
    const std::size_t i = static_cast<std::size_t>(it - grid.centres.begin());
    const double t = (y - grid.centres[i - 1]) / (grid.centres[i] - grid.centres[i - 1]);
    return theta[i - 1] + t * (theta[i] - theta[i - 1]);
  }

  double shear_rate(const double* theta, double y) const
  {
    return tau(y) / model.viscosity(theta_at(theta, y)).value;
  }

  // Velocity at the faces (from the wall, u_wall = slip_length gd_wall)
  // and the flow rate, by 5-point Gauss-Legendre on the interpolated theta.
  double flow_rate(const double* theta, std::vector<double>* u_faces = nullptr) const
  {
    const int n = grid.cells();
    auto gd = [&](double y) { return shear_rate(theta, y); };
    std::vector<double> u(n + 1, pr.slip_length * gd(grid.faces[n]));
    for (int i = n - 1; i >= 0; --i)
      u[i] = u[i + 1] + gauss5(gd, grid.faces[i], grid.faces[i + 1]);
    const bool slot = pr.geometry == Problem::Geometry::slot;
    double flux = 0.0;
    for (int i = 0; i < n; ++i)
    {
      const double a = grid.faces[i], b = grid.faces[i + 1];
      flux += gauss5([&](double y) { return (slot ? 1.0 : y) * (u[i + 1] + gauss5(gd, y, b)); }, a, b);
    }
    if (u_faces)
      *u_faces = std::move(u);
    return (slot ? 2.0 : 2.0 * M_PI) * rho * flux;
  }

  // Residual of the theta balance per cell (unknowns s = ln theta) at
  // pressure p, with the optional pseudo-time term
  // (3/2) rho V (theta - theta_old) / dt.
  int residual(const double* s, double* f, double p, const double* s_old = nullptr, double dt = 0.0) const
  {
    const int n = grid.cells();
    for (int i = 0; i < n; ++i)
      if (!(s[i] > -60.0 && s[i] < 60.0))
        return 1; // theta out of any physical range: shorten the step
    auto theta = [&](int i) { return std::exp(s[i]); };
    for (int i = 0; i < n; ++i)
    {
      double flux_in = 0.0, flux_out = 0.0; // through faces i and i + 1
      if (i > 0)
        flux_in = k * area[i] * (theta(i) - theta(i - 1)) / (grid.centres[i] - grid.centres[i - 1]);
      if (i + 1 < n)
        flux_out = k * area[i + 1] * (theta(i + 1) - theta(i)) / (grid.centres[i + 1] - grid.centres[i]);
      else if (pr.wall_temperature == Problem::WallTemperature::fixed)
        flux_out = k * area[n] * (pr.theta_wall - theta(i)) / (grid.faces[n] - grid.centres[i]);
      double r = flux_out - flux_in + source(grid.centres[i], theta(i), p) * volume[i];
      if (s_old)
        r -= 1.5 * rho * volume[i] * (theta(i) - std::exp(s_old[i])) / dt;
      f[i] = r / scale;
    }
    return 0;
  }
};

} // namespace

TemperatureChuteSolution solve_temperature_chute(const Problem& pr)
{
  require(std::isfinite(pr.half_width) && pr.half_width > 0.0, "half_width", pr.half_width, "(0, inf) m");
  if (!pr.model)
    throw core::InvalidArgument("temperature chute: a granular-temperature model is required");
  if (pr.constraint == Problem::Constraint::pressure)
    require(std::isfinite(pr.pressure) && pr.pressure > 0.0, "pressure", pr.pressure, "(0, inf) Pa");
  else
    require(std::isfinite(pr.pressure) && pr.pressure >= 0.0, "pressure", pr.pressure,
            "[0, inf) Pa (the initial guess; 0: from alpha = 0.8)");
  if (pr.constraint == Problem::Constraint::flow_rate)
    require(std::isfinite(pr.flow_rate) && pr.flow_rate > 0.0, "flow_rate", pr.flow_rate, "(0, inf)");
  if (pr.constraint == Problem::Constraint::edge_temperature)
    require(std::isfinite(pr.edge_temperature) && pr.edge_temperature > 0.0, "edge_temperature",
            pr.edge_temperature, "(0, inf) m^2/s^2");
  require(std::isfinite(pr.g) && pr.g > 0.0, "g", pr.g, "(0, inf) m/s^2");
  require(pr.cells >= 4, "cells", pr.cells, "[4, inf)");
  require(std::isfinite(pr.slip_length) && pr.slip_length >= 0.0, "slip_length", pr.slip_length,
          "[0, inf) m");
  if (pr.wall_temperature == Problem::WallTemperature::fixed)
    require(std::isfinite(pr.theta_wall) && pr.theta_wall > 0.0, "theta_wall", pr.theta_wall,
            "(0, inf) m^2/s^2");
  const auto& target = *pr.model;
  const int n = pr.cells;
  double theta0 = pr.theta_initial > 0.0
                      ? pr.theta_initial
                      : (pr.wall_temperature == Problem::WallTemperature::fixed ? pr.theta_wall
                                                                                : 0.1 * target.theta_star());
  std::vector<double> s(n, std::log(theta0));
  if (!pr.theta_guess.empty())
  {
    if (static_cast<int>(pr.theta_guess.size()) != n)
      throw core::InvalidArgument("theta_guess has " + std::to_string(pr.theta_guess.size()) +
                                  " values, the grid " + std::to_string(n) + " cells");
    for (int i = 0; i < n; ++i)
    {
      require(std::isfinite(pr.theta_guess[i]) && pr.theta_guess[i] > 0.0, "theta_guess", pr.theta_guess[i],
              "(0, inf) m^2/s^2");
      s[i] = std::log(pr.theta_guess[i]);
    }
  }

  TemperatureChuteSolution out;
  const Discretisation disc(pr, target);
  const double diffusion_time = 1.5 * disc.rho * pr.half_width * pr.half_width / disc.k;
  // With the pressure unknown (an imposed flow rate or wall-cell temperature)
  // the last unknown is ln(p / p_scale) and the last residual the
  // constraint; the system is then bordered (dense).
  const bool pressure_unknown = pr.constraint != Problem::Constraint::pressure;
  const double p_scale = disc.rho * pr.g * disc.c * pr.half_width; // the wall shear stress
  double p = pr.pressure;
  if (pressure_unknown)
  {
    s.push_back(std::log((pr.pressure > 0.0 ? pr.pressure : 0.8 * p_scale / target.mu()) / p_scale));
  }
  std::vector<double> theta_work(n);
  auto residual = [&](const double* x, double* f, const double* x_old, double dt) {
    const double pp = pressure_unknown ? p_scale * std::exp(x[n]) : p;
    if (!(std::isfinite(pp) && pp > 0.0))
      return 1;
    const int r = disc.residual(x, f, pp, x_old, dt);
    if (r != 0 || !pressure_unknown)
      return r;
    if (pr.constraint == Problem::Constraint::flow_rate)
    {
      for (int i = 0; i < n; ++i)
        theta_work[i] = std::exp(x[i]);
      f[n] = disc.flow_rate(theta_work.data()) / pr.flow_rate - 1.0;
    }
    else
      f[n] = x[n - 1] - std::log(pr.edge_temperature);
    return 0;
  };
  const int m = pressure_unknown ? n + 1 : n;
  const int band = pressure_unknown ? n : 1;
  SteadySolveStatistics st;
  try
  {
    st = solve_steady(m, band, band, residual, s, pr.newton, diffusion_time, "temperature chute");
  }
  catch (const core::SolverError& e)
  {
    core::SolverError::Iterate last{{"y_centres", disc.grid.centres}, {"theta", {}}};
    for (int i = 0; i < n; ++i)
      last[1].second.push_back(std::exp(s[i]));
    if (pressure_unknown)
      last.push_back({"pressure", {p_scale * std::exp(s[n])}});
    throw core::SolverError(e.what(), std::move(last));
  }
  out.newton_iterations = st.newton_iterations;
  out.residual_evaluations = st.residual_evaluations;
  out.continuation_steps = st.continuation_steps;
  if (pressure_unknown)
  {
    p = p_scale * std::exp(s[n]);
    s.pop_back();
  }
  out.pressure = p;

  // Post-processing on the converged state.
  const Grid1D& grid = disc.grid;
  out.y_centres = grid.centres;
  for (double v : s)
    out.theta.push_back(std::exp(v));
  const double* th = out.theta.data();
  out.y = grid.faces;
  for (double y : out.y)
  {
    out.tau.push_back(disc.tau(y));
    out.theta_faces.push_back(disc.theta_at(th, y));
    out.viscosity.push_back(target.viscosity(disc.theta_at(th, y)).value);
    out.shear_rate.push_back(disc.shear_rate(th, y));
  }
  out.flow_rate = disc.flow_rate(th, &out.u);
  out.u_wall = out.u.back();
  // Energy balance: heat entering through the wall plus the source.
  const double wall_area = disc.area.back();
  out.wall_heat_flux = pr.wall_temperature == Problem::WallTemperature::fixed
                           ? disc.k * wall_area * (pr.theta_wall - out.theta.back()) /
                                 (grid.faces.back() - grid.centres.back())
                           : 0.0;
  double q_abs = 0.0;
  for (int i = 0; i < n; ++i)
  {
    auto w = [&](double y) { return pr.geometry == Problem::Geometry::slot ? 1.0 : y; };
    out.source_integral += gauss5([&](double y) { return w(y) * disc.source(y, disc.theta_at(th, y), p); },
                                  grid.faces[i], grid.faces[i + 1]);
    q_abs += gauss5([&](double y) { return w(y) * std::abs(disc.source(y, disc.theta_at(th, y), p)); },
                    grid.faces[i], grid.faces[i + 1]);
  }
  out.energy_residual = q_abs > 0.0 ? (out.wall_heat_flux + out.source_integral) / q_abs : 0.0;
  return out;
}

} // namespace granular::fv
