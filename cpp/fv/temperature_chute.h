// Fully developed vertical-chute flow with the granular-temperature model
// (MODELS 2.5; thesis ch. 3): an Eyring pseudo-fluid whose viscosity is set
// by theta, with theta from its own balance,
//   d/dy (k dtheta/dy) + Q = 0,   Q = gd (tau - mu p),   gd = tau / eta(theta),
// tau = rho g y (slot) or rho g r / 2 (pipe) from the momentum balance. The
// fully developed reduction leaves p undetermined: it is imposed (e.g. a
// Janssen asymptote or a 2D solution), or an unknown fixed by an imposed
// flow rate (or the temperature next to the wall), the system then bordered. With an
// insulated wall the integrated balance int Q = 0 must hold, so p and the
// level of theta come together: a one-parameter family that the flow rate
// or the near-wall temperature labels. theta diffuses, so the model is
// non-local: the velocity creeps into the cold core.
//
// Finite volumes on a wall-graded grid, unknowns ln(theta) at cell centres
// (theta stays positive through Newton), banded Newton (KINSOL). Wall theta
// fixed or insulated; wall velocity no-slip or Navier. If Newton fails from
// the initial guess, pseudo-transient continuation marches the theta
// balance in time from that state to the steady state it relaxes to.
#pragma once

#include "fv/banded_newton.h"
#include "rheology/temperature_model.h"

#include <memory>
#include <vector>

namespace granular::fv
{

struct TemperatureChuteProblem
{
  enum class Geometry
  {
    slot,
    pipe
  };
  enum class WallTemperature
  {
    fixed,
    insulated
  };
  /// What fixes the pressure: imposed, or an unknown fixed by an imposed
  /// flow rate or an imposed temperature in the wall cell (which labels the
  /// solution family of an insulated wall, MODELS 2.5).
  enum class Constraint
  {
    pressure,
    flow_rate,
    edge_temperature
  };
  Geometry geometry = Geometry::slot;
  Constraint constraint = Constraint::pressure;
  double flow_rate = 0.0;        ///< [kg/(m s)] slot, [kg/s] pipe
  double edge_temperature = 0.0; ///< theta of the wall cell [m^2/s^2]
  double half_width = 0.0;       ///< b or R [m]
  std::shared_ptr<const rheology::EyringTemperatureModel> model;
  double g = 9.81;
  double pressure = 0.0; ///< p [Pa], imposed (or the initial guess, 0: alpha = 0.8)
  WallTemperature wall_temperature = WallTemperature::fixed;
  double theta_wall = 0.0;  ///< [m^2/s^2] for a fixed wall temperature
  double slip_length = 0.0; ///< Navier slip length [m]; 0 is no slip
  int cells = 200;
  double grading = 2.0;
  double theta_initial = 0.0;      ///< uniform initial guess; 0: theta_wall (or theta_star/10)
  std::vector<double> theta_guess; ///< initial guess on the cell centres (overrides theta_initial)
  NewtonOptions newton;
};

struct TemperatureChuteSolution
{
  std::vector<double> y_centres, theta;                              ///< cell centres
  std::vector<double> y, u, tau, shear_rate, theta_faces, viscosity; ///< faces
  double u_wall = 0.0, flow_rate = 0.0, wall_heat_flux = 0.0;
  double pressure = 0.0;        ///< imposed or solved for
  double source_integral = 0.0; ///< int Q (quadrature of the interpolated profile)
  double energy_residual = 0.0; ///< (wall flux + int Q) / int |Q|
  long newton_iterations = 0, residual_evaluations = 0;
  int continuation_steps = 0; ///< pseudo-time steps (0: Newton converged directly)
};

TemperatureChuteSolution solve_temperature_chute(const TemperatureChuteProblem& problem);

} // namespace granular::fv
