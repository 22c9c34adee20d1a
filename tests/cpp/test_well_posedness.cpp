#include <catch2/catch.hpp>

#include "rheology/friction_laws.h"
#include "rheology/well_posedness.h"

#include <cmath>

using namespace granular::rheology;

namespace
{
const double deg = M_PI / 180.0;
}

TEST_CASE("Well-posed window of Jop's glass-bead mu(I)", "[rheology]")
{
  const MuI law(std::tan(20.9 * deg), std::tan(32.76 * deg), 0.279);
  const auto w = well_posed_intervals(law);
  REQUIRE(w.size() == 1);
  const double lo = w[0].first, hi = w[0].second;
  // A bounded window: ill posed at small and at large I (Barker et al. 2015).
  CHECK(lo > 0.0);
  CHECK(std::isfinite(hi));
  CHECK(lo < 0.279);
  CHECK(hi > 0.279);
  // Edges are roots of Q; inside negative, outside positive.
  CHECK(std::abs(ill_posedness_indicator(law, lo)) < 1e-10);
  CHECK(std::abs(ill_posedness_indicator(law, hi)) < 1e-10);
  CHECK(is_well_posed(law, std::sqrt(lo * hi)));
  CHECK_FALSE(is_well_posed(law, 0.5 * lo));
  CHECK_FALSE(is_well_posed(law, 2.0 * hi));
  CHECK_FALSE(is_well_posed(law, 0.0));
  // Q(0+) = mu_s^2 > 0: the yield stress makes small I ill posed.
  CHECK(ill_posedness_indicator(law, 1e-14) == Approx(law.mu_s() * law.mu_s()).epsilon(1e-6));
}

TEST_CASE("Partial regularisation is well posed down to I -> 0", "[rheology]")
{
  const PartiallyRegularizedMuI law(std::tan(20.9 * deg), std::tan(32.76 * deg), 0.279);
  const auto w = well_posed_intervals(law, 1e-12, 1e4);
  REQUIRE(w.size() == 1);
  CHECK(w[0].first == 0.0);
  // The mu_inf extension pushes the high-I limit far beyond plain mu(I)'s.
  const MuI plain(std::tan(20.9 * deg), std::tan(32.76 * deg), 0.279);
  const auto wp = well_posed_intervals(plain);
  CHECK(w[0].second > 10.0 * wp[0].second);
  for (double I = 1e-12; I < law.threshold(); I *= 3.0)
    CHECK(is_well_posed(law, I));
}
