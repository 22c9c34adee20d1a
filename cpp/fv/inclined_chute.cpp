#include "fv/inclined_chute.h"

#include "core/error.h"
#include "core/roots.h"
#include "fv/grid1d.h"
#include "fv/quadrature.h"
#include "fv/validation.h"

#include <algorithm>
#include <cmath>

namespace granular::fv
{
using core::fmt;
using core::require;
using Problem = InclinedChuteProblem;

InclinedChuteSolution solve_inclined_chute(const Problem& pr)
{
  require(std::isfinite(pr.depth) && pr.depth > 0.0, "depth", pr.depth, "(0, inf) m");
  require(pr.angle > 0.0 && pr.angle < 0.5 * M_PI, "angle", pr.angle * 180.0 / M_PI, "(0, 90) degrees");
  require(std::isfinite(pr.z0) && pr.z0 >= 0.0, "z0", pr.z0, "[0, inf) m");
  if (!pr.law)
    throw core::InvalidArgument("inclined chute: a friction law is required");
  require_grains_and_grid(pr.d, pr.rho_p, pr.cells);
  require_solid_fraction(pr.phi);
  if (pr.base == Problem::Base::navier)
    require(std::isfinite(pr.slip_length) && pr.slip_length >= 0.0, "slip_length", pr.slip_length,
            "[0, inf) m");
  if (pr.base == Problem::Base::law && !pr.wall_law)
    throw core::InvalidArgument("inclined chute: base = law needs a wall law object");

  const double t = std::tan(pr.angle);
  if (t >= pr.law->mu_sup())
    throw core::SolverError("inclined chute: no steady uniform flow at tan(angle) = " + fmt(t) +
                            " >= the largest friction of mu(I), " + fmt(pr.law->mu_sup()) +
                            ": the flow accelerates");
  const double H = pr.depth;
  const bool compressible = pr.phi_max > 0.0;
  if (compressible)
  {
    require(pr.phi_max <= 1.0, "phi_max", pr.phi_max, "(0, 1]");
    require(pr.phi_min > 0.0 && pr.phi_min < pr.phi_max, "phi_min", pr.phi_min, "(0, phi_max)");
  }
  const double phi_s = compressible ? pr.phi_max : pr.phi; // of the plug and the z_0 layer
  const Grid1D grid = graded_grid(H, pr.cells, Cluster::both, pr.grading);
  // phi at the stress ratio of overburden W (the closure, or constant).
  auto phi_of_W = [&](double W) {
    if (!compressible)
      return pr.phi;
    const double denom = W + phi_s * pr.z0;
    const double ratio = denom > 0.0 ? t * W / denom : t;
    const double I = pr.law->inertial_number(ratio);
    if (I > 1.0)
      throw core::SolverError("inclined chute (phi closure): I = " + fmt(I) +
                              " > 1, looser than phi_min: the closure does not hold");
    return pr.phi_max - (pr.phi_max - pr.phi_min) * I;
  };
  // The overburden W at the faces, by RK4 downwards (8 steps per cell).
  std::vector<double> Wf(grid.faces.size(), 0.0);
  const int n_faces = static_cast<int>(grid.faces.size());
  if (compressible)
    for (int j = n_faces - 2; j >= 0; --j)
    {
      double W = Wf[j + 1];
      const double h = (grid.faces[j + 1] - grid.faces[j]) / 8.0;
      for (int k = 0; k < 8; ++k)
      {
        // dW/d(depth) = phi(W), depth increasing downwards
        const double k1 = phi_of_W(W), k2 = phi_of_W(W + 0.5 * h * k1), k3 = phi_of_W(W + 0.5 * h * k2),
                     k4 = phi_of_W(W + h * k3);
        W += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0;
      }
      Wf[j] = W;
    }
  auto overburden = [&](double z) {
    if (!compressible)
      return pr.phi * (H - z);
    // Cubic Hermite in the cell holding z, with W' = -phi at its faces.
    const auto it = std::upper_bound(grid.faces.begin(), grid.faces.end(), z);
    const int j = std::clamp(static_cast<int>(it - grid.faces.begin()) - 1, 0, n_faces - 2);
    const double a = grid.faces[j], b = grid.faces[j + 1], h = b - a, x = (z - a) / h;
    const double Wa = Wf[j], Wb = Wf[j + 1], da = -phi_of_W(Wa) * h, db = -phi_of_W(Wb) * h;
    const double x2 = x * x, x3 = x2 * x;
    return (2 * x3 - 3 * x2 + 1) * Wa + (x3 - 2 * x2 + x) * da + (-2 * x3 + 3 * x2) * Wb + (x3 - x2) * db;
  };
  auto tau = [&](double z) { return pr.rho_p * pr.g * std::sin(pr.angle) * overburden(z); };
  auto pres = [&](double z) {
    return pr.rho_p * pr.g * std::cos(pr.angle) * (overburden(z) + phi_s * pr.z0);
  };
  auto shear_rate = [&](double z) {
    const double p = pres(z);
    if (p <= 0.0)
      return 0.0;
    return pr.law->inertial_number(tau(z) / p) * std::sqrt(p / pr.rho_p) / pr.d;
  };
  // Surface plug where mu* < mu_s (only with z0 > 0).
  const double mu_s = pr.law->mu_static();
  double plug = H;
  if (pr.z0 > 0.0)
    plug = t > mu_s ? std::max(0.0, H - mu_s * pr.z0 / (t - mu_s)) : 0.0;
  else if (t <= mu_s)
    plug = 0.0;

  InclinedChuteSolution s;
  s.static_bed = plug <= 0.0;
  const std::vector<double> brk{plug};
  // Base velocity.
  double u_b = 0.0;
  if (!s.static_bed)
  {
    if (pr.base == Problem::Base::navier)
      u_b = pr.slip_length * shear_rate(0.0);
    else if (pr.base == Problem::Base::law)
    {
      const double target = tau(0.0) / pres(0.0);
      const double scale = std::sqrt(pres(0.0) / pr.rho_p);
      const double I_b = shear_rate(0.0) * pr.d / scale;
      auto excess = [&](double v) { return pr.wall_law->friction(v, I_b).value - target; };
      if (excess(0.0) < 0.0)
      {
        double hi = 1e-6;
        while (excess(hi) < 0.0)
        {
          hi *= 4.0;
          if (hi > 1e12)
            throw core::SolverError("inclined chute: the base wall law cannot hold tau/p = " + fmt(target) +
                                    ": the layer slides away");
        }
        u_b = core::brent(excess, 0.0, hi, "inclined chute: base slip velocity").x * scale;
      }
    }
  }
  const int n = grid.cells();
  s.z = grid.faces;
  s.u.assign(n + 1, u_b);
  // int phi u dz = u_b W(0) + int W gd dz (by parts, dW/dz = -phi).
  double q = 0.0;
  for (int i = 0; i < n; ++i)
  {
    const double a = grid.faces[i], b = grid.faces[i + 1];
    double piece = 0.0;
    if (!s.static_bed && a < plug)
    {
      piece = gauss5_split(shear_rate, a, b, brk);
      q += gauss5_split([&](double z) { return overburden(z) * shear_rate(z); }, a, b, brk);
    }
    s.u[i + 1] = s.u[i] + piece;
  }
  for (double z : s.z)
  {
    s.tau.push_back(tau(z));
    s.p.push_back(pres(z));
    s.mu_star.push_back(s.p.back() > 0.0 ? tau(z) / s.p.back() : 0.0);
    s.shear_rate.push_back(s.static_bed ? 0.0 : shear_rate(z));
    const double scale = std::sqrt(std::max(s.p.back(), 0.0) / pr.rho_p);
    s.I.push_back(scale > 0.0 ? s.shear_rate.back() * pr.d / scale : 0.0);
    s.phi.push_back(phi_of_W(overburden(z)));
  }
  s.u_base = u_b;
  s.u_surface = s.u.back();
  s.flow_rate = pr.rho_p * (u_b * overburden(0.0) + q);
  s.plug_edge = plug;
  return s;
}

} // namespace granular::fv
