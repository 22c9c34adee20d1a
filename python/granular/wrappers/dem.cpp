// Bindings of granular::dem: force distributions and the stochastic wall
// model.
#include "array_map.h"

#include "dem_stochastic/force_distribution.h"
#include "dem_stochastic/wall_model.h"

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace granular::wrappers
{
using namespace granular::dem;
using A1 = std::array<double, 1>;

namespace
{
py::dict integrals_dict(const Integrals& i)
{
  py::dict d;
  d["time"] = i.time;
  d["V"] = i.V;
  d["V2"] = i.V2;
  d["stuck"] = i.stuck;
  d["impulse"] = i.impulse;
  d["events"] = i.events;
  return d;
}
} // namespace

void declare_dem(py::module_& m)
{
  py::class_<ForceDistribution, std::shared_ptr<ForceDistribution>>(
      m, "ForceDistribution",
      "Distribution of the normalised normal force P on a wall contact (mean 1): pdf, cdf, quantile, "
      "sampling.")
      .def(
          "pdf",
          [](const ForceDistribution& d, const Array& f) {
            return map_arrays<1>([&](double x) { return A1{d.pdf(x)}; }, f);
          },
          py::arg("f"))
      .def(
          "cdf",
          [](const ForceDistribution& d, const Array& f) {
            return map_arrays<1>([&](double x) { return A1{d.cdf(x)}; }, f);
          },
          py::arg("f"))
      .def(
          "quantile",
          [](const ForceDistribution& d, const Array& u) {
            return map_arrays<1>([&](double x) { return A1{d.quantile(x)}; }, u);
          },
          py::arg("u"))
      .def(
          "sample",
          [](const ForceDistribution& d, std::uint64_t seed, std::uint64_t stream, Eigen::Index n) {
            Random rng(seed, stream);
            Eigen::ArrayXd out(n);
            d.sample(rng, out);
            return out;
          },
          py::arg("seed"), py::arg("stream"), py::arg("n"))
      .def_property_readonly("name", &ForceDistribution::name);

  py::class_<AnalyticDistribution, ForceDistribution, std::shared_ptr<AnalyticDistribution>>(
      m, "AnalyticDistribution",
      "A force distribution with a closed-form density (its quantile by inversion of the CDF).")
      .def(
          "quantile_exact",
          [](const AnalyticDistribution& d, const Array& u) {
            return map_arrays<1>([&](double x) { return A1{d.quantile_exact(x)}; }, u);
          },
          py::arg("u"))
      .def_property_readonly("raw_mean", &AnalyticDistribution::raw_mean);
  py::class_<MuethDistribution, AnalyticDistribution, std::shared_ptr<MuethDistribution>>(
      m, "MuethDistribution",
      "The normal-force distribution measured by Mueth et al. (1998) at a confining wall.")
      .def(py::init<double, double, double>(), py::arg("a"), py::arg("b"), py::arg("beta"))
      .def_property_readonly("raw_normalisation", &MuethDistribution::raw_normalisation);
  py::class_<HalfGaussianDistribution, AnalyticDistribution, std::shared_ptr<HalfGaussianDistribution>>(
      m, "HalfGaussianDistribution", "A half-Gaussian normal-force distribution of mean 1.")
      .def(py::init<>());
  py::class_<ExponentialDistribution, ForceDistribution, std::shared_ptr<ExponentialDistribution>>(
      m, "ExponentialDistribution", "An exponential normal-force distribution of mean 1.")
      .def(py::init<>());
  py::class_<TabulatedDistribution, ForceDistribution, std::shared_ptr<TabulatedDistribution>>(
      m, "TabulatedDistribution",
      "A normal-force distribution from a tabulated density, normalised to mean 1.")
      .def(py::init<std::vector<double>, std::vector<double>>(), py::arg("x"), py::arg("pdf"));
  py::class_<EmpiricalDistribution, ForceDistribution, std::shared_ptr<EmpiricalDistribution>>(
      m, "EmpiricalDistribution",
      "A normal-force distribution from samples (their empirical CDF, rescaled to mean 1).")
      .def(py::init<std::vector<double>>(), py::arg("samples"));

  py::class_<StochasticWallModel>(m, "StochasticWallModel",
                                  "Stick-slip of grains on a frictional wall under a fluctuating normal "
                                  "force (MODELS 3): ensemble statistics of the slip velocity.")
      .def(py::init<std::shared_ptr<const ForceDistribution>, double, double>(), py::arg("distribution"),
           py::arg("static_ratio"), py::arg("node_spacing"))
      .def(
          "integrate_path",
          [](const StochasticWallModel& w, double T, const std::vector<double>& nodes, double V0) {
            const PathResult r = w.integrate_path(T, nodes, V0);
            py::dict d = integrals_dict(r.totals);
            d["V_end"] = r.V_end;
            d["stuck_end"] = r.stuck_end;
            return d;
          },
          py::arg("T"), py::arg("nodes"), py::arg("V0") = 0.0)
      .def(
          "run",
          [](const StochasticWallModel& w, double T, double duration, int grains, int blocks, double burn_in,
             std::uint64_t seed, std::uint64_t stream) {
            RunStatistics s;
            {
              py::gil_scoped_release release;
              s = w.run(T, duration, grains, blocks, burn_in, seed, stream);
            }
            py::dict d;
            d["T_prime"] = s.T;
            d["V_mean"] = s.V_mean;
            d["V_mean_err"] = s.V_mean_err;
            d["V2_mean"] = s.V2_mean;
            d["V_var"] = s.V_var;
            d["V_var_err"] = s.V_var_err;
            d["stick_fraction"] = s.stick_fraction;
            d["stick_fraction_err"] = s.stick_fraction_err;
            d["V_mean_first_half"] = s.V_mean_first_half;
            d["V_mean_second_half"] = s.V_mean_second_half;
            d["converged"] = s.converged;
            d["segments"] = s.segments;
            d["events"] = s.events;
            d["samples"] = s.samples;
            d["block_V"] = s.block_V;
            d["block_V2"] = s.block_V2;
            d["block_stuck"] = s.block_stuck;
            return d;
          },
          py::arg("T"), py::arg("duration"), py::arg("grains"), py::arg("blocks"), py::arg("burn_in"),
          py::arg("seed"), py::arg("stream"))
      .def_property_readonly("static_ratio", &StochasticWallModel::static_ratio)
      .def_property_readonly("node_spacing", &StochasticWallModel::node_spacing);
}

} // namespace granular::wrappers
