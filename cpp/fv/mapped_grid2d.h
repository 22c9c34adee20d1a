// Logically rectangular, body-fitted grids in 2D: nx x ny quadrilateral
// cells whose vertices come from a coordinate mapping (a sloped hopper wall
// is a grid line). Planar (x, y) or axisymmetric (r, z) with x = r: then
// volumes and face areas carry the weight r (per radian), so that the finite
// volume balances are the exact integrals of the axisymmetric equations over
// the swept cells. Optionally periodic in the logical i direction.
#pragma once

#include <array>
#include <vector>

namespace granular::fv
{

struct Point2
{
  double x = 0.0, y = 0.0;
};

inline Point2 operator+(Point2 a, Point2 b) { return {a.x + b.x, a.y + b.y}; }
inline Point2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
inline Point2 operator*(double s, Point2 a) { return {s * a.x, s * a.y}; }
inline double dot(Point2 a, Point2 b) { return a.x * b.x + a.y * b.y; }
double norm(Point2 a);

/// The sides of the logical rectangle, in the order boundary data is given.
enum class Side
{
  west = 0,  ///< i = 0 (the axis of an axisymmetric grid)
  east = 1,  ///< i = nx
  south = 2, ///< j = 0
  north = 3  ///< j = ny
};

/// A cell face: end points a -> b, midpoint, unit normal pointing out of the
/// cell it was asked for, length and (weighted) area.
struct Face
{
  Point2 a, b, mid, normal;
  double length = 0.0, area = 0.0;
};

class MappedGrid2D
{
public:
  /// vertices[j * (nx + 1) + i] is vertex (i, j), i in [0, nx], j in [0, ny];
  /// cells must be convex and counter-clockwise (i to the right, j up).
  /// Periodic in i: vertex (nx, j) is vertex (0, j) shifted by the same
  /// period for every j.
  MappedGrid2D(int nx, int ny, std::vector<Point2> vertices, bool axisymmetric, bool periodic_i);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  bool axisymmetric() const { return axisymmetric_; }
  bool periodic_i() const { return periodic_i_; }

  /// Vertex (i, j); with periodic i any integer i (shifted by periods).
  Point2 vertex(int i, int j) const;
  /// Area centroid of cell (i, j).
  Point2 centroid(int i, int j) const;
  /// Plain area of cell (i, j).
  double area(int i, int j) const;
  /// Volume: the area, or int r dA (per radian) when axisymmetric.
  double volume(int i, int j) const;
  /// Face `side` of cell (i, j), normal out of the cell; area = length, or
  /// int r dl (per radian) when axisymmetric.
  Face face(int i, int j, Side side) const;
  /// Weight of a point in areas and volumes: 1, or r.
  double weight(Point2 p) const { return axisymmetric_ ? p.x : 1.0; }
  /// True when cell (i, j) exists (j in range; i in range or periodic).
  bool has_cell(int i, int j) const;
  /// Number of faces on a side (ny on west/east, nx on south/north).
  int side_faces(Side side) const;

private:
  int nx_, ny_;
  std::vector<Point2> vertices_;
  bool axisymmetric_, periodic_i_;
  Point2 period_{};
};

/// Solves [e1; e2] g = [d1; d2] for the gradient g from two differences
/// along two independent directions (the "diamond" face gradient).
Point2 gradient_from_two_differences(Point2 e1, double d1, Point2 e2, double d2);

} // namespace granular::fv
