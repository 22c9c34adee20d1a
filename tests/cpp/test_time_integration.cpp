// The banded IDA integrator and the pseudo-transient steady solver against
// closed forms.
#include "core/error.h"
#include "fv/banded_ida.h"
#include "fv/pseudo_transient.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

using namespace granular;

TEST_CASE("BandedIDA integrates decoupled decay to its closed form", "[ida]")
{
  // y_i' = -k_i y_i, written as residuals with a diagonal mass (2 y_i').
  const int n = 5;
  auto F = [&](double, const double* y, const double* yp, double* r) {
    for (int i = 0; i < n; ++i)
      r[i] = 2.0 * yp[i] + 2.0 * (i + 1) * y[i];
    return 0;
  };
  for (bool diagonal : {true, false})
  {
    fv::TimeIntegrationOptions opt;
    opt.relative_tolerance = 1e-9;
    opt.absolute_tolerance = 1e-14;
    opt.diagonal_mass = diagonal;
    fv::BandedIDA ida(n, 1, 1, F, opt);
    std::vector<double> y(n, 1.0);
    std::vector<double> seen;
    fv::TimeIntegrationStatistics st;
    const double t = ida.integrate(
        0.0, y, {0.5, 1.0, 2.0},
        [&](double tt, const double* yy, const double*) {
          seen.push_back(yy[0] - std::exp(-tt));
          return true;
        },
        &st);
    REQUIRE(t == Approx(2.0));
    REQUIRE(seen.size() == 3);
    for (double e : seen)
      REQUIRE(std::abs(e) < 1e-7);
    for (int i = 0; i < n; ++i)
      REQUIRE(y[i] == Approx(std::exp(-2.0 * (i + 1))).epsilon(1e-6).margin(1e-12));
    REQUIRE(st.steps > 10);
  }
}

TEST_CASE("BandedIDA stops where the monitor says and keeps the state", "[ida]")
{
  auto F = [](double, const double* y, const double* yp, double* r) {
    r[0] = yp[0] - y[0]; // growth: y = e^t
    return 0;
  };
  fv::TimeIntegrationOptions opt;
  opt.diagonal_mass = true;
  fv::BandedIDA ida(1, 0, 0, F, opt);
  std::vector<double> y{1.0};
  std::vector<double> times;
  for (int k = 1; k <= 10; ++k)
    times.push_back(k);
  const double t =
      ida.integrate(0.0, y, times, [](double, const double* yy, const double*) { return yy[0] < 100.0; });
  REQUIRE(t == Approx(5.0)); // e^5 > 100 first at t = 5
  REQUIRE(y[0] == Approx(std::exp(5.0)).epsilon(1e-4));
}

TEST_CASE("BandedIDA failure raises with the time reached", "[ida]")
{
  // y' = y^2 blows up at t = 1: the residual refuses |y| > 1e6.
  auto F = [](double, const double* y, const double* yp, double* r) {
    if (std::abs(y[0]) > 1e6)
      return 1;
    r[0] = yp[0] - y[0] * y[0];
    return 0;
  };
  fv::TimeIntegrationOptions opt;
  opt.diagonal_mass = true;
  fv::BandedIDA ida(1, 0, 0, F, opt);
  std::vector<double> y{1.0};
  REQUIRE_THROWS_AS(ida.integrate(0.0, y, {2.0}, nullptr), core::SolverError);
  REQUIRE(y[0] > 1e3); // the last accepted state, close to the blow-up
  REQUIRE_THROWS_AS(ida.integrate(0.0, y, {1.0, 0.5}, nullptr), core::InvalidArgument);
}

TEST_CASE("solve_steady falls back on pseudo-transient continuation", "[steady]")
{
  // f = -(x^3 - 2x + 2) per unknown, root -1.7692923542386314, from x = 0:
  // Newton cycles between 0 and 1 and its line search stalls in the local
  // minimum of |f| at x = sqrt(2/3); the pseudo-time march x' = f runs
  // down to the root.
  const double root = -1.7692923542386314;
  const int n = 3;
  auto F = [&](const double* x, double* f, const double* x_old, double dt) {
    for (int i = 0; i < n; ++i)
    {
      f[i] = -(x[i] * x[i] * x[i] - 2.0 * x[i] + 2.0);
      if (x_old)
        f[i] -= (x[i] - x_old[i]) / dt;
    }
    return 0;
  };
  std::vector<double> x(n, 0.0);
  fv::NewtonOptions opt;
  std::vector<double> direct = x;
  REQUIRE_THROWS_AS(fv::BandedNewton(
                        n, 0, 0, [&](const double* a, double* f) { return F(a, f, nullptr, 0.0); }, opt)
                        .solve(direct),
                    core::SolverError);
  const fv::SteadySolveStatistics st = fv::solve_steady(n, 0, 0, F, x, opt, 1.0, "cubic");
  for (double v : x)
    REQUIRE(v == Approx(root).epsilon(1e-10)); // |f| < 1e-10, f' = 7.4
  REQUIRE(st.continuation_steps > 0);
}
