#include <catch2/catch.hpp>

#include "finite_difference.h"
#include "rheology/monotone_cubic.h"
#include "rheology/wall_laws.h"

#include <cmath>

using namespace granular::rheology;
using granular::testing::central_difference;
using granular::testing::close;

TEST_CASE("Monotone cubic keeps monotone data monotone and interpolates", "[rheology]")
{
  const std::vector<double> x{0.0, 0.1, 0.2, 1.0, 3.0, 3.1, 10.0};
  const std::vector<double> y{0.0, 0.5, 0.52, 0.53, 0.9, 0.95, 1.0};
  const MonotoneCubic f(x, y);
  for (std::size_t i = 0; i < x.size(); ++i)
    CHECK(f(x[i]).value == Approx(y[i]));
  double prev = -1.0;
  for (double t = 0.0; t <= 10.0; t += 0.001)
  {
    const Value1 v = f(t);
    CHECK(v.value >= prev - 1e-15);
    CHECK(v.derivative >= -1e-12);
    prev = v.value;
  }
  for (double t : {0.05, 0.15, 0.6, 2.0, 3.05, 7.0})
    CHECK(close(f(t).derivative, central_difference([&](double s) { return f(s).value; }, t), 1e-5, 1e-9));
  CHECK(f(-1.0).value == 0.0);
  CHECK(f(20.0).value == 1.0);
}

TEST_CASE("Wall laws: values, limits, derivatives", "[rheology]")
{
  const ConstantWallFriction c(0.4);
  CHECK(c.friction(3.0, 0.1).value == 0.4);
  CHECK_FALSE(c.has_temperature());
  CHECK_THROWS(c.temperature(1.0));

  const SaturatingWallFriction s(3.0, 1.0, 5.0, 1.5, 1.4); // T Table 5.1 friction
  CHECK(s.friction(0.0, 0.0).value == 0.0);
  CHECK(s.friction(1e9, 0.0).value == Approx(3.0).epsilon(1e-6));
  CHECK(s.friction(1.0, 0.0).value == Approx(3.0 / 32.0));
  for (double v : {0.01, 0.5, 2.0, 40.0})
  {
    CHECK(close(s.friction(v, 0.0).d_a,
                central_difference([&](double x) { return s.friction(x, 0.0).value; }, v), 1e-6));
    CHECK(close(s.temperature(v).derivative,
                central_difference([&](double x) { return s.temperature(x).value; }, v), 1e-6));
  }
  CHECK(s.temperature(2.0).value == Approx(1.5 * std::pow(2.0, 1.4)));

  const GeneralizedWallLaw g(0.5, 0.0, 2.0, 1.0, 1.0, 1.0, 1.0);
  for (double x : {0.01, 0.3, 0.9, 0.999})
    for (double I : {0.0, 0.01, 0.5})
    {
      const double v = g.slip_velocity(x, I).value;
      const Value2 mu = g.friction(v, I);
      CHECK(mu.value == Approx(0.5 * x).epsilon(1e-12));
      CHECK(close(mu.d_a, central_difference([&](double s) { return g.friction(s, I).value; }, v), 1e-5));
      // Near x -> 1 g is steep and the finite difference is noisier.
      if (I > 0.0)
        CHECK(close(mu.d_b, central_difference([&](double s) { return g.friction(v, s).value; }, I),
                    x > 0.99 ? 1e-4 : 1e-5));
    }
  CHECK(g.friction(0.0, 0.1).value == 0.0);
  CHECK(g.friction(1e12, 0.1).value == Approx(0.5).epsilon(1e-9)); // saturates at mu_pw
  CHECK_THROWS_WITH(GeneralizedWallLaw(-1.0), Catch::Contains("mu_pw"));
}

TEST_CASE("Tabulated wall law through the origin", "[rheology]")
{
  const TabulatedWallLaw t({0.0, 0.01, 0.1, 1.0}, {0.0, 0.1, 0.25, 0.4}, {0.0, 1e-4, 5e-3, 0.3});
  CHECK(t.friction(0.1, 0.0).value == Approx(0.25));
  CHECK(t.has_temperature());
  CHECK(t.temperature(1.0).value == Approx(0.3));
  CHECK(t.friction(5.0, 0.0).value == Approx(0.4)); // constant beyond the table
  CHECK_THROWS_WITH(TabulatedWallLaw({0.0, 1.0}, {0.0, -0.1}), Catch::Contains("mu"));
}
