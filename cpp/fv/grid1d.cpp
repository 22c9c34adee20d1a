#include "fv/grid1d.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>

namespace granular::fv
{

Grid1D graded_grid(double L, int n, Cluster cluster, double strength)
{
  core::require(std::isfinite(L) && L > 0.0, "length", L, "(0, inf) m");
  core::require(n >= 2, "cells", n, "[2, inf)");
  core::require(std::isfinite(strength) && strength >= 0.0 && strength <= 10.0, "grading", strength,
                "[0, 10]");
  Grid1D g;
  g.faces.resize(n + 1);
  const double b = strength;
  for (int i = 0; i <= n; ++i)
  {
    const double xi = static_cast<double>(i) / n;
    double x = xi;
    if (b > 0.0)
    {
      switch (cluster)
      {
      case Cluster::none: break;
      case Cluster::end: x = std::tanh(b * xi) / std::tanh(b); break;
      case Cluster::start: x = 1.0 - std::tanh(b * (1.0 - xi)) / std::tanh(b); break;
      case Cluster::both: x = 0.5 * (1.0 + std::tanh(b * (2.0 * xi - 1.0)) / std::tanh(b)); break;
      }
    }
    g.faces[i] = L * x;
  }
  g.faces.front() = 0.0;
  g.faces.back() = L;
  g.centres.resize(n);
  for (int i = 0; i < n; ++i)
    g.centres[i] = 0.5 * (g.faces[i] + g.faces[i + 1]);
  return g;
}

std::vector<double> cell_widths(const Grid1D& grid)
{
  std::vector<double> h;
  for (int i = 0; i < grid.cells(); ++i)
    h.push_back(grid.faces[i + 1] - grid.faces[i]);
  return h;
}

std::vector<double> face_distances(const Grid1D& grid)
{
  const int n = grid.cells();
  std::vector<double> dz{grid.centres[0] - grid.faces[0]};
  for (int j = 1; j < n; ++j)
    dz.push_back(grid.centres[j] - grid.centres[j - 1]);
  dz.push_back(grid.faces[n] - grid.centres[n - 1]);
  return dz;
}

double interpolate(double x, const std::vector<double>& xs, const std::vector<double>& v)
{
  if (x <= xs.front())
    return v.front();
  if (x >= xs.back())
    return v.back();
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
  const double t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
  return v[k - 1] + t * (v[k] - v[k - 1]);
}

Cluster parse_cluster(const std::string& name)
{
  if (name == "none")
    return Cluster::none;
  if (name == "start")
    return Cluster::start;
  if (name == "end")
    return Cluster::end;
  if (name == "both")
    return Cluster::both;
  throw core::InvalidArgument("cluster = '" + name + "' is not one of none, start, end, both");
}

} // namespace granular::fv
