// Bindings of the 1D solvers' problem structs and options (granular::fv) as
// classes with named, writable fields and their kinds as enums: the solve
// functions take one problem object instead of a dozen positional numbers.
#include "fv/banded_newton.h"
#include "fv/inclined_chute.h"
#include "fv/shear_cell.h"
#include "fv/temperature_chute.h"
#include "fv/temperature_shear_cell.h"
#include "fv/vertical_chute.h"
#include "fv/yield_stress_chute.h"

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>

namespace py = pybind11;

namespace granular::wrappers
{
using namespace granular::fv;

namespace
{

/// A law held by the problem as shared_ptr<const L>, bound through L's
/// shared_ptr holder (friction and wall laws: shared with Python).
template <class P, class L>
void shared_law(py::class_<P>& c, const char* name, std::shared_ptr<const L> P::*member, const char* doc)
{
  c.def_property(
      name, [member](const P& p) { return std::const_pointer_cast<L>(p.*member); },
      [member](P& p, std::shared_ptr<L> law) { p.*member = std::move(law); }, doc);
}

/// A model held by the problem as shared_ptr<const M>, set from a copy of
/// M (models bound by value: Eyring, yield stress).
template <class P, class M>
void copied_model(py::class_<P>& c, const char* name, std::shared_ptr<const M> P::*member, const char* doc)
{
  c.def_property(
      name,
      [member](const P& p) -> py::object {
        if (!(p.*member))
          return py::none();
        return py::cast(M(*(p.*member)));
      },
      [member](P& p, const M& model) { p.*member = std::make_shared<M>(model); }, doc);
}

/// The fields the two shear-cell problems share (geometry, drive, load,
/// grains), bound alike.
template <class P>
void shear_cell_fields(py::class_<P>& c)
{
  c.def_readwrite("height", &P::height, "H [m]")
      .def_readwrite("gap", &P::gap, "W [m]")
      .def_readwrite("velocity", &P::velocity, "V of the bottom wall [m/s]")
      .def_readwrite("pressure", &P::pressure, "P on the top wall [Pa]")
      .def_readwrite("lateral_ratio", &P::lateral_ratio, "K = sigma_yy / sigma_zz at the sidewalls")
      .def_readwrite("d", &P::d)
      .def_readwrite("rho_p", &P::rho_p)
      .def_readwrite("g", &P::g)
      .def_readwrite("cells", &P::cells);
}

} // namespace

void declare_fv_problems(py::module_& m)
{
  py::class_<NewtonOptions>(m, "NewtonOptions", "Options of the 1D solvers' damped Newton")
      .def(py::init<>())
      .def_readwrite("residual_tolerance", &NewtonOptions::residual_tolerance,
                     "scaled max-norm of the residual at convergence")
      .def_readwrite("acceptable_residual", &NewtonOptions::acceptable_residual,
                     "a stalled line search below this is converged (0: 100 residual_tolerance)")
      .def_readwrite("step_tolerance", &NewtonOptions::step_tolerance, "scaled step length at stagnation")
      .def_readwrite("max_iterations", &NewtonOptions::max_iterations)
      .def_readwrite("line_search", &NewtonOptions::line_search)
      .def_readwrite("max_continuation_steps", &NewtonOptions::max_continuation_steps,
                     "pseudo-transient steps after a failed Newton solve (0: Newton alone)");

  py::enum_<ChuteConstraint>(m, "ChuteConstraint", "What a vertical chute solve imposes")
      .value("flow_rate", ChuteConstraint::flow_rate)
      .value("plug_velocity", ChuteConstraint::plug_velocity)
      .value("pressure", ChuteConstraint::pressure);

  {
    using P = VerticalChuteProblem;
    py::class_<P> c(m, "VerticalChuteProblem", "The fully developed vertical chute (slot or pipe)");
    py::enum_<P::Geometry>(c, "Geometry").value("slot", P::Geometry::slot).value("pipe", P::Geometry::pipe);
    py::enum_<P::Wall>(c, "Wall")
        .value("no_slip", P::Wall::no_slip)
        .value("coulomb", P::Wall::coulomb)
        .value("navier", P::Wall::navier)
        .value("law", P::Wall::law);
    py::enum_<P::Model>(c, "Model")
        .value("incompressible", P::Model::incompressible)
        .value("phi_closure", P::Model::phi_closure);
    c.def(py::init<>())
        .def_readwrite("geometry", &P::geometry)
        .def_readwrite("model", &P::model)
        .def_readwrite("half_width", &P::half_width, "b or R [m]")
        .def_readwrite("d", &P::d, "grain diameter [m]")
        .def_readwrite("rho_p", &P::rho_p, "grain density [kg/m^3]")
        .def_readwrite("phi", &P::phi, "solid fraction (incompressible)")
        .def_readwrite("phi_max", &P::phi_max)
        .def_readwrite("phi_min", &P::phi_min)
        .def_readwrite("dilatancy_slope", &P::dilatancy_slope,
                       "|dphi/dI| of the closure (0: phi_max - phi_min)")
        .def_readwrite("g", &P::g)
        .def_readwrite("gas_pressure_gradient", &P::gas_pressure_gradient,
                       "upward DP/L carried by the bed [Pa/m]")
        .def_readwrite("wall", &P::wall)
        .def_readwrite("mu_w", &P::mu_w, "Coulomb wall friction")
        .def_readwrite("slip_length", &P::slip_length, "Navier slip length [m]")
        .def_readwrite("cells", &P::cells)
        .def_readwrite("grading", &P::grading);
    shared_law(c, "law", &P::law, "the friction law mu(I)");
    shared_law(c, "wall_law", &P::wall_law, "the wall law of Wall.law");
  }
  {
    using P = TemperatureChuteProblem;
    py::class_<P> c(m, "TemperatureChuteProblem", "The vertical chute with the granular-temperature model");
    py::enum_<P::Geometry>(c, "Geometry").value("slot", P::Geometry::slot).value("pipe", P::Geometry::pipe);
    py::enum_<P::WallTemperature>(c, "WallTemperature")
        .value("fixed", P::WallTemperature::fixed)
        .value("insulated", P::WallTemperature::insulated);
    py::enum_<P::Constraint>(c, "Constraint")
        .value("pressure", P::Constraint::pressure)
        .value("flow_rate", P::Constraint::flow_rate)
        .value("edge_temperature", P::Constraint::edge_temperature);
    c.def(py::init<>())
        .def_readwrite("geometry", &P::geometry)
        .def_readwrite("constraint", &P::constraint)
        .def_readwrite("flow_rate", &P::flow_rate, "[kg/(m s)] slot, [kg/s] pipe")
        .def_readwrite("edge_temperature", &P::edge_temperature, "theta of the wall cell [m^2/s^2]")
        .def_readwrite("half_width", &P::half_width)
        .def_readwrite("g", &P::g)
        .def_readwrite("pressure", &P::pressure, "imposed, or the initial guess (0: alpha = 0.8) [Pa]")
        .def_readwrite("wall_temperature", &P::wall_temperature)
        .def_readwrite("theta_wall", &P::theta_wall, "[m^2/s^2]")
        .def_readwrite("slip_length", &P::slip_length, "[m]; 0: no slip")
        .def_readwrite("cells", &P::cells)
        .def_readwrite("grading", &P::grading)
        .def_readwrite("theta_initial", &P::theta_initial, "uniform initial guess; 0: theta_wall")
        .def_readwrite("theta_guess", &P::theta_guess, "initial guess on the cell centres")
        .def_readwrite("newton", &P::newton);
    copied_model(c, "model", &P::model, "the Eyring temperature model");
  }
  {
    using P = ShearCellProblem;
    py::class_<P> c(m, "ShearCellProblem", "The shear cell's depth profile (mu(I))");
    c.def(py::init<>())
        .def_readwrite("phi", &P::phi)
        .def_readwrite("phi_max", &P::phi_max)
        .def_readwrite("phi_min", &P::phi_min);
    shear_cell_fields(c);
    shared_law(c, "law", &P::law, "the friction law mu(I)");
    shared_law(c, "sidewall", &P::sidewall, "the sidewalls' wall law (None: frictionless)");
  }
  {
    using P = InclinedChuteProblem;
    py::class_<P> c(m, "InclinedChuteProblem", "The fully developed inclined chute (mu(I))");
    py::enum_<P::Base>(c, "Base")
        .value("no_slip", P::Base::no_slip)
        .value("navier", P::Base::navier)
        .value("law", P::Base::law);
    c.def(py::init<>())
        .def_readwrite("depth", &P::depth)
        .def_readwrite("angle", &P::angle, "[rad]")
        .def_readwrite("z0", &P::z0)
        .def_readwrite("d", &P::d)
        .def_readwrite("rho_p", &P::rho_p)
        .def_readwrite("phi", &P::phi)
        .def_readwrite("g", &P::g)
        .def_readwrite("phi_max", &P::phi_max)
        .def_readwrite("phi_min", &P::phi_min)
        .def_readwrite("base", &P::base)
        .def_readwrite("slip_length", &P::slip_length)
        .def_readwrite("cells", &P::cells)
        .def_readwrite("grading", &P::grading);
    shared_law(c, "law", &P::law, "the friction law mu(I)");
    shared_law(c, "wall_law", &P::wall_law, "the base's wall law (Base.law)");
  }
  {
    using P = TemperatureShearCellProblem;
    py::class_<P> c(m, "TemperatureShearCellProblem", "The shear cell with the granular-temperature model");
    py::enum_<P::Boundary>(c, "Boundary")
        .value("fixed", P::Boundary::fixed)
        .value("insulated", P::Boundary::insulated);
    c.def(py::init<>())
        .def_readwrite("bottom", &P::bottom)
        .def_readwrite("top", &P::top)
        .def_readwrite("theta_bottom", &P::theta_bottom)
        .def_readwrite("theta_top", &P::theta_top)
        .def_readwrite("grading", &P::grading)
        .def_readwrite("newton", &P::newton);
    shear_cell_fields(c);
    copied_model(c, "model", &P::model, "the Eyring temperature model (its rho the bulk density)");
    shared_law(c, "sidewall", &P::sidewall, "the sidewalls' wall law (None: frictionless)");
  }
  {
    using P = YieldStressChuteProblem;
    py::class_<P> c(
        m, "YieldStressChuteProblem",
        "The inclined chute with the yield-stress model: parameters of its steady and transient solves");
    py::enum_<P::EnergyBoundary>(c, "EnergyBoundary")
        .value("insulated", P::EnergyBoundary::insulated)
        .value("fixed", P::EnergyBoundary::fixed);
    c.def(py::init<>())
        .def_readwrite("depth", &P::depth)
        .def_readwrite("angle", &P::angle, "[rad]")
        .def_readwrite("z0", &P::z0)
        .def_readwrite("g", &P::g)
        .def_readwrite("base_energy", &P::base_energy)
        .def_readwrite("surface_energy", &P::surface_energy)
        .def_readwrite("T_base", &P::T_base)
        .def_readwrite("T_surface", &P::T_surface)
        .def_readwrite("T_floor", &P::T_floor, "[m^2/s^2]; 0: 1e-8 g d")
        .def_readwrite("cells", &P::cells)
        .def_readwrite("grading", &P::grading)
        .def_readwrite("newton", &P::newton);
    copied_model(c, "model", &P::model, "the yield-stress model");
  }
}

} // namespace granular::wrappers
