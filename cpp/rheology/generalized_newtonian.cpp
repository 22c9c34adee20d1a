#include "rheology/generalized_newtonian.h"

#include "core/error.h"

namespace granular::rheology
{

void GeneralizedNewtonian::validate() const
{
  core::require(shear_rate_min >= 0.0 && std::isfinite(shear_rate_min), "shear_rate_min", shear_rate_min,
                "[0, inf) 1/s");
  core::require(viscosity_max >= 0.0 && std::isfinite(viscosity_max), "viscosity_max", viscosity_max,
                "[0, inf) Pa s (0: no cap)");
  core::require(viscosity_min >= 0.0 && std::isfinite(viscosity_min), "viscosity_min", viscosity_min,
                "[0, inf) Pa s (0: no floor)");
  core::require(pressure_smoothing >= 0.0 && std::isfinite(pressure_smoothing), "pressure_smoothing",
                pressure_smoothing, "[0, inf) Pa (0: none)");
  core::require(viscosity_max == 0.0 || viscosity_min < viscosity_max, "viscosity_min", viscosity_min,
                "[0, viscosity_max) Pa s");
  switch (kind)
  {
  case Kind::newtonian:
    core::require(viscosity > 0.0 && std::isfinite(viscosity), "viscosity", viscosity, "(0, inf) Pa s");
    break;
  case Kind::bingham:
    core::require(viscosity > 0.0 && std::isfinite(viscosity), "viscosity", viscosity, "(0, inf) Pa s");
    core::require(yield_stress >= 0.0 && std::isfinite(yield_stress), "yield_stress", yield_stress,
                  "[0, inf) Pa");
    core::require(yield_stress == 0.0 || shear_rate_min > 0.0 || viscosity_max > 0.0, "shear_rate_min",
                  shear_rate_min, "(0, inf) 1/s for a yield stress (or set viscosity_max)");
    break;
  case Kind::herschel_bulkley:
    core::require(consistency > 0.0 && std::isfinite(consistency), "consistency", consistency,
                  "(0, inf) Pa s^n");
    core::require(exponent > 0.0 && exponent <= 3.0, "exponent", exponent, "(0, 3]");
    core::require(yield_stress >= 0.0 && std::isfinite(yield_stress), "yield_stress", yield_stress,
                  "[0, inf) Pa");
    core::require(shear_rate_min > 0.0 || (yield_stress == 0.0 && exponent >= 1.0), "shear_rate_min",
                  shear_rate_min, "(0, inf) 1/s for a yield stress or an exponent below 1");
    break;
  case Kind::mu_i:
    if (!law)
      throw core::InvalidArgument("law: mu(I) viscosity needs a friction law");
    core::require(d > 0.0 && std::isfinite(d), "d", d, "(0, inf) m");
    core::require(rho_p > 0.0 && std::isfinite(rho_p), "rho_p", rho_p, "(0, inf) kg/m^3");
    core::require(shear_rate_min > 0.0 || viscosity_max > 0.0, "shear_rate_min", shear_rate_min,
                  "(0, inf) 1/s for mu(I) (or set viscosity_max)");
    break;
  }
}

std::string GeneralizedNewtonian::name() const
{
  switch (kind)
  {
  case Kind::newtonian: return "newtonian";
  case Kind::bingham: return "bingham";
  case Kind::herschel_bulkley: return "herschel_bulkley";
  case Kind::mu_i: return "mu_i";
  }
  return "?";
}

} // namespace granular::rheology
