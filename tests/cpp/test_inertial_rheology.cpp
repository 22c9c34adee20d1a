#include <catch2/catch.hpp>

#include "core/error.h"
#include "finite_difference.h"
#include "rheology/dilatancy.h"
#include "rheology/inertial_rheology.h"

#include <cmath>
#include <memory>

using namespace granular::rheology;
using granular::core::InvalidArgument;
using granular::testing::central_difference;
using granular::testing::close;

namespace
{
const double deg = M_PI / 180.0;
std::shared_ptr<const FrictionLaw> jop()
{
  return std::make_shared<MuI>(std::tan(20.9 * deg), std::tan(32.76 * deg), 0.279);
}

void check_derivatives(const InertialRheology& r, double p, double gd)
{
  const Value2 e = r.viscosity(p, gd);
  const double fd_p = central_difference([&](double x) { return r.viscosity(x, gd).value; }, p);
  const double fd_g = central_difference([&](double x) { return r.viscosity(p, x).value; }, gd);
  CHECK(close(e.d_a, fd_p, 1e-5, 1e-12 * std::abs(e.value)));
  CHECK(close(e.d_b, fd_g, 1e-5, 1e-12 * std::abs(e.value)));
}
} // namespace

TEST_CASE("InertialRheology: I, stress and viscosity", "[rheology]")
{
  const double d = 5e-4, rho_p = 2500.0;
  const InertialRheology r(jop(), d, rho_p);
  const double p = 1000.0, gd = 20.0;
  const double I = r.inertial_number(p, gd);
  CHECK(I == Approx(gd * d / std::sqrt(p / rho_p)));
  const double eta = r.viscosity(p, gd).value;
  CHECK(eta == Approx(r.law().mu(I) * p / gd));
  CHECK(r.shear_stress(p, gd).value == Approx(r.law().mu(I) * p));
  CHECK(r.shear_rate(r.law().mu(I) * p, p) == Approx(gd).epsilon(1e-12));
  CHECK(r.shear_rate(0.1 * p, p) == 0.0); // below yield
  for (double g : {1e-3, 0.3, 20.0, 500.0})
    for (double pp : {1.0, 100.0, 1e5})
      check_derivatives(r, pp, g);
  // Zero shear without regularisation has no finite viscosity.
  CHECK_THROWS_AS(r.viscosity(p, 0.0), InvalidArgument);
  CHECK_THROWS_WITH(r.viscosity(-1.0, gd), Catch::Contains("p = -1"));
  CHECK_THROWS_WITH(InertialRheology(jop(), 0.0, rho_p), Catch::Contains("d = 0"));
  CHECK_THROWS_WITH(InertialRheology(jop(), d, -1.0), Catch::Contains("rho_p"));
}

TEST_CASE("Regularisations: derivatives, plug limit, convergence", "[rheology]")
{
  const double d = 5e-4, rho_p = 2500.0, p = 1000.0;
  for (CapForm form : {CapForm::hard, CapForm::smooth})
  {
    Regularization reg;
    reg.gd_min = 1e-2;
    reg.eta_max = 1e4;
    reg.cap_form = form;
    const InertialRheology r(jop(), d, rho_p, reg);
    for (double gd : {0.05, 1.0, 50.0})
      check_derivatives(r, p, gd);
    // In the plug the viscosity is bounded by the cap.
    CHECK(r.viscosity(p, 0.0).value <= reg.eta_max * (1 + 1e-15));
    CHECK(r.viscosity(p, 0.0).value > 0.5 * reg.eta_max);
  }
  // As the regularisation vanishes the regularised stress converges to the
  // unregularised one, at first order in gd_min^2 for the shear-rate floor.
  const InertialRheology exact(jop(), d, rho_p);
  const double gd = 2.0;
  double prev_err = INFINITY;
  for (double gmin : {1.0, 0.1, 0.01, 0.001})
  {
    Regularization reg;
    reg.gd_min = gmin;
    const InertialRheology r(jop(), d, rho_p, reg);
    const double err = std::abs(r.shear_stress(p, gd).value - exact.shear_stress(p, gd).value);
    CHECK(err < prev_err);
    prev_err = err;
  }
  CHECK(prev_err < 1e-6 * exact.shear_stress(p, gd).value);
  for (double cap : {1e2, 1e4, 1e6, 1e8})
  {
    Regularization reg;
    reg.eta_max = cap;
    reg.cap_form = CapForm::smooth;
    const InertialRheology r(jop(), d, rho_p, reg);
    const double e = exact.viscosity(p, gd).value;
    CHECK(std::abs(r.viscosity(p, gd).value - e) <= e * e / cap * 1.0000001);
  }
  Regularization bad;
  bad.gd_min = -1.0;
  CHECK_THROWS_WITH(InertialRheology(jop(), d, rho_p, bad), Catch::Contains("gd_min"));
  bad.gd_min = 0.0;
  bad.eta_max = 0.0;
  CHECK_THROWS_WITH(InertialRheology(jop(), d, rho_p, bad), Catch::Contains("eta_max"));
}

TEST_CASE("Linear dilatancy", "[rheology]")
{
  const LinearDilatancy dil(0.83, 0.75, 0.83 - 0.75); // thesis Table 2.1
  CHECK(dil.solid_fraction(0.0).value == Approx(0.83));
  CHECK(dil.solid_fraction(1.0).value == Approx(0.75));
  CHECK(dil.solid_fraction(2.0).value == Approx(0.75)); // saturated
  CHECK(dil.solid_fraction(2.0).derivative == 0.0);
  CHECK(dil.solid_fraction(0.5).derivative == Approx(-0.08));
  for (double I : {0.0, 0.1, 0.5, 0.9})
    CHECK(dil.inertial_number(dil.solid_fraction(I).value) == Approx(I).margin(1e-14));
  CHECK_THROWS_WITH(LinearDilatancy(0.7, 0.8, 0.1), Catch::Contains("phi_min"));
  CHECK_THROWS_WITH(dil.inertial_number(0.9), Catch::Contains("phi"));
  // Porosity form eps = eps_min + a I (thesis Table 5.1: eps_min 0.36, a 5).
  const LinearDilatancy bed(1.0 - 0.36, 0.0, 5.0);
  CHECK(1.0 - bed.solid_fraction(0.01).value == Approx(0.36 + 5.0 * 0.01));
}
