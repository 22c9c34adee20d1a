// Steady uniform free-surface flow down an incline (MODELS 2.1, 3, 7;
// thesis 3.7) with incompressible mu(I): depth H, angle theta, z from the
// base (0) to the surface (H). The momentum balance gives
//   tau(z) = rho g sin(theta) (H - z),
//   p(z)   = rho g cos(theta) (H - z + z_0),
// z_0 >= 0 being the optional shift of the hydrodynamic surface into the
// material (T3.46). mu* = tau/p is inverted through mu(I) and the shear
// rate integrated from the base (5-point Gauss-Legendre per cell, split at
// the edge of the surface plug that z_0 > 0 creates). With z_0 = 0 and a
// no-slip base this is Bagnold's profile u ~ H^1.5 - (H - z)^1.5.
#pragma once

#include "rheology/friction_laws.h"
#include "rheology/wall_laws.h"

#include <memory>
#include <string>
#include <vector>

namespace granular::fv
{

struct InclinedChuteProblem
{
  enum class Base
  {
    no_slip,
    navier,
    law
  };
  double depth = 0.0; ///< H [m]
  double angle = 0.0; ///< theta [rad], in (0, pi/2)
  double z0 = 0.0;    ///< surface shift [m]
  std::shared_ptr<const rheology::FrictionLaw> law;
  double d = 0.0, rho_p = 0.0, phi = 0.6, g = 9.81;
  /// Compressible phi closure (MODELS 2.4, Pouliquen form): with
  /// phi_max > 0, phi = phi_max - (phi_max - phi_min) I(tau/p) (phi unused),
  /// the weight of the layer from phi.
  double phi_max = 0.0, phi_min = 0.0;
  Base base = Base::no_slip;
  double slip_length = 0.0;
  std::shared_ptr<const rheology::WallLaw> wall_law;
  int cells = 400;
  double grading = 1.5; ///< clustering towards base and surface
};

struct InclinedChuteSolution
{
  std::vector<double> z, u, tau, p, mu_star, I, shear_rate, phi;
  double u_base = 0.0, u_surface = 0.0, flow_rate = 0.0; ///< flow rate per unit width [kg/(m s)]
  double plug_edge = 0.0;                                ///< lowest z of the surface plug (H without one)
  bool static_bed = false;                               ///< mu* <= mu_s everywhere: the bed does not flow
};

InclinedChuteSolution solve_inclined_chute(const InclinedChuteProblem& problem);

} // namespace granular::fv
