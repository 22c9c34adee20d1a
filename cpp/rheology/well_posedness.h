// Linear well-posedness of incompressible mu(I) flow (Barker, Schaeffer,
// Bohorquez & Gray, J. Fluid Mech. 779, 2015; MODELS 2.8). With
// nu = I mu'(I) / mu(I), the equations are ill posed where
//   Q(I) = 4 nu^2 - 4 nu + mu^2 (1 - nu/2)^2 > 0
// and well posed where Q(I) < 0. Q(0) = mu(0)^2, so any law with a yield
// stress is ill posed at small enough I.
#pragma once

#include "rheology/friction_laws.h"

#include <utility>
#include <vector>

namespace granular::rheology
{

/// Q(I) above; negative where the equations are well posed. I > 0.
double ill_posedness_indicator(const FrictionLaw& law, double I);

/// True where Q(I) < 0. I = 0 (no deformation) is reported as not well posed.
bool is_well_posed(const FrictionLaw& law, double I);

/// The intervals of I in (I_lo, I_hi) on which the law is well posed, found by
/// scanning `samples` log-spaced points and refining each sign change of Q by
/// bisection to relative precision 1e-13. An interval that is open at I_lo
/// (well posed at the first sample) starts at 0; one open at I_hi ends at
/// infinity.
std::vector<std::pair<double, double>> well_posed_intervals(const FrictionLaw& law, double I_lo = 1e-12,
                                                            double I_hi = 1e4, int samples = 4000);

} // namespace granular::rheology
