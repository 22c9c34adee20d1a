// Free-surface flow down an incline with the yield-stress (hysteretic)
// variant of the granular-temperature model (MODELS 2.6; thesis 3.7): depth
// H, angle theta, z from the base (0) to the surface (H),
//   0 = d tau/dz + rho g sin(theta),   p = rho g cos(theta) (H - z + z_0),
//   tau = mu_y p gd/g_e + rho d^2 eta_0 f(T) gd g_e,   g_e = sqrt(gd^2 + gd_min^2),
//   (3/2) rho dT/dt = d/dz (k dT/dz) + tau gd - mu p |gd| T/(T + T_floor),
//   k = k_0 rho d^2 g_e.
// gd_min is the regularisation of MODELS 2.7 (the plastic term becomes a
// steep viscous one below yield, and jammed layers keep a small
// conductivity). T_floor switches frictional cooling off as T -> 0: without
// it T reaches zero in finite time where the layer cools (the cooling rate
// goes as T^(7/8) for the DEM-fitted f), which no positive state can
// represent; with it the jammed state sits at T ~ T_floor. Base: no slip;
// energy boundaries at base and surface: insulated or fixed T.
//
// Finite volumes on a grid graded towards base and surface: u and ln T at
// cell centres, shear rates, stresses, conductivities and fluxes at faces
// (T there the geometric mean of its neighbours). The momentum balance
// gives tau(z) exactly and the law then gives gd from T, so the unknowns
// are ln T alone: steady states by banded Newton, falling back on
// pseudo-transient continuation; transients of the temperature balance by
// IDA. Transients neglect the inertia of the mean flow (rho du/dt): the
// velocity follows T at once. Momentum diffuses faster than T where
// eta_0 f(T) > k_0 (cold, slow layers, where starting and stopping are
// decided), so the thresholds do not depend on it; with inertia the
// regularised yield makes the momentum balance too stiff for a cheap
// integration.
#pragma once

#include "fv/banded_ida.h"
#include "fv/banded_newton.h"
#include "rheology/yield_stress.h"

#include <memory>
#include <string>
#include <vector>

namespace granular::fv
{

struct YieldStressChuteProblem
{
  enum class EnergyBoundary
  {
    insulated,
    fixed
  };
  double depth = 0.0; ///< H [m]
  double angle = 0.0; ///< theta [rad], in (0, pi/2)
  double z0 = 0.0;    ///< surface shift [m] (T3.46)
  double g = 9.81;
  std::shared_ptr<const rheology::YieldStressModel> model; ///< its gd_min must be > 0
  EnergyBoundary base_energy = EnergyBoundary::insulated;
  EnergyBoundary surface_energy = EnergyBoundary::insulated;
  double T_base = 0.0, T_surface = 0.0; ///< fixed values [m^2/s^2]
  double T_floor = 0.0;                 ///< [m^2/s^2]; 0: 1e-8 g d
  int cells = 100;
  double grading = 1.5;
  NewtonOptions newton;
};

/// A state on the cell centres: velocity [m/s] and T [m^2/s^2].
struct YieldStressChuteState
{
  std::vector<double> u, T;
};

struct YieldStressChuteSolution
{
  std::vector<double> z_centres, u_centres, T;           ///< cell centres
  std::vector<double> z, u, tau, p, shear_rate, T_faces; ///< faces, base to surface
  double u_surface = 0.0;
  double flow_rate = 0.0;      ///< per unit width [kg/(m s)], rho int u dz
  double yield_height = 0.0;   ///< z where tau = mu_y p (above: plastic plug)
  double heating_height = 0.0; ///< z where tau = mu p (below: shear heats)
  double base_heat_flux = 0.0; ///< into the layer [W/m^2]
  double surface_heat_flux = 0.0;
  double source_integral = 0.0; ///< int Q dz [W/m^2]
  double energy_residual = 0.0; ///< (fluxes in + int Q) / int |Q|
  long newton_iterations = 0, residual_evaluations = 0;
  int continuation_steps = 0;
};

/// Steady flowing state; T_initial (cell centres) seeds Newton (empty: grid
/// sequencing from a uniform T of 0.1 g d, or the fixed boundary value, on
/// 32 cells or fewer).
YieldStressChuteSolution solve_yield_stress_chute(const YieldStressChuteProblem& problem,
                                                  const std::vector<double>& T_initial = {});

/// Fields of a state on the faces (post-processing shared with transients).
YieldStressChuteSolution yield_stress_chute_fields(const YieldStressChuteProblem& problem,
                                                   const YieldStressChuteState& state);

struct YieldStressTransientOptions
{
  double t_end = 0.0;            ///< [s]
  int outputs = 200;             ///< output times, logarithmically spaced
  double stop_velocity = 0.0;    ///< below it (and not speeding up) the layer has stopped; 0: 10 gd_min H
  double runaway_velocity = 0.0; ///< above which it accelerates without bound; 0: 1e3 sqrt(g H)
  /// "steady" once surface velocity and largest T change by less than this
  /// per unit of ln t
  double steady_rate = 1e-4;
  TimeIntegrationOptions ida;
};

struct YieldStressTransient
{
  std::vector<double> t, u_surface, T_max, T_base, flow_rate; ///< history at output times
  YieldStressChuteState final_state;
  std::string outcome; ///< "stopped", "steady", "accelerating" or "undecided" (t_end reached)
  TimeIntegrationStatistics statistics;
};

/// Integrates the temperature balance from T_initial (cell centres) until
/// t_end or an outcome.
YieldStressTransient run_yield_stress_transient(const YieldStressChuteProblem& problem,
                                                const std::vector<double>& T_initial,
                                                const YieldStressTransientOptions& options);

} // namespace granular::fv
