#include "fv/mapped_grid2d.h"

#include "core/error.h"

#include <cmath>
#include <string>

namespace granular::fv
{

double norm(Point2 a) { return std::hypot(a.x, a.y); }

MappedGrid2D::MappedGrid2D(int nx, int ny, std::vector<Point2> vertices, bool axisymmetric, bool periodic_i)
    : nx_(nx), ny_(ny), vertices_(std::move(vertices)), axisymmetric_(axisymmetric), periodic_i_(periodic_i)
{
  core::require(nx >= 1, "nx", nx, "[1, inf)");
  core::require(ny >= 1, "ny", ny, "[1, inf)");
  const std::size_t expected = static_cast<std::size_t>(nx + 1) * (ny + 1);
  if (vertices_.size() != expected)
    throw core::InvalidArgument("vertices: " + std::to_string(vertices_.size()) +
                                " given, (nx + 1) (ny + 1) = " + std::to_string(expected) + " needed");
  if (axisymmetric_)
    for (const Point2& p : vertices_)
      core::require(p.x >= -1e-14 * (1.0 + std::abs(p.y)), "vertex r", p.x,
                    "[0, inf) on an axisymmetric grid");
  if (periodic_i_)
  {
    period_ = vertices_[nx] - vertices_[0];
    for (int j = 1; j <= ny; ++j)
    {
      const Point2 s = vertices_[j * (nx + 1) + nx] - vertices_[j * (nx + 1)];
      if (norm(s - period_) > 1e-10 * norm(period_))
        throw core::InvalidArgument("vertices: a grid periodic in i needs the same shift from "
                                    "vertex (0, j) to (nx, j) on every row");
    }
    if (axisymmetric_ && std::abs(period_.x) > 0.0)
      throw core::InvalidArgument("periodic_i: an axisymmetric grid can be periodic only along z");
  }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (!(area(i, j) > 0.0))
        throw core::InvalidArgument("vertices: cell (" + std::to_string(i) + ", " + std::to_string(j) +
                                    ") has no positive area (cells must be counter-clockwise)");
}

bool MappedGrid2D::has_cell(int i, int j) const
{
  return j >= 0 && j < ny_ && (periodic_i_ || (i >= 0 && i < nx_));
}

int MappedGrid2D::side_faces(Side side) const
{
  return (side == Side::west || side == Side::east) ? ny_ : nx_;
}

Point2 MappedGrid2D::vertex(int i, int j) const
{
  if (!periodic_i_ || (i >= 0 && i <= nx_))
    return vertices_[static_cast<std::size_t>(j) * (nx_ + 1) + i];
  const int shift = (i >= 0) ? i / nx_ : -((-i + nx_ - 1) / nx_);
  const int base = i - shift * nx_;
  return vertices_[static_cast<std::size_t>(j) * (nx_ + 1) + base] + static_cast<double>(shift) * period_;
}

double MappedGrid2D::area(int i, int j) const
{
  const Point2 p[4] = {vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1)};
  double a = 0.0;
  for (int k = 0; k < 4; ++k)
    a += p[k].x * p[(k + 1) % 4].y - p[(k + 1) % 4].x * p[k].y;
  return 0.5 * a;
}

Point2 MappedGrid2D::centroid(int i, int j) const
{
  const Point2 p[4] = {vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1)};
  double a = 0.0, cx = 0.0, cy = 0.0;
  for (int k = 0; k < 4; ++k)
  {
    const Point2 q = p[k], r = p[(k + 1) % 4];
    const double c = q.x * r.y - r.x * q.y;
    a += c;
    cx += (q.x + r.x) * c;
    cy += (q.y + r.y) * c;
  }
  return {cx / (3.0 * a), cy / (3.0 * a)};
}

double MappedGrid2D::volume(int i, int j) const
{
  // Pappus: int r dA = A r_centroid.
  return axisymmetric_ ? area(i, j) * centroid(i, j).x : area(i, j);
}

Face MappedGrid2D::face(int i, int j, Side side) const
{
  Face f;
  // End points taken counter-clockwise around the cell, so that the outward
  // normal is (dy, -dx) / length.
  switch (side)
  {
  case Side::south: f.a = vertex(i, j), f.b = vertex(i + 1, j); break;
  case Side::east: f.a = vertex(i + 1, j), f.b = vertex(i + 1, j + 1); break;
  case Side::north: f.a = vertex(i + 1, j + 1), f.b = vertex(i, j + 1); break;
  case Side::west: f.a = vertex(i, j + 1), f.b = vertex(i, j); break;
  }
  const Point2 t = f.b - f.a;
  f.length = norm(t);
  f.normal = {t.y / f.length, -t.x / f.length};
  f.mid = 0.5 * (f.a + f.b);
  f.area = f.length * weight(f.mid); // int r dl over a straight segment
  return f;
}

Point2 gradient_from_two_differences(Point2 e1, double d1, Point2 e2, double d2)
{
  const double det = e1.x * e2.y - e1.y * e2.x;
  return {(d1 * e2.y - d2 * e1.y) / det, (e1.x * d2 - e2.x * d1) / det};
}

} // namespace granular::fv
