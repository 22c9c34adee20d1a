// granular._cpp: the private compiled module. Python code never imports it
// directly except through the public classes of the granular package.
#include "core/error.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace py = pybind11;

namespace granular::wrappers
{
void declare_core(py::module_& m);
void declare_rheology(py::module_& m);
void declare_dem(py::module_& m);
void declare_fv(py::module_& m);
void declare_fv_problems(py::module_& m);
void declare_fv_yield_stress(py::module_& m);
void declare_fv_temperature_shear_cell(py::module_& m);
void declare_fv_flow2d(py::module_& m);
} // namespace granular::wrappers

namespace
{
// Raises the exception class `name` of granular.errors with `message`.
void raise_granular(const char* name, const char* message)
{
  py::object cls = py::module_::import("granular.errors").attr(name);
  PyErr_SetString(cls.ptr(), message);
}
} // namespace

PYBIND11_MODULE(_cpp, m)
{
  m.doc() = "granular native core (private; use the granular package)";
  py::register_exception_translator([](std::exception_ptr p) {
    try
    {
      if (p)
        std::rethrow_exception(p);
    }
    catch (const granular::core::NegativeSlipError& e)
    {
      raise_granular("NegativeSlipError", e.what());
    }
    catch (const granular::core::InvalidArgument& e)
    {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
    catch (const granular::core::PETScError& e)
    {
      raise_granular("PETScError", e.what());
    }
    catch (const granular::core::SUNDIALSError& e)
    {
      raise_granular("SUNDIALSError", e.what());
    }
    catch (const granular::core::SolverError& e)
    {
      // The exception carries the last iterate as a dict of arrays.
      const bool closure = dynamic_cast<const granular::core::ClosureLimitError*>(&e) != nullptr;
      py::object cls =
          py::module_::import("granular.errors").attr(closure ? "ClosureLimitError" : "SolverError");
      py::dict iterate;
      for (const auto& [name, values] : e.last_iterate())
        iterate[py::str(name)] = py::array_t<double>(static_cast<py::ssize_t>(values.size()), values.data());
      py::object error = cls(e.what());
      error.attr("last_iterate") = iterate;
      PyErr_SetObject(cls.ptr(), error.ptr());
    }
    catch (const granular::core::Error& e)
    {
      raise_granular("GranularError", e.what());
    }
  });
  auto core = m.def_submodule("core", "granular::core");
  granular::wrappers::declare_core(core);
  auto rheology = m.def_submodule("rheology", "granular::rheology");
  granular::wrappers::declare_rheology(rheology);
  auto dem = m.def_submodule("dem", "granular::dem");
  granular::wrappers::declare_dem(dem);
  auto fv = m.def_submodule("fv", "granular::fv");
  granular::wrappers::declare_fv_problems(fv);
  granular::wrappers::declare_fv(fv);
  granular::wrappers::declare_fv_yield_stress(fv);
  granular::wrappers::declare_fv_temperature_shear_cell(fv);
  granular::wrappers::declare_fv_flow2d(fv);
}
