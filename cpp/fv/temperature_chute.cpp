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
  std::vector<double> area;  ///< face areas per unit depth (1 slot, r pipe)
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
  double source(double y, double theta) const
  {
    return model.energy_source(tau(y) / model.viscosity(theta).value, pr.pressure, theta).value;
  }

  // Residual of the theta balance per cell (unknowns s = ln theta), with
  // the optional pseudo-time term (3/2) rho V (theta - theta_old) / dt.
  int residual(const double* s, double* f, const double* s_old = nullptr, double dt = 0.0) const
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
      double r = flux_out - flux_in + source(grid.centres[i], theta(i)) * volume[i];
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
  require(std::isfinite(pr.half_width) && pr.half_width > 0.0, "half_width", pr.half_width,
          "(0, inf) m");
  if (!pr.model)
    throw core::InvalidArgument("temperature chute: a granular-temperature model is required");
  require(std::isfinite(pr.pressure) && pr.pressure > 0.0, "pressure", pr.pressure, "(0, inf) Pa");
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
                      : (pr.wall_temperature == Problem::WallTemperature::fixed
                             ? pr.theta_wall
                             : 0.1 * target.theta_star());
  std::vector<double> s(n, std::log(theta0));

  TemperatureChuteSolution out;
  const Discretisation disc0(pr, target);
  const double diffusion_time = 1.5 * disc0.rho * pr.half_width * pr.half_width / disc0.k;
  const SteadySolveStatistics st = solve_steady(
      n, 1, 1,
      [&](const double* x, double* f, const double* x_old, double dt) {
        return disc0.residual(x, f, x_old, dt);
      },
      s, pr.newton, diffusion_time, "temperature chute");
  out.newton_iterations = st.newton_iterations;
  out.residual_evaluations = st.residual_evaluations;
  out.continuation_steps = st.continuation_steps;

  // Post-processing on the converged state.
  const Discretisation& disc = disc0;
  const Grid1D& grid = disc.grid;
  out.y_centres = grid.centres;
  for (double v : s)
    out.theta.push_back(std::exp(v));
  // theta at the faces: linear between centres, symmetric at the centre,
  // the wall value (fixed) or constant extrapolation (insulated) at the wall.
  const double theta_w = pr.wall_temperature == Problem::WallTemperature::fixed ? pr.theta_wall
                                                                                : out.theta.back();
  auto theta_at = [&](double y) {
    if (y <= grid.centres.front())
      return out.theta.front();
    if (y >= grid.centres.back())
    {
      const double t = (y - grid.centres.back()) / (grid.faces.back() - grid.centres.back());
      return out.theta.back() + t * (theta_w - out.theta.back());
    }
    const auto it = std::upper_bound(grid.centres.begin(), grid.centres.end(), y);
    const std::size_t i = static_cast<std::size_t>(it - grid.centres.begin());
    const double t = (y - grid.centres[i - 1]) / (grid.centres[i] - grid.centres[i - 1]);
    return out.theta[i - 1] + t * (out.theta[i] - out.theta[i - 1]);
  };
  auto gd = [&](double y) { return disc.tau(y) / target.viscosity(theta_at(y)).value; };
  out.y = grid.faces;
  for (double y : out.y)
  {
    out.tau.push_back(disc.tau(y));
    out.theta_faces.push_back(theta_at(y));
    out.viscosity.push_back(target.viscosity(theta_at(y)).value);
    out.shear_rate.push_back(gd(y));
  }
  out.u_wall = pr.slip_length * out.shear_rate.back();
  out.u.assign(n + 1, out.u_wall);
  double flux_integral = 0.0;
  for (int i = n - 1; i >= 0; --i)
    out.u[i] = out.u[i + 1] + gauss5(gd, grid.faces[i], grid.faces[i + 1]);
  for (int i = 0; i < n; ++i)
  {
    auto weight = [&](double y) { return pr.geometry == Problem::Geometry::slot ? 1.0 : y; };
    // u at a point inside the cell, from the face value and the local gd.
    const double a = grid.faces[i], b = grid.faces[i + 1];
    flux_integral += gauss5([&](double y) {
      return weight(y) * (out.u[i + 1] + gauss5(gd, y, b));
    }, a, b);
  }
  out.flow_rate = (pr.geometry == Problem::Geometry::slot ? 2.0 : 2.0 * M_PI) * disc.rho * flux_integral;
  // Energy balance: heat entering through the wall plus the source.
  const double wall_area = disc.area.back();
  out.wall_heat_flux = pr.wall_temperature == Problem::WallTemperature::fixed
                           ? disc.k * wall_area * (pr.theta_wall - out.theta.back())
                                 / (grid.faces.back() - grid.centres.back())
                           : 0.0;
  double q_abs = 0.0;
  for (int i = 0; i < n; ++i)
  {
    auto w = [&](double y) { return pr.geometry == Problem::Geometry::slot ? 1.0 : y; };
    out.source_integral += gauss5([&](double y) { return w(y) * disc.source(y, theta_at(y)); },
                                  grid.faces[i], grid.faces[i + 1]);
    q_abs += gauss5([&](double y) { return w(y) * std::abs(disc.source(y, theta_at(y))); },
                    grid.faces[i], grid.faces[i + 1]);
  }
  out.energy_residual = q_abs > 0.0 ? (out.wall_heat_flux + out.source_integral) / q_abs : 0.0;
  return out;
}

} // namespace granular::fv
