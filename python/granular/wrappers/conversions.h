// Conversions shared by the solver bindings: std::vector to NumPy, and
// string options to enums with an error naming the parameter and choices.
#pragma once

#include "core/error.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace granular::wrappers
{
namespace py = pybind11;

inline py::array_t<double> as_array(const std::vector<double>& v)
{
  return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
}

inline std::vector<double> as_vector(const py::array_t<double, py::array::c_style | py::array::forcecast>& a)
{
  return std::vector<double>(a.data(), a.data() + a.size());
}

/// The enum value named `value` among `choices`, or an error naming the
/// parameter and the valid names.
template <class E>
E choose(const char* parameter, const std::string& value,
         std::initializer_list<std::pair<const char*, E>> choices)
{
  std::string names;
  for (const auto& [name, e] : choices)
  {
    if (value == name)
      return e;
    names += (names.empty() ? "" : ", ") + std::string(name);
  }
  throw granular::core::InvalidArgument(std::string(parameter) + " = '" + value + "' is not one of " + names);
}

} // namespace granular::wrappers
