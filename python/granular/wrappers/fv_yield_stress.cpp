// Bindings of the yield-stress inclined chute (granular::fv): the problem
// as a class with attributes, the steady solve and the transient.
#include "fv/yield_stress_chute.h"

#include "conversions.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace granular::wrappers
{
using namespace granular::fv;
using Problem = YieldStressChuteProblem;

namespace
{
py::dict fields(const YieldStressChuteSolution& s)
{
  py::dict out;
  out["z_centres"] = as_array(s.z_centres);
  out["u_centres"] = as_array(s.u_centres);
  out["T_centres"] = as_array(s.T);
  out["z"] = as_array(s.z);
  out["u"] = as_array(s.u);
  out["tau"] = as_array(s.tau);
  out["p"] = as_array(s.p);
  out["shear_rate"] = as_array(s.shear_rate);
  out["T"] = as_array(s.T_faces);
  out["u_surface"] = s.u_surface;
  out["flow_rate"] = s.flow_rate;
  out["yield_height"] = s.yield_height;
  out["heating_height"] = s.heating_height;
  out["base_heat_flux"] = s.base_heat_flux;
  out["surface_heat_flux"] = s.surface_heat_flux;
  out["source_integral"] = s.source_integral;
  out["energy_residual"] = s.energy_residual;
  out["newton_iterations"] = s.newton_iterations;
  out["residual_evaluations"] = s.residual_evaluations;
  out["continuation_steps"] = s.continuation_steps;
  return out;
}
} // namespace

void declare_fv_yield_stress(py::module_& m)
{
  // The problem is bound with the other problems (fv_problems.cpp).

  m.def(
      "solve_yield_stress_chute",
      [](const Problem& pr, const py::array_t<double, py::array::c_style | py::array::forcecast>& T0) {
        return fields(solve_yield_stress_chute(pr, as_vector(T0)));
      },
      py::arg("problem"), py::arg("T_initial"));

  m.def(
      "yield_stress_chute_fields",
      [](const Problem& pr, const py::array_t<double, py::array::c_style | py::array::forcecast>& u,
         const py::array_t<double, py::array::c_style | py::array::forcecast>& T) {
        return fields(yield_stress_chute_fields(pr, {as_vector(u), as_vector(T)}));
      },
      py::arg("problem"), py::arg("u"), py::arg("T"));

  m.def(
      "run_yield_stress_transient",
      [](const Problem& pr, const py::array_t<double, py::array::c_style | py::array::forcecast>& T0,
         double t_end, int outputs, double relative_tolerance, double absolute_tolerance,
         double stop_velocity, double runaway_velocity, double steady_rate, long max_steps) {
        YieldStressTransientOptions opt;
        opt.t_end = t_end;
        opt.outputs = outputs;
        opt.ida.relative_tolerance = relative_tolerance;
        opt.ida.absolute_tolerance = absolute_tolerance;
        opt.ida.max_steps = max_steps;
        opt.stop_velocity = stop_velocity;
        opt.runaway_velocity = runaway_velocity;
        opt.steady_rate = steady_rate;
        const YieldStressTransient r = run_yield_stress_transient(pr, as_vector(T0), opt);
        py::dict out = fields(yield_stress_chute_fields(pr, r.final_state));
        out["t"] = as_array(r.t);
        out["history_u_surface"] = as_array(r.u_surface);
        out["history_T_max"] = as_array(r.T_max);
        out["history_T_base"] = as_array(r.T_base);
        out["history_flow_rate"] = as_array(r.flow_rate);
        out["outcome"] = r.outcome;
        const auto& st = r.statistics;
        out["steps"] = st.steps;
        out["residual_evaluations"] = st.residual_evaluations;
        out["jacobian_evaluations"] = st.jacobian_evaluations;
        out["nonlinear_iterations"] = st.nonlinear_iterations;
        out["error_test_failures"] = st.error_test_failures;
        out["convergence_failures"] = st.convergence_failures;
        return out;
      },
      py::arg("problem"), py::arg("T0"), py::arg("t_end"), py::arg("outputs"), py::arg("relative_tolerance"),
      py::arg("absolute_tolerance"), py::arg("stop_velocity"), py::arg("runaway_velocity"),
      py::arg("steady_rate"), py::arg("max_steps"));
}

} // namespace granular::wrappers
