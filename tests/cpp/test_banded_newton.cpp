#include <catch2/catch.hpp>

#include "core/error.h"
#include "fv/banded_newton.h"
#include "fv/grid1d.h"

#include <cmath>
#include <vector>

using namespace granular::fv;

namespace
{
// -u'' - lambda exp(u) = f on (0, 1), u(0) = u(1) = 0, second-order finite
// differences; f manufactured so that u = sin(pi x) solves the continuous
// problem (lambda = 1).
double solve_bratu(int n, double lambda, bool manufactured, std::vector<double>* out = nullptr)
{
  const double h = 1.0 / (n + 1);
  auto residual = [=](const double* u, double* f) {
    for (int i = 0; i < n; ++i)
    {
      const double x = (i + 1) * h;
      const double left = i > 0 ? u[i - 1] : 0.0, right = i + 1 < n ? u[i + 1] : 0.0;
      const double src =
          manufactured ? M_PI * M_PI * std::sin(M_PI * x) - lambda * std::exp(std::sin(M_PI * x)) : 0.0;
      f[i] = -(left - 2.0 * u[i] + right) / (h * h) - lambda * std::exp(u[i]) - src;
    }
    return 0;
  };
  BandedNewton newton(n, 1, 1, residual);
  std::vector<double> u(n, 0.0);
  newton.solve(u);
  if (out)
    *out = u;
  double err = 0.0;
  for (int i = 0; i < n; ++i)
    err = std::max(err, std::abs(u[i] - std::sin(M_PI * (i + 1) * h)));
  return err;
}
} // namespace

TEST_CASE("Banded Newton: manufactured solution at second order", "[fv]")
{
  const double e1 = solve_bratu(50, 1.0, true), e2 = solve_bratu(100, 1.0, true),
               e3 = solve_bratu(200, 1.0, true);
  const double order = std::log2(e2 / e3);
  CHECK(order == Approx(2.0).margin(0.05));
  CHECK(e1 > e2);
  CHECK(e3 < 1e-4);
}

TEST_CASE("Banded Newton: failure says why and keeps the last iterate", "[fv]")
{
  // Bratu has no solution for lambda > 3.51: Newton must fail, not return.
  const int n = 100;
  const double h = 1.0 / (n + 1), lambda = 5.0;
  auto residual = [=](const double* u, double* f) {
    for (int i = 0; i < n; ++i)
    {
      const double left = i > 0 ? u[i - 1] : 0.0, right = i + 1 < n ? u[i + 1] : 0.0;
      f[i] = -(left - 2.0 * u[i] + right) / (h * h) - lambda * std::exp(u[i]);
    }
    return 0;
  };
  NewtonOptions opt;
  opt.max_iterations = 50;
  BandedNewton newton(n, 1, 1, residual, opt);
  std::vector<double> u(n, 0.0);
  try
  {
    newton.solve(u);
    FAIL("no exception");
  }
  catch (const granular::core::SolverError& e)
  {
    const std::string msg = e.what();
    CHECK(msg.find("Newton (KINSOL) failed") != std::string::npos);
    CHECK(msg.find("iterations") != std::string::npos);
    CHECK(msg.find("largest residual") != std::string::npos);
  }
  bool moved = false;
  for (double v : u)
    moved = moved || v != 0.0;
  CHECK(moved); // the last iterate, not the initial guess
  CHECK_THROWS_WITH(BandedNewton(0, 0, 0, residual), Catch::Contains("n = 0"));
}

TEST_CASE("Graded grids", "[fv]")
{
  for (Cluster c : {Cluster::none, Cluster::start, Cluster::end, Cluster::both})
  {
    const Grid1D g = graded_grid(2.0, 40, c, 2.0);
    CHECK(g.faces.front() == 0.0);
    CHECK(g.faces.back() == 2.0);
    for (std::size_t i = 1; i < g.faces.size(); ++i)
      CHECK(g.faces[i] > g.faces[i - 1]);
  }
  const Grid1D e = graded_grid(1.0, 40, Cluster::end, 2.0);
  CHECK(e.faces[40] - e.faces[39] < 0.2 * (e.faces[1] - e.faces[0]));
  CHECK_THROWS_WITH(graded_grid(-1.0, 10, Cluster::none, 0.0), Catch::Contains("length"));
}
