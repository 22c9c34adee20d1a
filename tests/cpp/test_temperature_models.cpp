#include <catch2/catch.hpp>

#include "core/error.h"
#include "finite_difference.h"
#include "rheology/temperature_model.h"
#include "rheology/yield_stress.h"

#include <cmath>
#include <memory>

using namespace granular::rheology;
using granular::core::InvalidArgument;
using granular::testing::central_difference;
using granular::testing::close;

namespace
{
// Thesis Table 3.1 (converging-hopper silo).
EyringTemperatureModel table_3_1(CapForm form)
{
  Regularization reg;
  reg.eta_max = 1e6 * 1000.0 * 9e-6;
  reg.cap_form = form;
  return EyringTemperatureModel(1000.0, 3e-3, 1.0, 1.0, 10.0, 0.3, reg);
}
} // namespace

TEST_CASE("Eyring viscosity: formula, limits, no overflow", "[rheology]")
{
  for (CapForm form : {CapForm::hard, CapForm::smooth})
  {
    const auto m = table_3_1(form);
    const double hot = 1000.0 * 9e-6 * 1.0;
    const double eta_max = m.regularization().eta_max;
    if (form == CapForm::hard)
      CHECK(m.viscosity(20.0).value == Approx(hot * std::exp(0.5)));
    CHECK(m.viscosity(1e9).value == Approx(hot).epsilon(1e-6));
    for (double theta : {1e-3, 1e-30, 1e-300, 4.9e-324})
    {
      const Value2 e = m.viscosity(theta);
      CHECK(e.value == Approx(eta_max));
      CHECK(std::isfinite(e.d_a));
    }
    CHECK(m.conductivity().value == Approx(1000.0 * 9e-6 * 1.0));
    CHECK_THROWS_WITH(m.viscosity(0.0), Catch::Contains("theta"));
    CHECK_THROWS_WITH(m.viscosity(-1.0), Catch::Contains("theta"));
    for (double theta : {0.8, 2.0, 10.0, 100.0})
    {
      const Value2 e = m.viscosity(theta, 900.0);
      CHECK(close(e.d_a, central_difference([&](double x) { return m.viscosity(x, 900.0).value; }, theta),
                  1e-6));
      CHECK(close(e.d_b, central_difference([&](double x) { return m.viscosity(theta, x).value; }, 900.0),
                  1e-6));
      CHECK(m.temperature(e.value, 900.0) == Approx(theta).epsilon(1e-9));
      for (double gd : {1e-3, 0.5, 30.0})
      {
        const double p = 200.0;
        const Value3 q = m.energy_source(gd, p, theta);
        CHECK(q.value == Approx(m.viscosity(theta).value * gd * gd - 0.3 * p * gd));
        CHECK(close(q.d_a,
                    central_difference([&](double x) { return m.energy_source(x, p, theta).value; }, gd),
                    1e-6, 1e-9));
        CHECK(close(q.d_b,
                    central_difference([&](double x) { return m.energy_source(gd, x, theta).value; }, p),
                    1e-6, 1e-12));
        CHECK(close(q.d_c,
                    central_difference([&](double x) { return m.energy_source(gd, p, x).value; }, theta),
                    1e-5, 1e-12));
      }
    }
  }
  Regularization none;
  CHECK_THROWS_WITH(EyringTemperatureModel(1000.0, 3e-3, 1.0, 1.0, 10.0, 0.3, none),
                    Catch::Contains("eta_max"));
  Regularization reg;
  reg.eta_max = 1.0;
  CHECK_THROWS_WITH(EyringTemperatureModel(1000.0, -3e-3, 1.0, 1.0, 10.0, 0.3, reg),
                    Catch::Contains("d = -0.003"));
}

TEST_CASE("Temperature functions", "[rheology]")
{
  const double g = 9.81, d = 1e-3;
  // DEM fit: eta_0 f(T) = 10 (T/(g d))^-1.75.
  const PowerLawTemperatureFunction dem(10.0, 1.75, g * d);
  CHECK(dem.value(g * d) == Approx(10.0));
  CHECK(dem.value(2.0 * g * d) == Approx(10.0 * std::pow(2.0, -1.75)));
  const BagnoldTemperatureFunction bag(1e-3, 2.0);
  CHECK(bag.value(1e6) == Approx(1.0)); // Bagnold limit
  CHECK(bag.value(1e-9) > 1e10);        // diverges as T -> 0
  for (double T : {1e-5, 1e-3, 0.1})
  {
    CHECK(close(dem.derivative(T), central_difference([&](double x) { return dem.value(x); }, T), 1e-6));
    CHECK(close(bag.derivative(T), central_difference([&](double x) { return bag.value(x); }, T), 1e-6));
  }
  CHECK_THROWS_WITH(dem.value(0.0), Catch::Contains("T"));
  CHECK_THROWS_WITH(PowerLawTemperatureFunction(10.0, -1.0, 1.0), Catch::Contains("exponent"));
}

TEST_CASE("Yield-stress model: stress, viscosity, derivatives, inverse", "[rheology]")
{
  const double g = 9.81, d = 1e-3;
  auto f = std::make_shared<PowerLawTemperatureFunction>(10.0, 1.75, g * d);
  const YieldStressModel raw(0.37, 0.45, 2500.0, d, 1.0, 1.0, f);
  const double p = 300.0, T = 2e-3, gd = 15.0;
  const Value3 tau = raw.shear_stress(p, gd, T);
  CHECK(tau.value == Approx(0.37 * p + 2500.0 * d * d * f->value(T) * gd * gd));
  CHECK(raw.viscosity(p, gd, T).value * gd == Approx(tau.value));
  CHECK(raw.shear_rate(tau.value, p, T) == Approx(gd).epsilon(1e-12));
  CHECK(raw.shear_rate(0.3 * p, p, T) == 0.0);
  CHECK_THROWS_AS(raw.viscosity(p, 0.0, T), InvalidArgument);
  CHECK_THROWS_WITH(YieldStressModel(0.37, 0.30, 2500.0, d, 1.0, 1.0, f), Catch::Contains("mu ="));

  Regularization reg;
  reg.gd_min = 0.05;
  reg.eta_max = 1e5;
  reg.cap_form = CapForm::smooth;
  const YieldStressModel regularised(0.37, 0.45, 2500.0, d, 1.0, 1.0, f, reg);
  for (const YieldStressModel* m : {&raw, &regularised})
  {
    for (double s : {0.2, 15.0})
    {
      const Value3 e = m->viscosity(p, s, T);
      CHECK(close(e.d_a, central_difference([&](double x) { return m->viscosity(x, s, T).value; }, p), 1e-6));
      CHECK(close(e.d_b, central_difference([&](double x) { return m->viscosity(p, x, T).value; }, s), 1e-6));
      CHECK(close(e.d_c, central_difference([&](double x) { return m->viscosity(p, s, x).value; }, T), 1e-6));
      const Value3 q = m->energy_source(p, s, T);
      CHECK(close(q.d_a, central_difference([&](double x) { return m->energy_source(x, s, T).value; }, p),
                  1e-6, 1e-9));
      CHECK(close(q.d_b, central_difference([&](double x) { return m->energy_source(p, x, T).value; }, s),
                  1e-6, 1e-9));
      CHECK(close(q.d_c, central_difference([&](double x) { return m->energy_source(p, s, x).value; }, T),
                  1e-6, 1e-9));
      const Value1 k = m->conductivity(s);
      CHECK(close(k.derivative, central_difference([&](double x) { return m->conductivity(x).value; }, s),
                  1e-6));
    }
  }
  CHECK(regularised.viscosity(p, 0.0, T).value < reg.eta_max);
  CHECK(regularised.conductivity(0.0).value > 0.0);
}
