// Bindings of the wall laws of granular::rheology (part of the rheology
// submodule).
#include "array_map.h"

#include "rheology/wall_laws.h"

#include <pybind11/stl.h>

namespace py = pybind11;

namespace granular::wrappers
{
using namespace granular::rheology;

void declare_wall_laws(py::module_& m)
{
  py::class_<WallLaw, std::shared_ptr<WallLaw>>(
      m, "WallLaw",
      "A wall law: friction mu_w(v', I) and wall temperature theta_w'(v') of the dimensionless slip velocity "
      "(the interface every solver takes).")
      .def(
          "friction",
          [](const WallLaw& w, const Array& v, const Array& I) {
            return map_arrays<3>(
                [&](double a, double b) {
                  const Value2 r = w.friction(a, b);
                  return std::array<double, 3>{r.value, r.d_a, r.d_b};
                },
                v, I);
          },
          py::arg("v"), py::arg("I"))
      .def(
          "temperature",
          [](const WallLaw& w, const Array& v) {
            return map_arrays<2>(
                [&](double a) {
                  const Value1 r = w.temperature(a);
                  return std::array<double, 2>{r.value, r.derivative};
                },
                v);
          },
          py::arg("v"))
      .def_property_readonly("has_temperature", &WallLaw::has_temperature)
      .def_property_readonly("name", &WallLaw::name);
  py::class_<ConstantWallFriction, WallLaw, std::shared_ptr<ConstantWallFriction>>(
      m, "ConstantWallFriction", "Coulomb wall friction: mu_w constant, no wall temperature.")
      .def(py::init<double>(), py::arg("mu_w"));
  py::class_<SaturatingWallFriction, WallLaw, std::shared_ptr<SaturatingWallFriction>>(
      m, "SaturatingWallFriction",
      "Wall friction rising from mu_w0 and saturating at mu_w_inf with the slip velocity, fitted to the "
      "stochastic wall model.")
      .def(py::init<double, double, double, std::optional<double>, std::optional<double>>(),
           py::arg("mu_inf"), py::arg("c"), py::arg("zeta"), py::arg("c_2") = py::none(),
           py::arg("beta_t") = py::none());
  py::class_<TabulatedWallLaw, WallLaw, std::shared_ptr<TabulatedWallLaw>>(
      m, "TabulatedWallLaw",
      "A wall law from tabulated friction and temperature against the slip velocity (monotone cubic "
      "interpolation).")
      .def(py::init<std::vector<double>, std::vector<double>, std::vector<double>>(), py::arg("v"),
           py::arg("mu"), py::arg("theta"));
  py::class_<GeneralizedWallLaw, WallLaw, std::shared_ptr<GeneralizedWallLaw>>(
      m, "GeneralizedWallLaw", "A wall law with a rate dependence in I as well as in the slip velocity.")
      .def(py::init<double, double, double, double, double, double, double>(), py::arg("mu_pw"),
           py::arg("b1"), py::arg("c_I"), py::arg("b2"), py::arg("c_g"), py::arg("a"), py::arg("m"))
      .def(
          "slip_velocity",
          [](const GeneralizedWallLaw& w, const Array& x, const Array& I) {
            return map_arrays<3>(
                [&](double a, double b) {
                  const Value2 r = w.slip_velocity(a, b);
                  return std::array<double, 3>{r.value, r.d_a, r.d_b};
                },
                x, I);
          },
          py::arg("x"), py::arg("I"));
}

} // namespace granular::wrappers
