// Graded one-dimensional grids: faces on [0, L], clustered by tanh
// stretching towards one end, both ends, or neither.
#pragma once

#include <string>
#include <vector>

namespace granular::fv
{

enum class Cluster
{
  none,
  start,
  end,
  both
};

struct Grid1D
{
  std::vector<double> faces;   ///< n + 1 face positions, faces[0] = 0
  std::vector<double> centres; ///< n cell centres
  int cells() const { return static_cast<int>(centres.size()); }
};

/// n cells on [0, L]; strength 0 is uniform, larger values cluster more
/// (the end cell is about strength^2/... times smaller; 2-3 is typical).
Grid1D graded_grid(double L, int n, Cluster cluster, double strength);

Cluster parse_cluster(const std::string& name);

/// Cell widths h_i = faces[i+1] - faces[i].
std::vector<double> cell_widths(const Grid1D& grid);

/// Distances across each face between the values either side of it, for
/// cell-centred gradients: centre to centre inside, wall to first centre at
/// the two boundary faces (n + 1 values).
std::vector<double> face_distances(const Grid1D& grid);

/// Linear interpolation of v (given at the increasing points xs) at x,
/// constant beyond the ends.
double interpolate(double x, const std::vector<double>& xs, const std::vector<double>& v);

} // namespace granular::fv
