// Depth profile of the confined shear cell (MODELS 7, J-A3): the bottom
// wall moves at V, a stationary rough top wall carries the pressure P, and
// flat frictional sidewalls a distance W apart take up stress:
//   d sigma_zx/dz = -(2/W) sigma_yx^W,   sigma_yx^W = mu_w(v) K sigma_zz,
//   d sigma_zz/dz = -rho g - (2/W) sigma_yz^W,   sigma_yz^W = 0,
// z from the bottom, v = u / sqrt(K sigma_zz / rho_p) the slip past the
// sidewalls, K the ratio of the sidewall normal stress to sigma_zz. With
// incompressible mu(I) and p = sigma_zz, the shear rate is
// -du/dz = I(sigma_zx / sigma_zz) sqrt(sigma_zz / rho_p) / d (zero where
// the ratio is below mu_s). With sigma_yz^W = 0, sigma_zz = P + rho g (H - z)
// exactly. Boundary values: u(0) = V and u(H) = 0 at the rough top; where
// the ratio is below mu_s the layer moves rigidly, so a rigid bottom layer
// under a sheared top, or a rigid upper layer above a bottom band, come out
// of the same equations (a sidewall law with no friction at rest lets that
// upper layer slide slowly and a second thin band form under the top). The unknown bottom shear stress is
// found by shooting (RK4 upwards with step doubling near singular bands, Brent on u(H) = 0). In a static zone
// the stress is indeterminate; the integration reports it with the sidewall friction unmobilised (u = 0).
#pragma once

#include "rheology/friction_laws.h"
#include "rheology/wall_laws.h"

#include <memory>
#include <vector>

namespace granular::fv
{

struct ShearCellProblem
{
  double height = 0.0;        ///< H [m]
  double gap = 0.0;           ///< W [m]
  double velocity = 0.0;      ///< V of the bottom wall [m/s]
  double pressure = 0.0;      ///< P on the top wall [Pa]
  double lateral_ratio = 1.0; ///< K = sigma_yy / sigma_zz at the sidewalls
  std::shared_ptr<const rheology::FrictionLaw> law;
  std::shared_ptr<const rheology::WallLaw> sidewall; ///< null: frictionless sidewalls
  double d = 0.0, rho_p = 0.0, phi = 0.6, g = 9.81;
  /// Compressible phi closure (MODELS 2.4, Pouliquen form) when phi_max > 0:
  /// phi = phi_max - (phi_max - phi_min) I(sigma_zx/sigma_zz), and
  /// d sigma_zz/dz = -rho_p phi g (phi unused). The stress sigma_zz then
  /// depends on the profile: fixed-point iteration on it, each pass one
  /// shooting solve.
  double phi_max = 0.0, phi_min = 0.0;
  int cells = 400;
};

struct ShearCellSolution
{
  std::vector<double> z, u, sigma_zx, sigma_zz, mu_star, I, shear_rate, sidewall_shear;
  double top_shear_stress = 0.0, bottom_shear_stress = 0.0;
  double static_from = 0.0; ///< lowest z of the upper zone at rest (H without one)
  int shooting_evaluations = 0;
  std::vector<double> phi;    ///< solid fraction at the faces
  int closure_iterations = 0; ///< fixed-point passes (0: incompressible)
};

ShearCellSolution solve_shear_cell(const ShearCellProblem& problem);

} // namespace granular::fv
