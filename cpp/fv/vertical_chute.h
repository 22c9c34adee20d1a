// Fully developed gravity flow in a vertical slot (half-width b) or pipe
// (radius R) with incompressible mu(I) (MODELS 2.1, 3; thesis T2.20-2.32).
//
// The momentum balance gives the shear stress exactly, tau = rho g y (slot)
// or rho g r / 2 (pipe), y measured from the centre; the pressure p is
// uniform across the section. Inverting mu(I) at mu* = tau/p gives the
// shear rate, zero in the plug where mu* < mu_s, and the velocity is its
// integral from the wall, u(y) = u_w + int_y^b gd dy'. No regularisation
// is needed: the plug is exactly rigid. The integrals use 5-point
// Gauss-Legendre on each cell of a wall-graded grid, split at the plug edge
// where the integrand has a kink.
//
// Global constraints: with a Coulomb wall, tau_w = mu_w p fixes p and the
// flow rate (or plug velocity) fixes the slip velocity; with no-slip, Navier
// or a velocity-dependent wall law, p follows from the flow rate (or plug
// velocity) by a bracketed root search, or is imposed.
#pragma once

#include "rheology/friction_laws.h"
#include "rheology/wall_laws.h"

#include <memory>
#include <string>
#include <vector>

namespace granular::fv
{

struct VerticalChuteProblem
{
  enum class Geometry
  {
    slot,
    pipe
  };
  enum class Wall
  {
    no_slip,
    coulomb,
    navier,
    law
  };
  /// incompressible: bulk density rho_p phi, constant; phi_closure: the
  /// compressible closure of MODELS 2.4 in its Pouliquen form, phi from
  /// G(phi) = tau/p, i.e. phi = phi_max - (phi_max - phi_min) I(tau/p), with
  /// the weight of the column from phi (the stress then follows from
  /// d(tau)/dy = rho_p phi g, integrated by RK4).
  enum class Model
  {
    incompressible,
    phi_closure
  };
  Geometry geometry = Geometry::slot;
  Model model = Model::incompressible;
  double half_width = 0.0; ///< b or R [m]
  std::shared_ptr<const rheology::FrictionLaw> law;
  double d = 0.0;                      ///< grain diameter [m]
  double rho_p = 0.0;                  ///< grain density [kg/m^3]
  double phi = 0.6;                    ///< solid fraction (incompressible: bulk density rho_p phi)
  double phi_max = 0.0, phi_min = 0.0; ///< phi_closure: solid fraction at I = 0 and I = 1
  /// phi_closure: dphi/dI magnitude; 0: phi_max - phi_min (phi_min at I = 1).
  /// The closure holds up to phi_min, at I = (phi_max - phi_min)/slope.
  double dilatancy_slope = 0.0;
  double g = 9.81; ///< gravity [m/s^2]
  /// Upward gas pressure gradient DP/L [Pa/m] carried by the bed (MODELS 5):
  /// the body force on the solids is rho_p phi g - DP/L; it must stay
  /// positive (below fluidisation) everywhere.
  double gas_pressure_gradient = 0.0;
  Wall wall = Wall::coulomb;
  double mu_w = 0.0;        ///< Coulomb wall friction
  double slip_length = 0.0; ///< Navier slip length [m]
  std::shared_ptr<const rheology::WallLaw> wall_law;
  int cells = 400;
  double grading = 2.0; ///< clustering of the grid towards the wall
};

enum class ChuteConstraint
{
  flow_rate,     ///< mass flow rate: per unit depth [kg/(m s)] (slot), [kg/s] (pipe)
  plug_velocity, ///< centre-line velocity [m/s]
  pressure       ///< imposed pressure [Pa]
};

struct VerticalChuteSolution
{
  std::vector<double> y; ///< faces, centre (0) to wall (b)
  std::vector<double> u, tau, mu_star, I, shear_rate, phi;
  double p = 0.0, u_wall = 0.0, u_plug = 0.0, flow_rate = 0.0;
  /// Flow rate carried by the shear alone (the flow rate at zero slip, i.e.
  /// the smallest a Coulomb wall admits at this pressure).
  double shear_flow_rate = 0.0;
  double plug_edge = 0.0; ///< y where mu* = mu_s (b if no shear)
  double wall_shear_rate = 0.0;
  int evaluations = 0; ///< profile integrals evaluated
};

VerticalChuteSolution solve_vertical_chute(const VerticalChuteProblem& problem, ChuteConstraint constraint,
                                           double value);

} // namespace granular::fv
