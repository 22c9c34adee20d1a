// Binding of the shear-cell depth profile with the granular-temperature
// model (granular::fv).
#include "fv/temperature_shear_cell.h"

#include "conversions.h"

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace granular::wrappers
{
using namespace granular::fv;

void declare_fv_temperature_shear_cell(py::module_& m)
{
  m.def(
      "solve_temperature_shear_cell",
      [](const TemperatureShearCellProblem& pr) {
        const TemperatureShearCellSolution s = solve_temperature_shear_cell(pr);
        py::dict out;
        out["z"] = as_array(s.z);
        out["u"] = as_array(s.u);
        out["sigma_zx"] = as_array(s.sigma_zx);
        out["sigma_zz"] = as_array(s.sigma_zz);
        out["theta"] = as_array(s.theta);
        out["shear_rate"] = as_array(s.shear_rate);
        out["sidewall_shear"] = as_array(s.sidewall_shear);
        out["z_centres"] = as_array(s.z_centres);
        out["theta_centres"] = as_array(s.theta_centres);
        out["u_centres"] = as_array(s.u_centres);
        out["bottom_shear_stress"] = s.bottom_shear_stress;
        out["top_shear_stress"] = s.top_shear_stress;
        out["bottom_heat_flux"] = s.bottom_heat_flux;
        out["top_heat_flux"] = s.top_heat_flux;
        out["source_integral"] = s.source_integral;
        out["energy_residual"] = s.energy_residual;
        out["newton_iterations"] = s.newton_iterations;
        out["residual_evaluations"] = s.residual_evaluations;
        out["continuation_steps"] = s.continuation_steps;
        return out;
      },
      py::arg("problem"));
}

} // namespace granular::wrappers
