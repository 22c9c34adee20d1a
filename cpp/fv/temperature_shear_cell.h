// Depth profile of the confined shear cell (MODELS 7, J-A3) with the
// granular-temperature model (MODELS 2.5): bottom wall moving at V, a rough
// top wall at rest carrying P, flat sidewalls W apart with a wall law,
//   d sigma_zx/dz = -(2/W) mu_w(v, I) K sigma_zz,  sigma_zz = P + rho g (H - z),
//   -du/dz = gd = sigma_zx / eta(theta),   eta = rho d^2 eta_0 exp(theta*/theta),
//   d/dz (k dtheta/dz) + gd (sigma_zx - mu sigma_zz) = 0,
// z from the bottom, u(0) = V, u(H) = 0, v = u / sqrt(K sigma_zz / rho_p).
// theta at the bottom and top walls: fixed or insulated. The sidewall
// friction work is not part of the theta balance (the balance is that of
// the depth profile, sidewalls taking momentum only). Shear heats the
// layer near the moving wall; where sigma_zx < mu sigma_zz it cools, the
// viscosity grows exponentially and the velocity decays into the bulk
// (creep rather than a rigid zone).
//
// Finite volumes on a grid graded towards both walls: sigma_zx and the
// kinematic relation at the faces, u and ln theta at the cell centres, all
// in one banded Newton system (KINSOL; pseudo-transient continuation of the
// theta balance where Newton fails from the guess), seeded by grid
// sequencing (the solution on half the cells, interpolated).
#pragma once

#include "fv/banded_newton.h"
#include "rheology/temperature_model.h"
#include "rheology/wall_laws.h"

#include <memory>
#include <vector>

namespace granular::fv
{

struct TemperatureShearCellProblem
{
  enum class Boundary
  {
    fixed,
    insulated
  };
  double height = 0.0, gap = 0.0, velocity = 0.0, pressure = 0.0; ///< H, W [m]; V [m/s]; P [Pa]
  double lateral_ratio = 1.0;                                     ///< K
  std::shared_ptr<const rheology::EyringTemperatureModel> model;  ///< its rho is the bulk density
  std::shared_ptr<const rheology::WallLaw> sidewall;              ///< null: frictionless
  double d = 0.0, rho_p = 0.0, g = 9.81;
  Boundary bottom = Boundary::fixed, top = Boundary::insulated;
  double theta_bottom = 0.0, theta_top = 0.0; ///< fixed values [m^2/s^2]
  int cells = 200;
  double grading = 1.5;
  NewtonOptions newton;
};

struct TemperatureShearCellSolution
{
  std::vector<double> z, u, sigma_zx, sigma_zz, theta, shear_rate, sidewall_shear; ///< faces
  std::vector<double> z_centres, theta_centres, u_centres;
  double bottom_shear_stress = 0.0, top_shear_stress = 0.0;
  double bottom_heat_flux = 0.0, top_heat_flux = 0.0; ///< into the layer [W/m^2]
  double source_integral = 0.0, energy_residual = 0.0;
  long newton_iterations = 0, residual_evaluations = 0;
  int continuation_steps = 0;
};

TemperatureShearCellSolution solve_temperature_shear_cell(const TemperatureShearCellProblem& problem);

} // namespace granular::fv
