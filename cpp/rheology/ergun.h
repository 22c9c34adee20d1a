// Interstitial gas through a packed (or slowly moving) bed (MODELS 5; thesis
// T5.5-5.8): Ergun's law between the pressure gradient G = DP/L and the
// superficial velocity U relative to the solids,
//   G = A U + B U |U|,   A = 150 eta_g (1 - eps)^2 / (eps^3 d^2),
//                         B = 1.75 rho_g (1 - eps) / (eps^3 d),
// Darcy's law its viscous limit (B U << A), and fluidisation where G reaches
// the buoyant weight of the bed, (rho_s - rho_g)(1 - eps) g. In particle
// units Re = rho_g U d / eta_g and DP' = G rho_g d^3 / eta_g^2:
//   DP' = 150 Re (1 - eps)^2 / eps^3 + 1.75 Re^2 (1 - eps) / eps^3.
#pragma once

#include "core/error.h"
#include "rheology/value.h"

#include <cmath>
#include <string>

namespace granular::rheology
{

class ErgunLaw
{
public:
  /// eta_g: gas viscosity [Pa s]; rho_g: gas density [kg/m^3] (0: Darcy);
  /// d: particle diameter [m].
  ErgunLaw(double eta_g, double rho_g, double d) : eta_g_(eta_g), rho_g_(rho_g), d_(d)
  {
    core::require(std::isfinite(eta_g) && eta_g > 0.0, "eta_g", eta_g, "(0, inf) Pa s");
    core::require(std::isfinite(rho_g) && rho_g >= 0.0, "rho_g", rho_g, "[0, inf) kg/m^3");
    core::require(std::isfinite(d) && d > 0.0, "d", d, "(0, inf) m");
  }

  /// Viscous and inertial coefficients A [Pa s/m^2] and B [kg/m^4] at eps.
  double viscous_coefficient(double eps) const
  {
    check_porosity(eps);
    return 150.0 * eta_g_ * (1.0 - eps) * (1.0 - eps) / (eps * eps * eps * d_ * d_);
  }
  double inertial_coefficient(double eps) const
  {
    check_porosity(eps);
    return 1.75 * rho_g_ * (1.0 - eps) / (eps * eps * eps * d_);
  }

  /// G(U, eps) [Pa/m]; d_a = dG/dU, d_b = dG/deps.
  Value2 pressure_gradient(double U, double eps) const
  {
    core::require(std::isfinite(U), "U", U, "finite");
    const double A = viscous_coefficient(eps), B = inertial_coefficient(eps);
    // dA/deps = A (-2/(1 - eps) - 3/eps), dB/deps = B (-1/(1 - eps) - 3/eps)
    const double dA = A * (-2.0 / (1.0 - eps) - 3.0 / eps), dB = B * (-1.0 / (1.0 - eps) - 3.0 / eps);
    return {A * U + B * U * std::abs(U), A + 2.0 * B * std::abs(U), dA * U + dB * U * std::abs(U)};
  }

  /// The inverse U(G, eps) [m/s], odd in G; d_a = dU/dG, d_b = dU/deps.
  /// Written 2 G / (A + sqrt(A^2 + 4 B |G|)): no cancellation in the
  /// viscous limit.
  Value2 superficial_velocity(double G, double eps) const
  {
    core::require(std::isfinite(G), "pressure_gradient", G, "finite");
    const double A = viscous_coefficient(eps), B = inertial_coefficient(eps);
    const double root = std::sqrt(A * A + 4.0 * B * std::abs(G));
    const double U = 2.0 * G / (A + root);
    const Value2 g = pressure_gradient(U, eps);
    // Implicit differentiation of G(U, eps) = G.
    return {U, 1.0 / g.d_a, -g.d_b / g.d_a};
  }

  /// Inertial over viscous term, B |U| / A = 1.75 Re / (150 (1 - eps)).
  double inertial_ratio(double U, double eps) const
  {
    return inertial_coefficient(eps) * std::abs(U) / viscous_coefficient(eps);
  }

  /// "viscous" (ratio < 0.1), "inertial" (> 10) or "mixed".
  std::string regime(double U, double eps) const
  {
    const double r = inertial_ratio(U, eps);
    return r < 0.1 ? "viscous" : (r > 10.0 ? "inertial" : "mixed");
  }

  double reynolds(double U) const { return rho_g_ * std::abs(U) * d_ / eta_g_; }

  double eta_g() const { return eta_g_; }
  double rho_g() const { return rho_g_; }
  double d() const { return d_; }

private:
  static void check_porosity(double eps) { core::require(eps > 0.0 && eps < 1.0, "eps", eps, "(0, 1)"); }
  double eta_g_, rho_g_, d_;
};

/// Pressure gradient [Pa/m] at which a bed of porosity eps fluidises:
/// its buoyant weight (rho_s - rho_g)(1 - eps) g (T5.8).
inline double fluidisation_gradient(double rho_s, double rho_g, double eps, double g)
{
  core::require(std::isfinite(rho_s) && rho_s > rho_g, "rho_s", rho_s, "(rho_g, inf) kg/m^3");
  core::require(eps >= 0.0 && eps < 1.0, "eps", eps, "[0, 1)");
  return (rho_s - rho_g) * (1.0 - eps) * g;
}

/// Axial dispersion of a fixed bed, Wen & Fan: the particle Peclet number
/// Pe_p = U d / (eps D_ax) from 1/Pe_p = 0.3/(Sc Re) + 0.5/(1 + 3.8/(Sc Re)).
inline double wen_fan_peclet(double reynolds, double schmidt)
{
  core::require(std::isfinite(reynolds) && reynolds > 0.0, "Re_p", reynolds, "(0, inf)");
  core::require(std::isfinite(schmidt) && schmidt > 0.0, "Sc", schmidt, "(0, inf)");
  const double x = schmidt * reynolds;
  return 1.0 / (0.3 / x + 0.5 / (1.0 + 3.8 / x));
}

} // namespace granular::rheology
