// Bindings of granular::rheology. Every pointwise evaluation takes flat
// float64 arrays (the Python layer broadcasts) and returns an (n_out, n)
// array: the value first, then the partial derivatives in the order of the
// inputs.
#include "array_map.h"

#include "rheology/dilatancy.h"
#include "rheology/ergun.h"
#include "rheology/friction_laws.h"
#include "rheology/inertial_rheology.h"
#include "rheology/phi_closure.h"
#include "rheology/temperature_model.h"
#include "rheology/well_posedness.h"
#include "rheology/yield_stress.h"

#include <pybind11/stl.h>

namespace py = pybind11;

namespace granular::wrappers
{
using namespace granular::rheology;
using A1 = std::array<double, 1>;
using A2 = std::array<double, 2>;
using A3 = std::array<double, 3>;
using A4 = std::array<double, 4>;

namespace
{
A2 pack(Value1 v) { return {v.value, v.derivative}; }
A3 pack(Value2 v) { return {v.value, v.d_a, v.d_b}; }
A4 pack(Value3 v) { return {v.value, v.d_a, v.d_b, v.d_c}; }

// Lets Python subclasses of TemperatureFunction plug into the C++ models.
class PyTemperatureFunction : public TemperatureFunction
{
public:
  using TemperatureFunction::TemperatureFunction;
  double value(double T) const override { PYBIND11_OVERRIDE_PURE(double, TemperatureFunction, value, T); }
  double derivative(double T) const override
  {
    PYBIND11_OVERRIDE_PURE(double, TemperatureFunction, derivative, T);
  }
  std::string name() const override { PYBIND11_OVERRIDE(std::string, TemperatureFunction, name, ); }
};

void declare_regularization(py::module_& m)
{
  py::enum_<CapForm>(m, "CapForm").value("hard", CapForm::hard).value("smooth", CapForm::smooth);
  py::class_<Regularization>(m, "Regularization",
                             "Regularisation of a viscosity law: shear-rate floor gd_min and viscosity cap "
                             "eta_max (hard or smooth).")
      .def(py::init([](double gd_min, double eta_max, CapForm form) {
             Regularization r{gd_min, eta_max, form};
             r.validate();
             return r;
           }),
           py::arg("gd_min"), py::arg("eta_max"), py::arg("cap_form"))
      .def_readonly("gd_min", &Regularization::gd_min)
      .def_readonly("eta_max", &Regularization::eta_max)
      .def_readonly("cap_form", &Regularization::cap_form);
}

// Pointwise evaluators bound on each concrete law as well as on the base:
// for a final class the calls below are direct and inlined, so the loop
// vectorises instead of making one virtual call per point.
template <class Law, class Cls>
void bind_evaluators(Cls& cls)
{
  cls.def(
         "mu",
         [](const Law& l, const Array& I) {
           return map_arrays<2>([&](double x) { return A2{l.mu(x), l.dmu_dI(x)}; }, I);
         },
         py::arg("I"))
      .def(
          "inertial_number",
          [](const Law& l, const Array& mu) {
            return map_arrays<1>([&](double x) { return A1{l.inertial_number(x)}; }, mu);
          },
          py::arg("mu"))
      .def(
          "ill_posedness_indicator",
          [](const Law& l, const Array& I) {
            return map_arrays<1>([&](double x) { return A1{ill_posedness_indicator(l, x)}; }, I);
          },
          py::arg("I"))
      .def(
          "is_well_posed",
          [](const Law& l, const Array& I) {
            return map_arrays<1>([&](double x) { return A1{is_well_posed(l, x) ? 1.0 : 0.0}; }, I);
          },
          py::arg("I"));
}

void declare_friction_laws(py::module_& m)
{
  py::class_<FrictionLaw, std::shared_ptr<FrictionLaw>> base(
      m, "FrictionLaw", "A friction law mu(I) with its derivative, inverse and well-posedness (MODELS 2.1).");
  bind_evaluators<FrictionLaw>(base);
  base.def(
          "well_posed_intervals",
          [](const FrictionLaw& l, double lo, double hi, int samples) {
            return well_posed_intervals(l, lo, hi, samples);
          },
          py::arg("lo"), py::arg("hi"), py::arg("samples"))
      .def_property_readonly("mu_static", &FrictionLaw::mu_static)
      .def_property_readonly("mu_sup", &FrictionLaw::mu_sup)
      .def_property_readonly("name", &FrictionLaw::name);

  py::class_<MuI, FrictionLaw, std::shared_ptr<MuI>> mui(
      m, "MuI", "The mu(I) law of Jop et al.: mu_s + (mu_2 - mu_s) / (I_0 / I + 1).");
  mui.def(py::init<double, double, double, double>(), py::arg("mu_s"), py::arg("mu_2"), py::arg("I_0"),
          py::arg("mu_inf"))
      .def_property_readonly("mu_s", &MuI::mu_s)
      .def_property_readonly("mu_2", &MuI::mu_2)
      .def_property_readonly("I_0", &MuI::I_0)
      .def_property_readonly("mu_inf", &MuI::mu_inf);
  bind_evaluators<MuI>(mui);

  py::class_<LinearMuI, FrictionLaw, std::shared_ptr<LinearMuI>> lin(m, "LinearMuI",
                                                                     "The linear friction law mu_0 + b I.");
  lin.def(py::init<double, double>(), py::arg("mu_0"), py::arg("b_mu"))
      .def_property_readonly("mu_0", &LinearMuI::mu_0)
      .def_property_readonly("b_mu", &LinearMuI::b_mu);
  bind_evaluators<LinearMuI>(lin);

  py::class_<PartiallyRegularizedMuI, FrictionLaw, std::shared_ptr<PartiallyRegularizedMuI>> pr(
      m, "PartiallyRegularizedMuI",
      "mu(I) made well posed at low I (Barker and Gray's partial regularisation).");
  pr.def(py::init<double, double, double, double, double>(), py::arg("mu_s"), py::arg("mu_2"), py::arg("I_0"),
         py::arg("mu_inf"), py::arg("alpha"))
      .def_property_readonly("threshold", &PartiallyRegularizedMuI::threshold)
      .def_property_readonly("log_A", &PartiallyRegularizedMuI::log_A)
      .def_property_readonly("alpha", &PartiallyRegularizedMuI::alpha)
      .def_property_readonly(
          "base", [](const PartiallyRegularizedMuI& l) { return std::make_shared<MuI>(l.base()); });
  bind_evaluators<PartiallyRegularizedMuI>(pr);
}

void declare_inertial(py::module_& m)
{
  py::class_<InertialRheology>(
      m, "InertialRheology",
      "The inertial rheology: viscosity mu(I) p / |gd| with I = |gd| d / sqrt(p / rho_p), regularised.")
      .def(py::init<std::shared_ptr<const FrictionLaw>, double, double, Regularization>(), py::arg("law"),
           py::arg("d"), py::arg("rho_p"), py::arg("regularization"))
      .def(
          "inertial_number",
          [](const InertialRheology& r, const Array& p, const Array& g) {
            return map_arrays<1>([&](double a, double b) { return A1{r.inertial_number(a, b)}; }, p, g);
          },
          py::arg("p"), py::arg("shear_rate"))
      .def(
          "viscosity",
          [](const InertialRheology& r, const Array& p, const Array& g) {
            return map_arrays<3>([&](double a, double b) { return pack(r.viscosity(a, b)); }, p, g);
          },
          py::arg("p"), py::arg("shear_rate"))
      .def(
          "shear_stress",
          [](const InertialRheology& r, const Array& p, const Array& g) {
            return map_arrays<3>([&](double a, double b) { return pack(r.shear_stress(a, b)); }, p, g);
          },
          py::arg("p"), py::arg("shear_rate"))
      .def(
          "shear_rate",
          [](const InertialRheology& r, const Array& tau, const Array& p) {
            return map_arrays<1>([&](double a, double b) { return A1{r.shear_rate(a, b)}; }, tau, p);
          },
          py::arg("tau"), py::arg("p"));

  py::class_<ErgunLaw>(m, "ErgunLaw",
                       "Ergun's law for gas through a packed bed: pressure gradient against superficial "
                       "velocity and porosity.")
      .def(py::init<double, double, double>(), py::arg("eta_g"), py::arg("rho_g"), py::arg("d"))
      .def(
          "pressure_gradient",
          [](const ErgunLaw& e, const Array& U, const Array& eps) {
            return map_arrays<3>([&](double a, double b) { return pack(e.pressure_gradient(a, b)); }, U, eps);
          },
          py::arg("U"), py::arg("eps"))
      .def(
          "superficial_velocity",
          [](const ErgunLaw& e, const Array& G, const Array& eps) {
            return map_arrays<3>([&](double a, double b) { return pack(e.superficial_velocity(a, b)); }, G,
                                 eps);
          },
          py::arg("G"), py::arg("eps"))
      .def(
          "inertial_ratio",
          [](const ErgunLaw& e, const Array& U, const Array& eps) {
            return map_arrays<1>([&](double a, double b) { return A1{e.inertial_ratio(a, b)}; }, U, eps);
          },
          py::arg("U"), py::arg("eps"))
      .def(
          "viscous_coefficient",
          [](const ErgunLaw& e, const Array& eps) {
            return map_arrays<1>([&](double a) { return A1{e.viscous_coefficient(a)}; }, eps);
          },
          py::arg("eps"))
      .def(
          "inertial_coefficient",
          [](const ErgunLaw& e, const Array& eps) {
            return map_arrays<1>([&](double a) { return A1{e.inertial_coefficient(a)}; }, eps);
          },
          py::arg("eps"))
      .def_property_readonly("eta_g", &ErgunLaw::eta_g)
      .def_property_readonly("rho_g", &ErgunLaw::rho_g)
      .def_property_readonly("d", &ErgunLaw::d);
  m.def("fluidisation_gradient", &fluidisation_gradient, py::arg("rho_s"), py::arg("rho_g"), py::arg("eps"),
        py::arg("g"));
  m.def("wen_fan_peclet", &wen_fan_peclet, py::arg("reynolds"), py::arg("schmidt"));

  py::class_<LinearDilatancy>(m, "LinearDilatancy",
                              "Dilatancy phi(I) = phi_max - (phi_max - phi_min) I (and its inverse).")
      .def(py::init<double, double, double>(), py::arg("phi_max"), py::arg("phi_min"), py::arg("slope"))
      .def(
          "solid_fraction",
          [](const LinearDilatancy& l, const Array& I) {
            return map_arrays<2>([&](double x) { return pack(l.solid_fraction(x)); }, I);
          },
          py::arg("I"))
      .def(
          "inertial_number",
          [](const LinearDilatancy& l, const Array& phi) {
            return map_arrays<1>([&](double x) { return A1{l.inertial_number(x)}; }, phi);
          },
          py::arg("phi"))
      .def_property_readonly("I_saturation", &LinearDilatancy::I_saturation)
      .def_property_readonly("phi_max", &LinearDilatancy::phi_max)
      .def_property_readonly("phi_min", &LinearDilatancy::phi_min)
      .def_property_readonly("slope", &LinearDilatancy::slope);
}

void declare_phi_closure(py::module_& m)
{
  py::class_<PhiClosure>(
      m, "PhiClosure",
      "The compressible phi closure: pressure and viscosity from the solid fraction and the shear rate.")
      .def(py::init<std::shared_ptr<const FrictionLaw>, double, double, double, double, Regularization>(),
           py::arg("law"), py::arg("phi_max"), py::arg("phi_min"), py::arg("d"), py::arg("rho_p"),
           py::arg("regularization"))
      .def(
          "F",
          [](const PhiClosure& c, const Array& phi) {
            return map_arrays<2>([&](double x) { return pack(c.F(x)); }, phi);
          },
          py::arg("phi"))
      .def(
          "G",
          [](const PhiClosure& c, const Array& phi) {
            return map_arrays<2>([&](double x) { return pack(c.G(x)); }, phi);
          },
          py::arg("phi"))
      .def(
          "h",
          [](const PhiClosure& c, const Array& phi) {
            return map_arrays<2>([&](double x) { return pack(c.h(x)); }, phi);
          },
          py::arg("phi"))
      .def(
          "f",
          [](const PhiClosure& c, const Array& phi) {
            return map_arrays<2>([&](double x) { return pack(c.f(x)); }, phi);
          },
          py::arg("phi"))
      .def(
          "pressure",
          [](const PhiClosure& c, const Array& phi, const Array& g) {
            return map_arrays<3>([&](double a, double b) { return pack(c.pressure(a, b)); }, phi, g);
          },
          py::arg("phi"), py::arg("g"))
      .def(
          "viscosity",
          [](const PhiClosure& c, const Array& phi, const Array& g) {
            return map_arrays<3>([&](double a, double b) { return pack(c.viscosity(a, b)); }, phi, g);
          },
          py::arg("phi"), py::arg("g"))
      .def(
          "solid_fraction",
          [](const PhiClosure& c, const Array& p, const Array& g) {
            return map_arrays<1>([&](double a, double b) { return A1{c.solid_fraction(a, b)}; }, p, g);
          },
          py::arg("p"), py::arg("shear_rate"))
      .def(
          "solid_fraction_from_inertial_number",
          [](const PhiClosure& c, const Array& I) {
            return map_arrays<1>([&](double x) { return A1{c.solid_fraction_from_inertial_number(x)}; }, I);
          },
          py::arg("I"));
}

void declare_temperature_models(py::module_& m)
{
  py::class_<EyringTemperatureModel>(m, "EyringTemperatureModel",
                                     "The Eyring granular-temperature model: viscosity exp(theta_star / "
                                     "theta), conductivity and energy source.")
      .def(py::init<double, double, double, double, double, double, Regularization>(), py::arg("rho"),
           py::arg("d"), py::arg("eta_0"), py::arg("k_0"), py::arg("theta_star"), py::arg("mu"),
           py::arg("regularization"))
      .def(
          "viscosity",
          [](const EyringTemperatureModel& t, const Array& theta, const Array& rho) {
            return map_arrays<3>([&](double a, double b) { return pack(t.viscosity(a, b)); }, theta, rho);
          },
          py::arg("theta"), py::arg("rho"))
      .def(
          "conductivity",
          [](const EyringTemperatureModel& t, const Array& rho) {
            return map_arrays<2>([&](double a) { return pack(t.conductivity(a)); }, rho);
          },
          py::arg("rho"))
      .def(
          "energy_source",
          [](const EyringTemperatureModel& t, const Array& gd, const Array& p, const Array& theta,
             const Array& rho) {
            return map_arrays<4>(
                [&](double a, double b, double c, double r) { return pack(t.energy_source(a, b, c, r)); }, gd,
                p, theta, rho);
          },
          py::arg("gd"), py::arg("p"), py::arg("theta"), py::arg("rho"))
      .def(
          "temperature",
          [](const EyringTemperatureModel& t, const Array& eta, const Array& rho) {
            return map_arrays<1>([&](double a, double b) { return A1{t.temperature(a, b)}; }, eta, rho);
          },
          py::arg("eta"), py::arg("rho"));

  py::class_<TemperatureFunction, PyTemperatureFunction, std::shared_ptr<TemperatureFunction>>(
      m, "TemperatureFunction",
      "A function f(theta) of the granular temperature with its derivative (subclass in Python to plug one "
      "in).")
      .def(py::init<>())
      .def("value", &TemperatureFunction::value, py::arg("theta"))
      .def("derivative", &TemperatureFunction::derivative, py::arg("theta"))
      .def("name", &TemperatureFunction::name)
      .def(
          "evaluate",
          [](const TemperatureFunction& f, const Array& T) {
            return map_arrays<2>([&](double x) { return A2{f.value(x), f.derivative(x)}; }, T);
          },
          py::arg("T"));
  py::class_<PowerLawTemperatureFunction, TemperatureFunction, std::shared_ptr<PowerLawTemperatureFunction>>(
      m, "PowerLawTemperatureFunction", "f(theta) = c theta^n.")
      .def(py::init<double, double, double>(), py::arg("prefactor"), py::arg("exponent"), py::arg("T_ref"));
  py::class_<BagnoldTemperatureFunction, TemperatureFunction, std::shared_ptr<BagnoldTemperatureFunction>>(
      m, "BagnoldTemperatureFunction",
      "Bagnold's scaling of a transport coefficient with the granular temperature.")
      .def(py::init<double, double>(), py::arg("T_ref"), py::arg("exponent"));

  py::class_<YieldStressModel>(
      m, "YieldStressModel",
      "The yield-stress granular-temperature model: shear stress, viscosity, conductivity and energy source.")
      .def(py::init<double, double, double, double, double, double,
                    std::shared_ptr<const TemperatureFunction>, Regularization>(),
           py::arg("mu_y"), py::arg("mu"), py::arg("rho"), py::arg("d"), py::arg("eta_0"), py::arg("k_0"),
           py::arg("f"), py::arg("regularization"))
      .def(
          "shear_stress",
          [](const YieldStressModel& y, const Array& p, const Array& g, const Array& T) {
            return map_arrays<4>([&](double a, double b, double c) { return pack(y.shear_stress(a, b, c)); },
                                 p, g, T);
          },
          py::arg("p"), py::arg("g"), py::arg("T"))
      .def(
          "viscosity",
          [](const YieldStressModel& y, const Array& p, const Array& g, const Array& T) {
            return map_arrays<4>([&](double a, double b, double c) { return pack(y.viscosity(a, b, c)); }, p,
                                 g, T);
          },
          py::arg("p"), py::arg("g"), py::arg("T"))
      .def(
          "energy_source",
          [](const YieldStressModel& y, const Array& p, const Array& g, const Array& T) {
            return map_arrays<4>([&](double a, double b, double c) { return pack(y.energy_source(a, b, c)); },
                                 p, g, T);
          },
          py::arg("p"), py::arg("g"), py::arg("T"))
      .def(
          "conductivity",
          [](const YieldStressModel& y, const Array& g) {
            return map_arrays<2>([&](double a) { return pack(y.conductivity(a)); }, g);
          },
          py::arg("g"))
      .def(
          "shear_rate",
          [](const YieldStressModel& y, const Array& tau, const Array& p, const Array& T) {
            return map_arrays<1>([&](double a, double b, double c) { return A1{y.shear_rate(a, b, c)}; }, tau,
                                 p, T);
          },
          py::arg("tau"), py::arg("p"), py::arg("T"));
}
} // namespace

void declare_wall_laws(py::module_& m);

void declare_rheology(py::module_& m)
{
  declare_regularization(m);
  declare_friction_laws(m);
  declare_inertial(m);
  declare_phi_closure(m);
  declare_temperature_models(m);
  declare_wall_laws(m);
}

} // namespace granular::wrappers
