// Forward-mode dual numbers (core/dual.h): each operation's derivative
// against closed forms, and the generalised-Newtonian viscosities' (one
// templated law for value and derivatives) against central differences.
#include "core/dual.h"
#include "core/error.h"
#include "rheology/friction_laws.h"
#include "rheology/generalized_newtonian.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

using granular::core::Dual;

TEST_CASE("dual numbers differentiate each operation exactly", "[dual]")
{
  using D = Dual<2>;
  const D x = D::variable(0.7, 0), y = D::variable(1.9, 1);
  const D f = x * y + exp(x) / y - log(y) * sqrt(x) + pow(y, 2.5) - 3.0 / x + hypot(x, y);
  const double fx = 1.9 + std::exp(0.7) / 1.9 - std::log(1.9) * 0.5 / std::sqrt(0.7) + 3.0 / (0.7 * 0.7) +
                    0.7 / std::hypot(0.7, 1.9);
  const double fy = 0.7 - std::exp(0.7) / (1.9 * 1.9) - std::sqrt(0.7) / 1.9 + 2.5 * std::pow(1.9, 1.5) +
                    1.9 / std::hypot(0.7, 1.9);
  CHECK(f.d[0] == Approx(fx).epsilon(1e-14));
  CHECK(f.d[1] == Approx(fy).epsilon(1e-14));
  // max/min/abs follow the branch their values take.
  CHECK(granular::core::max_of(x, y).d[1] == 1.0);
  CHECK(granular::core::min_of(x, 0.5).d[0] == 0.0);
  CHECK(abs(-x).d[0] == 1.0);
  // The chain rule for a law known by value and slope.
  CHECK(granular::core::apply(x, 2.0, 3.0).d[0] == 3.0);
}

TEST_CASE("generalised-Newtonian viscosities carry their exact derivatives", "[dual]")
{
  using granular::rheology::GeneralizedNewtonian;
  using D = Dual<2>;
  GeneralizedNewtonian laws[4];
  laws[0].kind = GeneralizedNewtonian::Kind::newtonian;
  laws[1].kind = GeneralizedNewtonian::Kind::bingham, laws[1].yield_stress = 2.0,
  laws[1].shear_rate_min = 0.1;
  laws[2].kind = GeneralizedNewtonian::Kind::herschel_bulkley, laws[2].yield_stress = 1.0,
  laws[2].exponent = 0.6, laws[2].consistency = 1.5, laws[2].shear_rate_min = 0.1;
  laws[3].kind = GeneralizedNewtonian::Kind::mu_i, laws[3].d = 1e-3, laws[3].rho_p = 2500.0,
  laws[3].shear_rate_min = 0.1, laws[3].viscosity_max = 50.0;
  laws[3].law = std::make_shared<granular::rheology::MuI>(0.38, 0.64, 0.28);
  for (const GeneralizedNewtonian& law : laws)
  {
    const double gd = 3.0, p = 200.0, h = 1e-5;
    const D eta = law(D::variable(gd, 0), D::variable(p, 1));
    CHECK(eta.v == Approx(law(gd, p)).epsilon(1e-15));
    CHECK(eta.d[0] == Approx((law(gd + h, p) - law(gd - h, p)) / (2 * h)).epsilon(1e-7).margin(1e-12));
    CHECK(eta.d[1] == Approx((law(gd, p + h) - law(gd, p - h)) / (2 * h)).epsilon(1e-7).margin(1e-12));
  }
}

TEST_CASE("The viscosity floor is added to the law and alone where mu(I) has no pressure", "[dual]")
{
  using granular::rheology::GeneralizedNewtonian;
  GeneralizedNewtonian law;
  law.kind = GeneralizedNewtonian::Kind::mu_i, law.d = 1e-3, law.rho_p = 1500.0, law.shear_rate_min = 0.1;
  law.viscosity_max = 50.0;
  law.law = std::make_shared<granular::rheology::MuI>(0.38, 0.64, 0.28);
  const double without = law(3.0, 200.0);
  law.viscosity_min = 0.02;
  CHECK(law(3.0, 200.0) == Approx(without + 0.02).epsilon(1e-15));
  CHECK(law(3.0, 0.0) == 0.02);
  CHECK(law(3.0, -5.0) == 0.02);
  CHECK_NOTHROW(law.validate());
  law.viscosity_min = 60.0; // not below the cap
  CHECK_THROWS_AS(law.validate(), granular::core::InvalidArgument);
  law.viscosity_min = -1.0;
  CHECK_THROWS_AS(law.validate(), granular::core::InvalidArgument);
  // The smoothed positive part of p: mu(I) at p_+ = (p + sqrt(p^2 + s^2)) / 2,
  // smooth through p = 0 and exact derivatives there too.
  law.viscosity_min = 0.02, law.pressure_smoothing = 4.0;
  const double pp = 0.5 * (-3.0 + std::sqrt(9.0 + 16.0));
  GeneralizedNewtonian plain = law;
  plain.pressure_smoothing = 0.0;
  CHECK(law(3.0, -3.0) == Approx(plain(3.0, pp)).epsilon(1e-14));
  const Dual<2> eta = law(Dual<2>::variable(3.0, 0), Dual<2>::variable(0.0, 1));
  const double h = 1e-6;
  CHECK(eta.d[1] == Approx((law(3.0, h) - law(3.0, -h)) / (2 * h)).epsilon(1e-7));
  law.pressure_smoothing = -1.0;
  CHECK_THROWS_AS(law.validate(), granular::core::InvalidArgument);
}
