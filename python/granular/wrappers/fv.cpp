// Bindings of granular::fv: the fully developed 1D solvers.
#include "core/error.h"
#include "fv/grid1d.h"
#include "fv/inclined_chute.h"
#include "fv/shear_cell.h"
#include "fv/temperature_chute.h"
#include "fv/vertical_chute.h"

#include "conversions.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <initializer_list>
#include <utility>

namespace py = pybind11;

namespace granular::wrappers
{
using namespace granular::fv;

void declare_fv(py::module_& m)
{
  m.def(
      "graded_grid",
      [](double L, int n, const std::string& cluster, double strength) {
        const Grid1D g = graded_grid(L, n, parse_cluster(cluster), strength);
        return py::make_tuple(as_array(g.faces), as_array(g.centres));
      },
      py::arg("length"), py::arg("cells"), py::arg("cluster"), py::arg("strength"));

  m.def(
      "solve_vertical_chute",
      [](const VerticalChuteProblem& pr, ChuteConstraint c, double value) {
        const VerticalChuteSolution s = solve_vertical_chute(pr, c, value);
        py::dict out;
        out["y"] = as_array(s.y);
        out["u"] = as_array(s.u);
        out["tau"] = as_array(s.tau);
        out["mu_star"] = as_array(s.mu_star);
        out["I"] = as_array(s.I);
        out["shear_rate"] = as_array(s.shear_rate);
        out["phi"] = as_array(s.phi);
        out["p"] = s.p;
        out["u_wall"] = s.u_wall;
        out["u_plug"] = s.u_plug;
        out["flow_rate"] = s.flow_rate;
        out["shear_flow_rate"] = s.shear_flow_rate;
        out["plug_edge"] = s.plug_edge;
        out["wall_shear_rate"] = s.wall_shear_rate;
        out["evaluations"] = s.evaluations;
        return out;
      },
      py::arg("problem"), py::arg("constraint"), py::arg("value"));

  m.def(
      "solve_vertical_chute_many",
      [](const VerticalChuteProblem& pr, ChuteConstraint c, const std::vector<double>& values) {
        // One problem at many values of the imposed quantity, in one native
        // loop (the GIL released): the profiles stacked, one row a solved
        // case; a case that fails gives its error instead.
        std::vector<VerticalChuteSolution> solved;
        std::vector<char> ok(values.size(), 0);
        std::vector<std::string> errors(values.size());
        {
          py::gil_scoped_release release;
          for (std::size_t k = 0; k < values.size(); ++k)
          {
            try
            {
              solved.push_back(solve_vertical_chute(pr, c, values[k]));
              ok[k] = 1;
            }
            catch (const core::NegativeSlipError& e)
            {
              errors[k] = std::string("NegativeSlipError: ") + e.what();
            }
            catch (const core::InvalidArgument& e)
            {
              errors[k] = std::string("ValueError: ") + e.what();
            }
            catch (const core::ClosureLimitError& e)
            {
              errors[k] = std::string("ClosureLimitError: ") + e.what();
            }
            catch (const core::SolverError& e)
            {
              errors[k] = std::string("SolverError: ") + e.what();
            }
          }
        }
        const std::size_t n = solved.size(), m = n ? solved[0].y.size() : 0;
        auto stack = [&](std::vector<double> VerticalChuteSolution::*field) {
          py::array_t<double> a({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(m)});
          auto r = a.mutable_unchecked<2>();
          for (std::size_t k = 0; k < n; ++k)
            for (std::size_t i = 0; i < m; ++i)
              r(k, i) = (solved[k].*field)[i];
          return a;
        };
        auto column = [&](auto VerticalChuteSolution::*field) {
          py::array_t<double> a(static_cast<py::ssize_t>(n));
          auto r = a.mutable_unchecked<1>();
          for (std::size_t k = 0; k < n; ++k)
            r(k) = static_cast<double>(solved[k].*field);
          return a;
        };
        py::dict out;
        py::array_t<bool> solved_ok(static_cast<py::ssize_t>(ok.size()));
        for (std::size_t k = 0; k < ok.size(); ++k)
          solved_ok.mutable_at(k) = ok[k] != 0;
        out["ok"] = solved_ok;
        out["errors"] = errors;
        out["y"] = n ? as_array(solved[0].y) : py::array_t<double>(0);
        out["u"] = stack(&VerticalChuteSolution::u);
        out["tau"] = stack(&VerticalChuteSolution::tau);
        out["mu_star"] = stack(&VerticalChuteSolution::mu_star);
        out["I"] = stack(&VerticalChuteSolution::I);
        out["shear_rate"] = stack(&VerticalChuteSolution::shear_rate);
        out["phi"] = stack(&VerticalChuteSolution::phi);
        out["p"] = column(&VerticalChuteSolution::p);
        out["u_wall"] = column(&VerticalChuteSolution::u_wall);
        out["u_plug"] = column(&VerticalChuteSolution::u_plug);
        out["flow_rate"] = column(&VerticalChuteSolution::flow_rate);
        out["shear_flow_rate"] = column(&VerticalChuteSolution::shear_flow_rate);
        out["plug_edge"] = column(&VerticalChuteSolution::plug_edge);
        out["wall_shear_rate"] = column(&VerticalChuteSolution::wall_shear_rate);
        out["evaluations"] = column(&VerticalChuteSolution::evaluations);
        return out;
      },
      py::arg("problem"), py::arg("constraint"), py::arg("values"));

  m.def(
      "solve_temperature_chute",
      [](const TemperatureChuteProblem& pr) {
        const TemperatureChuteSolution s = solve_temperature_chute(pr);
        py::dict out;
        out["y_centres"] = as_array(s.y_centres);
        out["theta_centres"] = as_array(s.theta);
        out["y"] = as_array(s.y);
        out["u"] = as_array(s.u);
        out["tau"] = as_array(s.tau);
        out["shear_rate"] = as_array(s.shear_rate);
        out["theta"] = as_array(s.theta_faces);
        out["viscosity"] = as_array(s.viscosity);
        out["u_wall"] = s.u_wall;
        out["flow_rate"] = s.flow_rate;
        out["pressure"] = s.pressure;
        out["wall_heat_flux"] = s.wall_heat_flux;
        out["source_integral"] = s.source_integral;
        out["energy_residual"] = s.energy_residual;
        out["newton_iterations"] = s.newton_iterations;
        out["residual_evaluations"] = s.residual_evaluations;
        out["continuation_steps"] = s.continuation_steps;
        return out;
      },
      py::arg("problem"));

  m.def(
      "solve_shear_cell",
      [](const ShearCellProblem& pr) {
        const ShearCellSolution s = solve_shear_cell(pr);
        py::dict out;
        out["z"] = as_array(s.z);
        out["u"] = as_array(s.u);
        out["sigma_zx"] = as_array(s.sigma_zx);
        out["sigma_zz"] = as_array(s.sigma_zz);
        out["mu_star"] = as_array(s.mu_star);
        out["I"] = as_array(s.I);
        out["shear_rate"] = as_array(s.shear_rate);
        out["sidewall_shear"] = as_array(s.sidewall_shear);
        out["top_shear_stress"] = s.top_shear_stress;
        out["bottom_shear_stress"] = s.bottom_shear_stress;
        out["shooting_evaluations"] = s.shooting_evaluations;
        out["static_from"] = s.static_from;
        out["phi"] = as_array(s.phi);
        out["closure_iterations"] = s.closure_iterations;
        return out;
      },
      py::arg("problem"));

  m.def(
      "solve_inclined_chute",
      [](const InclinedChuteProblem& pr) {
        const InclinedChuteSolution s = solve_inclined_chute(pr);
        py::dict out;
        out["z"] = as_array(s.z);
        out["u"] = as_array(s.u);
        out["tau"] = as_array(s.tau);
        out["p"] = as_array(s.p);
        out["mu_star"] = as_array(s.mu_star);
        out["I"] = as_array(s.I);
        out["shear_rate"] = as_array(s.shear_rate);
        out["phi"] = as_array(s.phi);
        out["u_base"] = s.u_base;
        out["u_surface"] = s.u_surface;
        out["flow_rate"] = s.flow_rate;
        out["plug_edge"] = s.plug_edge;
        out["static_bed"] = s.static_bed;
        return out;
      },
      py::arg("problem"));
}

} // namespace granular::wrappers
