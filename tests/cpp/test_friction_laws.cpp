#include <catch2/catch.hpp>

#include "core/error.h"
#include "finite_difference.h"
#include "rheology/friction_laws.h"
#include "rheology/well_posedness.h"

#include <cmath>
#include <vector>

using namespace granular::rheology;
using granular::core::InvalidArgument;
using granular::testing::central_difference;
using granular::testing::close;

namespace
{
const double deg = M_PI / 180.0;
// Glass beads, thesis Table 2.1 (Jop, Forterre & Pouliquen 2006).
MuI jop() { return MuI(std::tan(20.9 * deg), std::tan(32.76 * deg), 0.279); }

std::vector<double> log_space(double a, double b, int n)
{
  std::vector<double> v;
  for (int k = 0; k < n; ++k)
    v.push_back(a * std::pow(b / a, k / double(n - 1)));
  return v;
}

void check_law(const FrictionLaw& law, double I_lo, double I_hi)
{
  double prev = law.mu(0.0);
  CHECK(prev == Approx(law.mu_static()));
  for (double I : log_space(I_lo, I_hi, 60))
  {
    const double m = law.mu(I);
    CHECK(m > prev); // strictly increasing
    prev = m;
    CHECK(m < law.mu_sup());
    // Tolerances include the round-off of each operation: a central
    // difference carries ~eps |mu| / h, and inverting a flat mu(I) amplifies
    // the rounding of mu by 1/mu'.
    const double eps = 2.2e-16, h = 1e-6 * I;
    const double fd = central_difference([&](double x) { return law.mu(x); }, I);
    CHECK(close(law.dmu_dI(I), fd, 1e-6, 10.0 * eps * m / h));
    CHECK(close(law.inertial_number(m), I, 1e-12, 10.0 * eps * m / law.dmu_dI(I)));
  }
  CHECK(law.inertial_number(0.5 * law.mu_static()) == 0.0);
}
} // namespace

TEST_CASE("MuI: limits, monotonicity, derivative, inverse", "[rheology]")
{
  const MuI law = jop();
  check_law(law, 1e-8, 1e3);
  CHECK(law.mu(0.0) == Approx(std::tan(20.9 * deg)));
  CHECK(law.mu(1e12) == Approx(std::tan(32.76 * deg)).epsilon(1e-10));
  // I_0 is where mu is half-way between mu_s and mu_2.
  CHECK(law.mu(0.279) == Approx(0.5 * (law.mu_s() + law.mu_2())));
  CHECK_THROWS_AS(law.inertial_number(law.mu_2()), InvalidArgument);
  CHECK(law.mu_sup() == Approx(law.mu_2()));
}

TEST_CASE("MuI with mu_inf: unbounded, inverse beyond mu_2", "[rheology]")
{
  const MuI law(std::tan(20.9 * deg), std::tan(32.76 * deg), 0.279, 0.05);
  check_law(law, 1e-8, 1e4);
  CHECK(std::isinf(law.mu_sup()));
  const double I = law.inertial_number(law.mu_2() + 1.0);
  CHECK(law.mu(I) == Approx(law.mu_2() + 1.0).epsilon(1e-12));
}

TEST_CASE("MuI rejects invalid parameters by name", "[rheology]")
{
  CHECK_THROWS_WITH(MuI(0.5, 0.4, 0.3), Catch::Contains("mu_2"));
  CHECK_THROWS_WITH(MuI(0.5, 0.5, 0.3), Catch::Contains("mu_2"));
  CHECK_THROWS_WITH(MuI(-0.1, 0.4, 0.3), Catch::Contains("mu_s"));
  CHECK_THROWS_WITH(MuI(0.3, 0.4, 0.0), Catch::Contains("I_0"));
  CHECK_THROWS_WITH(MuI(0.3, 0.4, 0.1, -1.0), Catch::Contains("mu_inf"));
  CHECK_THROWS_WITH(MuI(0.3, NAN, 0.1), Catch::Contains("mu_2"));
}

TEST_CASE("LinearMuI", "[rheology]")
{
  const LinearMuI law(1.0, 2.0); // thesis Table 5.1
  check_law(law, 1e-8, 1e3);
  CHECK(law.mu(0.25) == Approx(1.5));
  CHECK_THROWS_WITH(LinearMuI(1.0, 0.0), Catch::Contains("b_mu"));
  CHECK_THROWS_WITH(LinearMuI(0.0, 1.0), Catch::Contains("mu_0"));
}

TEST_CASE("PartiallyRegularizedMuI: threshold, continuity, branches", "[rheology]")
{
  const PartiallyRegularizedMuI law(std::tan(20.9 * deg), std::tan(32.76 * deg), 0.279);
  CHECK(law.alpha() == 1.9);
  CHECK(law.base().mu_inf() == 0.05);
  const double I1 = law.threshold();
  // The threshold is the low-I root of the well-posedness indicator of the
  // extended law.
  CHECK(std::abs(ill_posedness_indicator(law.base(), I1)) < 1e-10);
  CHECK(ill_posedness_indicator(law.base(), 0.9 * I1) > 0.0);
  CHECK(ill_posedness_indicator(law.base(), 1.1 * I1) < 0.0);
  // Continuous at the threshold; the regularised branch below it.
  CHECK(law.mu(I1 * (1 - 1e-12)) == Approx(law.mu(I1)).epsilon(1e-9));
  CHECK(law.mu(0.5 * I1) == Approx(std::sqrt(1.9 / (law.log_A() - std::log(0.5 * I1)))));
  CHECK(law.mu(0.0) == 0.0);
  check_law(law, 1e-10, 1e3);
  CHECK(law.mu(2.0 * I1) == Approx(law.base().mu(2.0 * I1)));
  CHECK_THROWS_WITH(PartiallyRegularizedMuI(0.38, 0.64, 0.279, 0.05, 0.0), Catch::Contains("alpha"));
}
