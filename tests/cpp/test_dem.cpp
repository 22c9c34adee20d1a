#include <catch2/catch.hpp>

#include "core/error.h"
#include "dem_stochastic/force_distribution.h"
#include "dem_stochastic/wall_model.h"

#include <cmath>
#include <memory>
#include <vector>

using namespace granular::dem;
using granular::core::InvalidArgument;

namespace
{
// Composite Simpson integral of f over [0, hi].
template <class F>
double integrate(F&& f, double hi, int n = 20000)
{
  const double h = hi / n;
  double s = f(0.0) + f(hi);
  for (int i = 1; i < n; ++i)
    s += (i % 2 ? 4.0 : 2.0) * f(i * h);
  return s * h / 3.0;
}

void check_distribution(const ForceDistribution& d, double hi)
{
  INFO(d.name());
  CHECK(integrate([&](double f) { return d.pdf(f); }, hi) == Approx(1.0).epsilon(1e-7));
  CHECK(integrate([&](double f) { return f * d.pdf(f); }, hi) == Approx(1.0).epsilon(1e-7));
  for (double u : {1e-6, 0.01, 0.3, 0.5, 0.77, 0.99, 1 - 1e-9})
    CHECK(d.cdf(d.quantile(u)) == Approx(u).epsilon(1e-9));
  CHECK(d.cdf(0.0) == 0.0);
  CHECK(d.cdf(hi) == Approx(1.0).epsilon(1e-12));
}
} // namespace

TEST_CASE("Force distributions: normalised, mean 1, quantile inverts CDF", "[dem]")
{
  const MuethDistribution mueth;
  // The printed density integrates to 0.989 ("mean close to 1").
  CHECK(mueth.raw_normalisation() == Approx(0.98916).epsilon(1e-4));
  check_distribution(mueth, 60.0);
  check_distribution(MuethDistribution(3.0, 0.15, 1.5), 60.0);
  check_distribution(MuethDistribution(3.0, 0.75, 3.0), 60.0);
  check_distribution(HalfGaussianDistribution(), 12.0);
  check_distribution(ExponentialDistribution(), 60.0);
  // Triangle density on [0, 2]: mean 2/3 before rescaling.
  check_distribution(TabulatedDistribution({0.0, 1.0, 2.0}, {0.0, 1.0, 0.0}), 4.0);
  // The fast sampling quantile agrees with the exact inverse.
  for (double u = 1e-7; u < 1.0; u += 0.0173)
    CHECK(mueth.quantile(u) == Approx(mueth.quantile_exact(u)).epsilon(1e-10));
  CHECK_THROWS_WITH(MuethDistribution(3.0, 1.0, 1.5), Catch::Contains("b = 1"));
  CHECK_THROWS_WITH(MuethDistribution(3.0, 0.75, -1.0), Catch::Contains("beta"));
  CHECK_THROWS_WITH(TabulatedDistribution({0.0, 0.0}, {1.0, 1.0}), Catch::Contains("increasing"));
  CHECK_THROWS_WITH(mueth.quantile(1.0), Catch::Contains("u = 1"));
}

TEST_CASE("Empirical distribution has mean 1 and inverts its CDF", "[dem]")
{
  std::vector<double> s;
  for (int i = 0; i < 1001; ++i)
    s.push_back(2.0 * i / 1000.0); // uniform on [0, 2]
  const EmpiricalDistribution d(s);
  CHECK(d.quantile(0.5) == Approx(1.0));
  CHECK(d.cdf(d.quantile(0.3)) == Approx(0.3));
}

TEST_CASE("Constant normal force: no slip below T' = 1, uniform acceleration above", "[dem]")
{
  const StochasticWallModel w(std::make_shared<ExponentialDistribution>());
  const std::vector<double> ones(101, 1.0);
  for (double T : {0.1, 0.5, 0.999, 1.0})
  {
    const PathResult r = w.integrate_path(T, ones);
    CHECK(r.totals.V == 0.0);
    CHECK(r.totals.stuck == Approx(100.0));
    CHECK(r.V_end == 0.0);
  }
  const PathResult r = w.integrate_path(1.5, ones);
  CHECK(r.V_end == Approx(0.5 * 100.0));
  CHECK(r.totals.V == Approx(0.5 * 0.5 * 100.0 * 100.0)); // int (T-1) t dt
}

TEST_CASE("Exact segments: stick and slip transitions in closed form", "[dem]")
{
  const StochasticWallModel w(std::make_shared<ExponentialDistribution>());
  // P rises from 0 to 2 over one interval with T = 1: slides from rest while
  // P < 1, decelerates after, stops where V returns to zero at t = 1 (the
  // symmetric point): V(t) = t - t^2, so int V = 1/2 - 1/3 = 1/6.
  const PathResult r = w.integrate_path(1.0, {0.0, 2.0});
  CHECK(r.V_end == Approx(0.0).margin(1e-15));
  CHECK(r.totals.V == Approx(1.0 / 6.0));
  CHECK(r.totals.impulse == Approx(0.0).margin(1e-15));
  // Static friction r = 2: P falling from 1 to 0 with T = 0.3 frees the
  // grain where 2 P = 0.3, i.e. at t = 0.85.
  const StochasticWallModel ws(std::make_shared<ExponentialDistribution>(), 2.0, 1.0);
  const PathResult s = ws.integrate_path(0.3, {1.0, 0.0});
  CHECK(s.totals.stuck == Approx(0.85));
  // Freed by a falling force (r = 1): stuck until P = T at t = 0.8, then
  // V = 0.75 (t - 0.8)^2, whose integral to t = 1 is 0.25 * 0.2^3. Round-off
  // at the release point must not stick the grain again.
  const PathResult f = w.integrate_path(0.3, {1.5, 0.0});
  CHECK(f.totals.stuck == Approx(0.8));
  CHECK(f.totals.V == Approx(0.25 * 0.008));
  CHECK(f.V_end == Approx(0.75 * 0.04));
  CHECK(f.totals.events == 1);
  CHECK_THROWS_WITH(StochasticWallModel(std::make_shared<ExponentialDistribution>(), 0.5, 1.0),
                    Catch::Contains("static_ratio"));
}

TEST_CASE("Impulse bookkeeping and non-negative velocity on random paths", "[dem]")
{
  auto dist = std::make_shared<MuethDistribution>();
  for (double r_static : {1.0, 1.3})
    for (double k : {0.5, 1.0, 2.0})
    {
      const StochasticWallModel w(dist, r_static, k);
      Random rng(7, 3);
      Eigen::ArrayXd nodes(20001);
      dist->sample(rng, nodes);
      const std::vector<double> v(nodes.data(), nodes.data() + nodes.size());
      for (double T : {0.2, 0.6, 0.95})
      {
        const PathResult p = w.integrate_path(T, v, 0.0);
        CHECK(p.totals.V >= 0.0);
        CHECK(p.totals.V2 >= 0.0);
        // Net force integrated over the sliding time equals the change of V.
        CHECK(p.totals.impulse == Approx(p.V_end).margin(1e-9 * (1.0 + p.totals.V / p.totals.time)));
        CHECK(p.totals.time == Approx(20000 * k));
      }
    }
}

TEST_CASE("Ensemble runs: reproducible, monotone in T', vanishing as T' -> 0", "[dem]")
{
  const StochasticWallModel w(std::make_shared<MuethDistribution>());
  const RunStatistics a = w.run(0.5, 2000.0, 16, 8, 20.0, 42, 1);
  const RunStatistics b = w.run(0.5, 2000.0, 16, 8, 20.0, 42, 1);
  CHECK(a.V_mean == b.V_mean);
  CHECK(a.V_var == b.V_var);
  const RunStatistics c = w.run(0.5, 2000.0, 16, 8, 20.0, 42, 2);
  CHECK(a.V_mean != c.V_mean); // another stream
  CHECK(std::abs(a.V_mean - c.V_mean) < 5.0 * std::hypot(a.V_mean_err, c.V_mean_err));
  double prev = 0.0;
  for (double T : {0.02, 0.1, 0.3, 0.5, 0.7, 0.9})
  {
    const RunStatistics s = w.run(T, 4000.0, 16, 8, 20.0, 1, 0);
    CHECK(s.V_mean > prev);
    if (T >= 0.1) // below, slip events are rare and the error larger
      CHECK(s.V_mean_err < 0.1 * s.V_mean);
    CHECK(s.stick_fraction > 0.0);
    CHECK(s.stick_fraction < 1.0);
    prev = s.V_mean;
  }
  CHECK(w.run(0.02, 4000.0, 16, 8, 20.0, 1, 0).V_mean < 1e-4);
  CHECK_THROWS_WITH(w.run(1.0, 10.0, 1, 2, 0.0, 0, 0), Catch::Contains("T_prime"));
  CHECK_THROWS_WITH(w.run(0.5, 10.0, 0, 2, 0.0, 0, 0), Catch::Contains("grains"));
}

TEST_CASE("Ensemble runs refuse counts that cannot be stored or run", "[dem]")
{
  // grains x blocks beyond 2^31 overflowed an int and allocated a negative
  // size; a duration of 1e30 was cast to an integer out of range.
  const StochasticWallModel w(std::make_shared<ExponentialDistribution>());
  CHECK_THROWS_WITH(w.run(0.5, 100.0, 8, 268435457, 0.0, 1, 0),
                    Catch::Contains("grains * blocks = 2147483656"));
  CHECK_THROWS_WITH(w.run(0.5, 1e30, 8, 16, 0.0, 1, 0), Catch::Contains("duration = 1e+30"));
  CHECK_THROWS_WITH(w.run(0.5, 10.0, 8, 16, 1e300, 1, 0), Catch::Contains("force segments"));
  const RunStatistics st = w.run(0.5, 64.0, 4, 16, 0.0, 1, 0);
  CHECK(st.samples == 64);
  CHECK(st.segments == 4 * 16 * 4);
}
