// Evaluation of pointwise laws over NumPy arrays: Python broadcasts the
// inputs and passes flat contiguous arrays of equal length; one C++ loop
// evaluates the law and writes an (n_out, n) array (value, derivatives...).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <stdexcept>
#include <utility>

namespace granular::wrappers
{
namespace py = pybind11;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

namespace detail
{
template <std::size_t NOut, class F, std::size_t... K, class... A>
py::array_t<double> map_impl(F&& f, std::index_sequence<K...>, const A&... arrays)
{
  const py::ssize_t n = std::get<0>(std::forward_as_tuple(arrays...)).size();
  if (((arrays.size() != n) || ...))
    throw std::invalid_argument("inputs must have the same length");
  const std::array<const double*, sizeof...(A)> in{arrays.data()...};
  py::array_t<double> out({static_cast<py::ssize_t>(NOut), n});
  double* o = out.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i)
  {
    const std::array<double, NOut> r = f(in[K][i]...);
    for (std::size_t j = 0; j < NOut; ++j)
      o[j * n + i] = r[j];
  }
  return out;
}
} // namespace detail

/// Applies f(double...) -> std::array<double, NOut> elementwise.
template <std::size_t NOut, class F, class... A>
py::array_t<double> map_arrays(F&& f, const A&... arrays)
{
  return detail::map_impl<NOut>(std::forward<F>(f), std::index_sequence_for<A...>{}, arrays...);
}

} // namespace granular::wrappers
