#include <catch2/catch.hpp>

#include "core/error.h"
#include "finite_difference.h"
#include "rheology/phi_closure.h"

#include <cmath>

using namespace granular::rheology;
using granular::testing::central_difference;
using granular::testing::close;

namespace
{
const double deg = M_PI / 180.0;
PhiClosure closure(Regularization reg = {})
{
  auto law = std::make_shared<MuI>(std::tan(20.9 * deg), std::tan(32.76 * deg), 0.279);
  return PhiClosure(law, 0.83, 0.75, 1e-3, 2500.0, reg);
}
} // namespace

TEST_CASE("PhiClosure: Pouliquen form is mu(I) plus linear dilatancy", "[rheology]")
{
  const PhiClosure c = closure();
  for (double phi : {0.75, 0.77, 0.80, 0.829})
  {
    const double gd = 12.0;
    const double p = c.pressure(phi, gd).value;
    const double eta = c.viscosity(phi, gd).value;
    // I computed from the state equals F(phi), tau/p equals G(phi) = mu(I).
    const double I = gd * c.d() / std::sqrt(p / c.rho_p());
    CHECK(I == Approx(c.F(phi).value));
    CHECK(eta * gd / p == Approx(c.G(phi).value));
    CHECK(c.G(phi).value == Approx(c.law().mu(I)));
    CHECK(c.f(phi).value * c.f(phi).value == Approx(c.G(phi).value * c.h(phi).value));
    // Inverses.
    CHECK(c.solid_fraction(p, gd) == Approx(phi).epsilon(1e-13));
    CHECK(c.solid_fraction_from_inertial_number(I) == Approx(phi).epsilon(1e-13));
  }
  // Divergence at phi_max, finite at phi_min.
  CHECK(c.pressure(0.83 - 1e-9, 1.0).value > 1e12 * c.pressure(0.75, 1.0).value);
  CHECK_THROWS_WITH(c.F(0.83), Catch::Contains("phi"));
  CHECK_THROWS_WITH(c.F(0.70), Catch::Contains("phi"));
  CHECK_THROWS_WITH(closure().pressure(0.8, -1.0), Catch::Contains("shear_rate"));
}

TEST_CASE("PhiClosure derivatives against finite differences", "[rheology]")
{
  Regularization reg;
  reg.eta_max = 50.0;
  reg.cap_form = CapForm::smooth;
  for (const PhiClosure& c : {closure(), closure(reg)})
    for (double phi : {0.755, 0.78, 0.82})
      for (double gd : {0.5, 10.0})
      {
        auto fd = [&](auto fn, double x) { return central_difference(fn, x, 1e-7); };
        CHECK(close(c.F(phi).derivative, fd([&](double x) { return c.F(x).value; }, phi), 1e-6));
        CHECK(close(c.G(phi).derivative, fd([&](double x) { return c.G(x).value; }, phi), 1e-6));
        CHECK(close(c.h(phi).derivative, fd([&](double x) { return c.h(x).value; }, phi), 1e-6));
        CHECK(close(c.f(phi).derivative, fd([&](double x) { return c.f(x).value; }, phi), 1e-6));
        const Value2 p = c.pressure(phi, gd);
        CHECK(close(p.d_a, fd([&](double x) { return c.pressure(x, gd).value; }, phi), 1e-6));
        CHECK(close(p.d_b, fd([&](double x) { return c.pressure(phi, x).value; }, gd), 1e-6));
        const Value2 e = c.viscosity(phi, gd);
        CHECK(close(e.d_a, fd([&](double x) { return c.viscosity(x, gd).value; }, phi), 1e-6));
        CHECK(close(e.d_b, fd([&](double x) { return c.viscosity(phi, x).value; }, gd), 1e-6));
      }
}
