#include "fv/shear_cell.h"

#include "core/error.h"
#include "core/roots.h"
#include "fv/validation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace granular::fv
{
using core::fmt;
using core::require;
using Problem = ShearCellProblem;

namespace
{
// State integrated upwards from the bottom: (sigma_zx, u); sigma_zz is exact.
using State = std::array<double, 2>;

struct Integrator
{
  const Problem& pr;
  double rho;
  /// Compressible closure: sigma_zz and its slope at the faces z_k = k H/n
  /// (cubic Hermite between them); empty: the exact incompressible form.
  std::vector<double> szz, dszz;

  double sigma_zz(double z) const
  {
    if (szz.empty())
      return pr.pressure + rho * pr.g * (pr.height - z);
    const int n = static_cast<int>(szz.size()) - 1;
    const double h = pr.height / n;
    const int k = std::clamp(static_cast<int>(z / h), 0, n - 1);
    const double x = (z - k * h) / h, x2 = x * x, x3 = x2 * x;
    return (2 * x3 - 3 * x2 + 1) * szz[k] + (x3 - 2 * x2 + x) * h * dszz[k] +
           (-2 * x3 + 3 * x2) * szz[k + 1] + (x3 - x2) * h * dszz[k + 1];
  }
  double shear_rate(double z, const State& s) const
  {
    const double szz = sigma_zz(z);
    return pr.law->inertial_number(std::max(s[0], 0.0) / szz) * std::sqrt(szz / pr.rho_p) / pr.d;
  }
  // Sidewall shear stress opposing the motion. While shooting past the
  // solution u may turn negative; the friction is then continued with |u|
  // and the same sign, so that the velocity left varies smoothly through
  // zero (only the converged, non-negative path is physical).
  double sidewall_shear(double z, const State& s) const
  {
    if (!pr.sidewall || s[1] == 0.0)
      return 0.0;
    const double sn = pr.lateral_ratio * sigma_zz(z);
    const double v = std::abs(s[1]) / std::sqrt(sn / pr.rho_p);
    return pr.sidewall->friction(v, 0.0).value * sn;
  }
  State rate(double z, const State& s) const
  {
    return {-2.0 / pr.gap * sidewall_shear(z, s), -shear_rate(z, s)};
  }

  struct Path
  {
    std::vector<State> states; ///< at the faces z_k = k h
    double z_stop;             ///< unused while shooting
    double u_stop;             ///< u(H): zero at the solution (rough top)
  };

  Path integrate(double S) const
  {
    const int n = pr.cells;
    const double h = pr.height / n;
    Path p{{}, pr.height, 0.0};
    State s{S, pr.velocity};
    p.states.push_back(s);
    auto axpy = [](const State& a, double t, const State& b) {
      return State{a[0] + t * b[0], a[1] + t * b[1]};
    };
    // One RK4 step, and the cell done with m of them.
    auto rk4 = [&](double z, const State& a, double dz) {
      const State k1 = rate(z, a), k2 = rate(z + 0.5 * dz, axpy(a, 0.5 * dz, k1)),
                  k3 = rate(z + 0.5 * dz, axpy(a, 0.5 * dz, k2)), k4 = rate(z + dz, axpy(a, dz, k3));
      State b = a;
      for (int c = 0; c < 2; ++c)
        b[c] += dz * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c]) / 6.0;
      return b;
    };
    auto cell = [&](double z, const State& a, int m) {
      State b = a;
      for (int j = 0; j < m; ++j)
        b = rk4(z + j * h / m, b, h / m);
      return b;
    };
    for (int k = 0; k < n; ++k)
    {
      const double z = k * h;
      // Step doubling: near the bottom of a thin band the shear rate is
      // close to singular (ratio near the limit of mu(I)); refine the cell
      // until two resolutions agree.
      int m = 1;
      State next = cell(z, s, 1);
      for (; m < 1 << 12; m *= 2)
      {
        const State finer = cell(z, s, 2 * m);
        const bool agree =
            std::abs(finer[1] - next[1]) <= 1e-10 * (std::abs(pr.velocity) + std::abs(finer[1])) &&
            std::abs(finer[0] - next[0]) <= 1e-10 * std::abs(finer[0]);
        next = finer;
        if (agree)
          break;
      }
      s = next;
      p.states.push_back(s);
    }
    p.u_stop = s[1];
    return p;
  }
};
ShearCellSolution shoot(const Problem& pr, const Integrator& it);
} // namespace

ShearCellSolution solve_shear_cell(const Problem& pr)
{
  require(std::isfinite(pr.height) && pr.height > 0.0, "height", pr.height, "(0, inf) m");
  require(std::isfinite(pr.gap) && pr.gap > 0.0, "gap", pr.gap, "(0, inf) m");
  require(std::isfinite(pr.velocity) && pr.velocity > 0.0, "velocity", pr.velocity, "(0, inf) m/s");
  require(std::isfinite(pr.pressure) && pr.pressure > 0.0, "pressure", pr.pressure, "(0, inf) Pa");
  require(std::isfinite(pr.lateral_ratio) && pr.lateral_ratio > 0.0, "lateral_ratio", pr.lateral_ratio,
          "(0, inf)");
  if (!pr.law)
    throw core::InvalidArgument("shear cell: a friction law is required");
  require_grains_and_grid(pr.d, pr.rho_p, pr.cells);
  require_solid_fraction(pr.phi);

  const bool compressible = pr.phi_max > 0.0;
  if (compressible)
  {
    require(pr.phi_max <= 1.0, "phi_max", pr.phi_max, "(0, 1]");
    require(pr.phi_min > 0.0 && pr.phi_min < pr.phi_max, "phi_min", pr.phi_min, "(0, phi_max)");
  }
  Integrator it{pr, pr.rho_p * (compressible ? pr.phi_max : pr.phi), {}, {}};
  ShearCellSolution sol;
  // The closure: sigma_zz from the solid fraction of the last profile,
  // starting from the densest column; each pass is one shooting solve.
  auto phi_of = [&](double ratio) {
    const double I = pr.law->inertial_number(std::max(ratio, 0.0));
    if (I > 1.0)
      throw core::SolverError("shear cell (phi closure): I = " + fmt(I) +
                              " > 1, looser than phi_min: the closure does not hold");
    return pr.phi_max - (pr.phi_max - pr.phi_min) * I;
  };
  for (int pass = 0;; ++pass)
  {
    const ShearCellSolution trial = shoot(pr, it);
    sol.shooting_evaluations += trial.shooting_evaluations;
    if (!compressible)
    {
      const int evaluations = sol.shooting_evaluations;
      sol = trial;
      sol.shooting_evaluations = evaluations;
      sol.phi.assign(sol.z.size(), pr.phi);
      return sol;
    }
    // phi at the faces, then sigma_zz by the trapezoid rule downwards
    // (its slope -rho_p phi g feeds the Hermite interpolation).
    const int n = pr.cells;
    std::vector<double> phi(n + 1), szz(n + 1), dszz(n + 1);
    for (int k = 0; k <= n; ++k)
      phi[k] = trial.shear_rate[k] > 0.0 ? phi_of(trial.mu_star[k]) : pr.phi_max;
    szz[n] = pr.pressure;
    const double h = pr.height / n;
    for (int k = n - 1; k >= 0; --k)
      szz[k] = szz[k + 1] + 0.5 * h * pr.rho_p * pr.g * (phi[k] + phi[k + 1]);
    for (int k = 0; k <= n; ++k)
      dszz[k] = -pr.rho_p * pr.g * phi[k];
    double change = it.szz.empty() ? HUGE_VAL : 0.0;
    for (int k = 0; k <= n && !it.szz.empty(); ++k)
      change = std::max(change, std::abs(szz[k] - it.szz[k]) / szz[k]);
    if (change < 1e-12 || pass >= 100)
    {
      if (change >= 1e-12)
        throw core::SolverError("shear cell (phi closure): sigma_zz did not settle in 100 passes (last "
                                "relative change " +
                                fmt(change) + ")");
      const int evaluations = sol.shooting_evaluations;
      sol = trial;
      sol.shooting_evaluations = evaluations;
      sol.phi = phi;
      sol.closure_iterations = pass + 1;
      return sol;
    }
    it.szz = std::move(szz);
    it.dszz = std::move(dszz);
  }
}

namespace
{
ShearCellSolution shoot(const Problem& pr, const Integrator& it)
{
  ShearCellSolution sol;
  // u(H) falls as the bottom shear stress S grows: shoot on S from 0 (no
  // shear: u(H) = V) to the largest admissible stress. Where the ratio is
  // below mu_s the layer moves rigidly, so a static upper zone (regime A)
  // and a sheared top under a rigid bottom layer (regime B) both come out.
  const double szz0 = it.sigma_zz(0.0);
  const double mu_sup = pr.law->mu_sup();
  const double S_lo = 0.0;
  double S_hi = std::isfinite(mu_sup) ? mu_sup * szz0 * (1.0 - 1e-12) : 4.0 * pr.law->mu_static() * szz0;
  auto miss = [&](double S) {
    ++sol.shooting_evaluations;
    try
    {
      return it.integrate(S).u_stop;
    }
    catch (const core::InvalidArgument&)
    {
      return -std::numeric_limits<double>::infinity(); // ratio beyond mu(I) higher up
    }
  };
  if (!std::isfinite(mu_sup))
    for (int k = 0; k < 100 && miss(S_hi) > 0.0; ++k)
      S_hi *= 2.0;
  // Higher up the ratio may reach mu_sup first (lighter load there): find
  // the edge of the admissible stresses by bisection.
  if (std::isinf(miss(S_hi)))
  {
    double ok = S_lo, bad = S_hi;
    for (int k = 0; k < 200 && bad - ok > 1e-14 * bad; ++k)
    {
      const double mid = 0.5 * (ok + bad);
      (std::isinf(miss(mid)) ? bad : ok) = mid;
    }
    S_hi = ok;
  }
  // Approach the edge geometrically until the velocity left turns negative:
  // near the edge the shear rate is singular at one end of the layer, so
  // the root, at moderate stress, is bracketed well before it.
  const double edge = S_hi;
  bool bracketed = false;
  for (int k = 1; k <= 60 && !bracketed; ++k)
  {
    S_hi = S_lo + (edge - S_lo) * (1.0 - std::ldexp(1.0, -k));
    bracketed = miss(S_hi) < 0.0;
  }
  if (!(miss(S_lo) > 0.0) || !bracketed)
    throw core::SolverError("shear cell: no steady profile: the bottom velocity " + fmt(pr.velocity) +
                            " m/s cannot be matched below the largest friction of mu(I)");
  const double S = core::brent(miss, S_lo, S_hi, "shear cell: bottom shear stress", 0.0, 1e-15).x;

  const Integrator::Path path = it.integrate(S);
  const int n = pr.cells;
  for (int k = 0; k <= n; ++k)
  {
    const double z = pr.height * k / n;
    const State& s = path.states[k];
    sol.z.push_back(z);
    sol.sigma_zx.push_back(s[0]);
    sol.sigma_zz.push_back(it.sigma_zz(z));
    sol.u.push_back(std::max(s[1], 0.0));
    sol.mu_star.push_back(s[0] / it.sigma_zz(z));
    sol.shear_rate.push_back(it.shear_rate(z, s));
    sol.I.push_back(sol.shear_rate.back() * pr.d / std::sqrt(it.sigma_zz(z) / pr.rho_p));
    sol.sidewall_shear.push_back(it.sidewall_shear(z, s));
  }
  sol.bottom_shear_stress = S;
  sol.top_shear_stress = sol.sigma_zx.back();
  // The static upper zone: from where u stays at rest up to the top.
  sol.static_from = pr.height;
  for (int k = n; k >= 0 && sol.u[k] <= 1e-9 * pr.velocity; --k)
    sol.static_from = sol.z[k];
  return sol;
}
} // namespace

} // namespace granular::fv
