// Viscosity of a generalised-Newtonian pseudo-fluid, eta(|gd|, p), for the
// 2D flow solvers: Newtonian, Bingham and Herschel-Bulkley (the verification
// fluids, with closed forms in channels and pipes) and mu(I) (eta = mu(I) p /
// |gd|). |gd| = sqrt(2 D:D), so that simple shear du/dy gives |du/dy|.
// Regularised at vanishing shear (MODELS 2.7): |gd| -> sqrt(|gd|^2 +
// gd_min^2), and optionally capped, eta -> eta eta_max / (eta + eta_max)
// (smooth, so that Newton and finite-difference Jacobians see no kink).
#pragma once

#include "core/dual.h"
#include "rheology/friction_laws.h"

#include <cmath>
#include <memory>
#include <string>

namespace granular::rheology
{

struct GeneralizedNewtonian
{
  enum class Kind
  {
    newtonian,
    bingham,
    herschel_bulkley,
    mu_i
  };
  Kind kind = Kind::newtonian;
  double viscosity = 1.0;                 ///< Newtonian eta; Bingham plastic viscosity [Pa s]
  double yield_stress = 0.0;              ///< Bingham and Herschel-Bulkley tau_y [Pa]
  double consistency = 1.0;               ///< Herschel-Bulkley K [Pa s^n]
  double exponent = 1.0;                  ///< Herschel-Bulkley n
  std::shared_ptr<const FrictionLaw> law; ///< mu(I)
  double d = 0.0, rho_p = 0.0;            ///< mu(I): grain size, grain density
  double shear_rate_min = 0.0;            ///< regularisation gd_min [1/s]
  double viscosity_max = 0.0;             ///< cap eta_max [Pa s]; 0: none
  /// floor eta_min added to the law [Pa s]; 0: none. mu(I) vanishes where
  /// the pressure does (a free outlet, a free-fall arch): the floor keeps
  /// the momentum equations elliptic there.
  double viscosity_min = 0.0;
  /// mu(I): the pressure's positive part smoothed over this scale [Pa],
  /// p_+ = (p + sqrt(p^2 + s^2)) / 2; 0: p_+ = max(p, 0). The kink of
  /// max(p, 0) where a free-fall region meets the dense flow stalls Newton;
  /// a scale of one grain layer's weight, rho g d, is below what a
  /// continuum resolves.
  double pressure_smoothing = 0.0;

  /// Checks the parameters of the kind chosen (InvalidArgument otherwise).
  void validate() const;

  /// eta(|gd|, p); with T = core::Dual<K> it carries the derivatives
  /// (the exact Jacobian of the 2D solver): one law, one implementation.
  template <class T>
  T operator()(const T& shear_rate, const T& p) const
  {
    using std::sqrt;
    const T gd = sqrt(shear_rate * shear_rate + shear_rate_min * shear_rate_min);
    T eta = T(viscosity);
    switch (kind)
    {
    case Kind::newtonian: break;
    case Kind::bingham: eta = viscosity + yield_stress / gd; break;
    case Kind::herschel_bulkley:
      eta = (yield_stress + consistency * core::apply(gd, std::pow(core::value(gd), exponent),
                                                      exponent * std::pow(core::value(gd), exponent - 1.0))) /
            gd;
      break;
    case Kind::mu_i:
    {
      T pp = p;
      if (pressure_smoothing > 0.0)
        pp = 0.5 * (p + sqrt(p * p + pressure_smoothing * pressure_smoothing));
      else if (!(core::value(p) > 0.0))
        return T(viscosity_min);
      const T I = gd * d / sqrt(pp / rho_p);
      const double Iv = core::value(I);
      eta = core::apply(I, law->mu(Iv), law->dmu_dI(Iv)) * pp / gd;
      break;
    }
    }
    return (viscosity_max > 0.0 ? eta * viscosity_max / (eta + viscosity_max) : eta) + viscosity_min;
  }

  std::string name() const;
};

} // namespace granular::rheology
