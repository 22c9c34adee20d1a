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
      [](const std::string& geometry, const std::string& model, double half_width,
         std::shared_ptr<const rheology::FrictionLaw> law, double d, double rho_p, double phi, double phi_max,
         double phi_min, double g, const std::string& wall, double mu_w, double slip_length,
         std::shared_ptr<const rheology::WallLaw> wall_law, int cells, double grading,
         const std::string& constraint, double value, double dilatancy_slope, double gas_pressure_gradient) {
        VerticalChuteProblem pr;
        pr.dilatancy_slope = dilatancy_slope;
        pr.gas_pressure_gradient = gas_pressure_gradient;
        using VP = VerticalChuteProblem;
        pr.geometry = choose<VP::Geometry>("geometry", geometry,
                                           {{"slot", VP::Geometry::slot}, {"pipe", VP::Geometry::pipe}});
        pr.model = choose<VP::Model>(
            "model", model, {{"mu_i", VP::Model::incompressible}, {"phi_closure", VP::Model::phi_closure}});
        pr.half_width = half_width;
        pr.law = std::move(law);
        pr.d = d;
        pr.rho_p = rho_p;
        pr.phi = phi;
        pr.phi_max = phi_max;
        pr.phi_min = phi_min;
        pr.g = g;
        pr.wall = choose<VP::Wall>("wall", wall,
                                   {{"no_slip", VP::Wall::no_slip},
                                    {"coulomb", VP::Wall::coulomb},
                                    {"navier", VP::Wall::navier},
                                    {"law", VP::Wall::law}});
        pr.mu_w = mu_w;
        pr.slip_length = slip_length;
        pr.wall_law = std::move(wall_law);
        pr.cells = cells;
        pr.grading = grading;
        const auto c = choose<ChuteConstraint>("constraint", constraint,
                                               {{"flow_rate", ChuteConstraint::flow_rate},
                                                {"plug_velocity", ChuteConstraint::plug_velocity},
                                                {"pressure", ChuteConstraint::pressure}});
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
      py::arg("geometry"), py::arg("model"), py::arg("half_width"), py::arg("law"), py::arg("d"),
      py::arg("rho_p"), py::arg("phi"), py::arg("phi_max"), py::arg("phi_min"), py::arg("g"), py::arg("wall"),
      py::arg("mu_w"), py::arg("slip_length"), py::arg("wall_law"), py::arg("cells"), py::arg("grading"),
      py::arg("constraint"), py::arg("value"), py::arg("dilatancy_slope") = 0.0,
      py::arg("gas_pressure_gradient") = 0.0);

  m.def(
      "solve_temperature_chute",
      [](const std::string& geometry, double half_width, const rheology::EyringTemperatureModel& model,
         double g, double pressure, const std::string& wall_temperature, double theta_wall,
         double slip_length, int cells, double grading, double theta_initial, double residual_tolerance,
         int max_iterations, const std::string& constraint, double flow_rate, double edge_temperature,
         const py::array_t<double, py::array::c_style | py::array::forcecast>& theta_guess,
         int max_continuation_steps) {
        TemperatureChuteProblem pr;
        using TP = TemperatureChuteProblem;
        pr.constraint = choose<TP::Constraint>("constraint", constraint,
                                               {{"pressure", TP::Constraint::pressure},
                                                {"flow_rate", TP::Constraint::flow_rate},
                                                {"edge_temperature", TP::Constraint::edge_temperature}});
        pr.flow_rate = flow_rate;
        pr.edge_temperature = edge_temperature;
        pr.theta_guess = as_vector(theta_guess);
        pr.newton.max_continuation_steps = max_continuation_steps;
        pr.geometry = choose<TP::Geometry>("geometry", geometry,
                                           {{"slot", TP::Geometry::slot}, {"pipe", TP::Geometry::pipe}});
        pr.half_width = half_width;
        pr.model = std::make_shared<rheology::EyringTemperatureModel>(model);
        pr.g = g;
        pr.pressure = pressure;
        pr.wall_temperature = choose<TP::WallTemperature>(
            "wall_temperature", wall_temperature,
            {{"fixed", TP::WallTemperature::fixed}, {"insulated", TP::WallTemperature::insulated}});
        pr.theta_wall = theta_wall;
        pr.slip_length = slip_length;
        pr.cells = cells;
        pr.grading = grading;
        pr.theta_initial = theta_initial;
        pr.newton.residual_tolerance = residual_tolerance;
        pr.newton.max_iterations = max_iterations;
        TemperatureChuteSolution s;
        {
          s = solve_temperature_chute(pr);
        }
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
      py::arg("geometry"), py::arg("half_width"), py::arg("model"), py::arg("g"), py::arg("pressure"),
      py::arg("wall_temperature"), py::arg("theta_wall"), py::arg("slip_length"), py::arg("cells"),
      py::arg("grading"), py::arg("theta_initial"), py::arg("residual_tolerance"), py::arg("max_iterations"),
      py::arg("constraint") = "pressure", py::arg("flow_rate") = 0.0, py::arg("edge_temperature") = 0.0,
      py::arg("theta_guess") = py::array_t<double>(0), py::arg("max_continuation_steps") = 400);

  m.def(
      "solve_shear_cell",
      [](double height, double gap, double velocity, double pressure, double lateral_ratio,
         std::shared_ptr<const rheology::FrictionLaw> law, std::shared_ptr<const rheology::WallLaw> sidewall,
         double d, double rho_p, double phi, double g, int cells, double phi_max, double phi_min) {
        ShearCellProblem pr;
        pr.phi_max = phi_max;
        pr.phi_min = phi_min;
        pr.height = height;
        pr.gap = gap;
        pr.velocity = velocity;
        pr.pressure = pressure;
        pr.lateral_ratio = lateral_ratio;
        pr.law = std::move(law);
        pr.sidewall = std::move(sidewall);
        pr.d = d;
        pr.rho_p = rho_p;
        pr.phi = phi;
        pr.g = g;
        pr.cells = cells;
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
      py::arg("height"), py::arg("gap"), py::arg("velocity"), py::arg("pressure"), py::arg("lateral_ratio"),
      py::arg("law"), py::arg("sidewall"), py::arg("d"), py::arg("rho_p"), py::arg("phi"), py::arg("g"),
      py::arg("cells"), py::arg("phi_max") = 0.0, py::arg("phi_min") = 0.0);

  m.def(
      "solve_inclined_chute",
      [](double depth, double angle, double z0, std::shared_ptr<const rheology::FrictionLaw> law, double d,
         double rho_p, double phi, double g, const std::string& base, double slip_length,
         std::shared_ptr<const rheology::WallLaw> wall_law, int cells, double grading, double phi_max,
         double phi_min) {
        InclinedChuteProblem pr;
        pr.depth = depth;
        pr.angle = angle;
        pr.z0 = z0;
        pr.law = std::move(law);
        pr.d = d;
        pr.rho_p = rho_p;
        pr.phi = phi;
        pr.g = g;
        using IP = InclinedChuteProblem;
        pr.base = choose<IP::Base>(
            "base", base,
            {{"no_slip", IP::Base::no_slip}, {"navier", IP::Base::navier}, {"law", IP::Base::law}});
        pr.slip_length = slip_length;
        pr.wall_law = std::move(wall_law);
        pr.cells = cells;
        pr.grading = grading;
        pr.phi_max = phi_max;
        pr.phi_min = phi_min;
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
      py::arg("depth"), py::arg("angle"), py::arg("z0"), py::arg("law"), py::arg("d"), py::arg("rho_p"),
      py::arg("phi"), py::arg("g"), py::arg("base"), py::arg("slip_length"), py::arg("wall_law"),
      py::arg("cells"), py::arg("grading"), py::arg("phi_max") = 0.0, py::arg("phi_min") = 0.0);
}

} // namespace granular::wrappers
