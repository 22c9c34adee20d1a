// Ergun's law against a worked value and its own inverse.
#include "rheology/ergun.h"

#include <catch2/catch.hpp>

using granular::rheology::ErgunLaw;

TEST_CASE("Ergun's law: worked value, inverse and regimes", "[ergun]")
{
  const ErgunLaw air(1.8e-5, 1.2, 1e-3);
  // A = 150 * 1.8e-5 * 0.36 / (0.064e-6), B = 1.75 * 1.2 * 0.6 / (0.064e-3).
  REQUIRE(air.viscous_coefficient(0.4) == Approx(15187.5).epsilon(1e-14));
  REQUIRE(air.inertial_coefficient(0.4) == Approx(19687.5).epsilon(1e-14));
  REQUIRE(air.pressure_gradient(0.1, 0.4).value == Approx(1715.625).epsilon(1e-14));
  for (double G : {1e-8, 1.0, 1715.625, 1e6, 1e12})
  {
    const double U = air.superficial_velocity(G, 0.4).value;
    REQUIRE(air.pressure_gradient(U, 0.4).value == Approx(G).epsilon(1e-12));
  }
  REQUIRE(air.regime(1e-6, 0.4) == "viscous");
  REQUIRE(air.regime(10.0, 0.4) == "inertial");
  REQUIRE_THROWS_AS(air.pressure_gradient(0.1, 0.0), granular::core::InvalidArgument);
}
