// Bindings of the 2D flow solver: mapped grids, generalised-Newtonian
// viscosities and the SNES-based steady solver.
#include "core/error.h"
#include "fv/flow2d.h"
#include "fv/mapped_grid2d.h"
#include "rheology/generalized_newtonian.h"

#include "conversions.h"

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mpi.h>

#include <optional>

namespace py = pybind11;

namespace granular::wrappers
{
using namespace granular::fv;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

namespace
{

py::array_t<double> shaped(const std::vector<double>& v, std::vector<py::ssize_t> shape)
{
  py::array_t<double> a(shape);
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::dict transient_report(const FlowSolveReport& r)
{
  py::dict d;
  d["time_steps"] = r.time_steps;
  d["rejected_steps"] = r.rejected_steps;
  d["newton_iterations"] = r.newton_iterations;
  d["linear_iterations"] = r.linear_iterations;
  d["residual_norm"] = r.residual_norm; // the steady residual at the end
  d["reason"] = r.reason;
  d["simulated_time"] = r.simulated_time;
  d["time"] = r.time;
  return d;
}

/// The conditions of one side's faces, built from named arrays (one value,
/// or one (x, y) pair, per face): what the solver takes for a side.
struct BoundarySide
{
  std::vector<BoundaryFace> faces;
};

using IntArray = py::array_t<int, py::array::c_style | py::array::forcecast>;

BoundarySide boundary_side(IntArray kind, Array velocity, Array slip_length, Array traction,
                           Array wall_friction, Array grain_density, Array grain_size,
                           std::optional<IntArray> theta_kind, std::optional<Array> theta)
{
  const std::size_t n = static_cast<std::size_t>(kind.size());
  const auto need = [n](const char* name, const py::array& a, std::size_t per_face) {
    if (static_cast<std::size_t>(a.size()) != per_face * n)
      throw core::InvalidArgument(std::string("boundary: ") + name + " has " + std::to_string(a.size()) +
                                  " values, " + std::to_string(per_face * n) + " needed (" +
                                  std::to_string(per_face) + " per face)");
  };
  need("velocity", velocity, 2), need("slip_length", slip_length, 1), need("traction", traction, 2);
  need("wall_friction", wall_friction, 1), need("grain_density", grain_density, 1);
  need("grain_size", grain_size, 1);
  if (theta_kind.has_value() != theta.has_value())
    throw core::InvalidArgument("boundary: theta_kind and theta go together");
  if (theta_kind)
    need("theta_kind", *theta_kind, 1), need("theta", *theta, 1);
  BoundarySide side;
  side.faces.resize(n);
  for (std::size_t k = 0; k < n; ++k)
  {
    const int code = kind.data()[k];
    if (code < 0 || code > 4)
      throw core::InvalidArgument("boundary kind = " + std::to_string(code) +
                                  " is outside its valid range 0..4");
    BoundaryFace& f = side.faces[k];
    f.kind = static_cast<BoundaryKind>(code);
    f.velocity = {velocity.data()[2 * k], velocity.data()[2 * k + 1]};
    f.slip_length = slip_length.data()[k];
    f.traction = {traction.data()[2 * k], traction.data()[2 * k + 1]};
    f.wall_friction = wall_friction.data()[k];
    f.grain_density = grain_density.data()[k];
    f.grain_size = grain_size.data()[k];
    if (theta_kind)
    {
      const int tk = theta_kind->data()[k];
      if (tk < 0 || tk > 2)
        throw core::InvalidArgument("theta boundary kind = " + std::to_string(tk) +
                                    " is outside its valid range 0..2");
      f.theta_kind = static_cast<ThetaBoundaryKind>(tk);
      f.theta = theta->data()[k];
    }
  }
  return side;
}

py::tuple pair(Point2 p) { return py::make_tuple(p.x, p.y); }
Point2 point(const py::sequence& s)
{
  if (s.size() != 2)
    throw core::InvalidArgument("an (x, y) pair is needed");
  return {s[0].cast<double>(), s[1].cast<double>()};
}

} // namespace

void declare_fv_flow2d(py::module_& m)
{
  py::class_<MappedGrid2D, std::shared_ptr<MappedGrid2D>>(
      m, "MappedGrid2D",
      "A structured 2D grid of quadrilateral cells (planar or axisymmetric) with its metric: centroids, face "
      "normals, areas, volumes.")
      .def(py::init([](Array vertices, bool axisymmetric, bool periodic_i) {
             if (vertices.ndim() != 3 || vertices.shape(2) != 2)
               throw core::InvalidArgument("vertices: an array of shape (ny + 1, nx + 1, 2) is needed");
             const int ny = static_cast<int>(vertices.shape(0)) - 1;
             const int nx = static_cast<int>(vertices.shape(1)) - 1;
             std::vector<Point2> v(static_cast<std::size_t>(nx + 1) * (ny + 1));
             for (std::size_t k = 0; k < v.size(); ++k)
               v[k] = {vertices.data()[2 * k], vertices.data()[2 * k + 1]};
             return std::make_shared<MappedGrid2D>(nx, ny, std::move(v), axisymmetric, periodic_i);
           }),
           py::arg("vertices"), py::arg("axisymmetric") = false, py::arg("periodic_i") = false)
      .def_property_readonly("nx", &MappedGrid2D::nx)
      .def_property_readonly("ny", &MappedGrid2D::ny)
      .def_property_readonly("axisymmetric", &MappedGrid2D::axisymmetric)
      .def_property_readonly("periodic_i", &MappedGrid2D::periodic_i)
      .def("centroids",
           [](const MappedGrid2D& g) {
             std::vector<double> c;
             for (int j = 0; j < g.ny(); ++j)
               for (int i = 0; i < g.nx(); ++i)
               {
                 const Point2 p = g.centroid(i, j);
                 c.push_back(p.x), c.push_back(p.y);
               }
             return shaped(c, {g.ny(), g.nx(), 2});
           })
      .def("volumes",
           [](const MappedGrid2D& g) {
             std::vector<double> c;
             for (int j = 0; j < g.ny(); ++j)
               for (int i = 0; i < g.nx(); ++i)
                 c.push_back(g.volume(i, j));
             return shaped(c, {g.ny(), g.nx()});
           })
      .def("areas",
           [](const MappedGrid2D& g) {
             std::vector<double> c;
             for (int j = 0; j < g.ny(); ++j)
               for (int i = 0; i < g.nx(); ++i)
                 c.push_back(g.area(i, j));
             return shaped(c, {g.ny(), g.nx()});
           })
      .def(
          "face_geometry",
          [](const MappedGrid2D& g, const std::string& side) {
            // Midpoints (n, 2), outward normals (n, 2), areas (n) of the
            // faces on one side of the logical rectangle.
            const Side s = choose<Side>(
                "side", side,
                {{"west", Side::west}, {"east", Side::east}, {"south", Side::south}, {"north", Side::north}});
            std::vector<double> mid, nrm, area;
            const int n = g.side_faces(s);
            for (int k = 0; k < n; ++k)
            {
              const int i = s == Side::west ? 0 : s == Side::east ? g.nx() - 1 : k;
              const int j = s == Side::south ? 0 : s == Side::north ? g.ny() - 1 : k;
              const Face f = g.face(i, j, s);
              mid.push_back(f.mid.x), mid.push_back(f.mid.y);
              nrm.push_back(f.normal.x), nrm.push_back(f.normal.y);
              area.push_back(f.area);
            }
            return py::make_tuple(shaped(mid, {n, 2}), shaped(nrm, {n, 2}), as_array(area));
          },
          py::arg("side"))
      .def("interior_face_midpoints", [](const MappedGrid2D& g) {
        // i-faces ((ny, nx + 1, 2): face (i, j) west of cell (i, j)) and
        // j-faces ((ny + 1, nx, 2): face (i, j) south of cell (i, j)).
        std::vector<double> fi, fj;
        for (int j = 0; j < g.ny(); ++j)
          for (int i = 0; i <= g.nx(); ++i)
          {
            const Point2 p = 0.5 * (g.vertex(i, j) + g.vertex(i, j + 1));
            fi.push_back(p.x), fi.push_back(p.y);
          }
        for (int j = 0; j <= g.ny(); ++j)
          for (int i = 0; i < g.nx(); ++i)
          {
            const Point2 p = 0.5 * (g.vertex(i, j) + g.vertex(i + 1, j));
            fj.push_back(p.x), fj.push_back(p.y);
          }
        return py::make_tuple(shaped(fi, {g.ny(), g.nx() + 1, 2}), shaped(fj, {g.ny() + 1, g.nx(), 2}));
      });

  // The boundary kinds, for Python's condition classes (one source of the codes).
  py::enum_<BoundaryKind>(m, "BoundaryKind")
      .value("velocity", BoundaryKind::velocity)
      .value("navier_slip", BoundaryKind::navier_slip)
      .value("traction", BoundaryKind::traction)
      .value("symmetry", BoundaryKind::symmetry)
      .value("friction", BoundaryKind::friction);
  py::enum_<ThetaBoundaryKind>(m, "ThetaBoundaryKind")
      .value("insulated", ThetaBoundaryKind::insulated)
      .value("fixed", ThetaBoundaryKind::fixed)
      .value("wall_law", ThetaBoundaryKind::wall_law);

  py::class_<BoundaryFace>(m, "BoundaryFace",
                           "The condition on one boundary face: its kind and the data that kind reads (each "
                           "member one meaning; the others zero).")
      .def(py::init([](BoundaryKind kind, const py::sequence& velocity, double slip_length,
                       const py::sequence& traction, double wall_friction, double grain_density,
                       double grain_size, ThetaBoundaryKind theta_kind, double theta) {
             BoundaryFace f;
             f.kind = kind, f.velocity = point(velocity), f.slip_length = slip_length;
             f.traction = point(traction), f.wall_friction = wall_friction, f.grain_density = grain_density;
             f.grain_size = grain_size, f.theta_kind = theta_kind, f.theta = theta;
             return f;
           }),
           py::arg("kind"), py::arg("velocity") = py::make_tuple(0.0, 0.0), py::arg("slip_length") = 0.0,
           py::arg("traction") = py::make_tuple(0.0, 0.0), py::arg("wall_friction") = 0.0,
           py::arg("grain_density") = 0.0, py::arg("grain_size") = 0.0,
           py::arg("theta_kind") = ThetaBoundaryKind::insulated, py::arg("theta") = 0.0)
      .def_readwrite("kind", &BoundaryFace::kind)
      .def_property(
          "velocity", [](const BoundaryFace& f) { return pair(f.velocity); },
          [](BoundaryFace& f, const py::sequence& v) { f.velocity = point(v); },
          "velocity: the imposed velocity; navier_slip: the wall's [m/s]")
      .def_readwrite("slip_length", &BoundaryFace::slip_length, "navier_slip: lambda [m]")
      .def_property(
          "traction", [](const BoundaryFace& f) { return pair(f.traction); },
          [](BoundaryFace& f, const py::sequence& v) { f.traction = point(v); },
          "traction: the imposed sigma.n [Pa]")
      .def_readwrite("wall_friction", &BoundaryFace::wall_friction,
                     "friction: the constant mu_w; 0: the problem's wall law")
      .def_readwrite("grain_density", &BoundaryFace::grain_density,
                     "friction with a wall law: rho_p [kg/m^3]")
      .def_readwrite("grain_size", &BoundaryFace::grain_size,
                     "friction with a wall law: d of I (0: I = 0) [m]")
      .def_readwrite("theta_kind", &BoundaryFace::theta_kind)
      .def_readwrite("theta", &BoundaryFace::theta, "fixed theta [m^2/s^2]");

  py::class_<BoundarySide>(m, "BoundarySide",
                           "The conditions of one side's faces, from named arrays with one value (velocity, "
                           "traction: one (x, y) pair) per face.")
      .def(py::init(&boundary_side), py::arg("kind"), py::arg("velocity"), py::arg("slip_length"),
           py::arg("traction"), py::arg("wall_friction"), py::arg("grain_density"), py::arg("grain_size"),
           py::arg("theta_kind") = std::nullopt, py::arg("theta") = std::nullopt)
      .def("__len__", [](const BoundarySide& b) { return b.faces.size(); })
      .def(
          "__getitem__",
          [](const BoundarySide& b, py::ssize_t k) {
            const auto n = static_cast<py::ssize_t>(b.faces.size());
            if (k < 0)
              k += n;
            if (k < 0 || k >= n)
              throw py::index_error("face " + std::to_string(k) + " of " + std::to_string(n));
            return b.faces[static_cast<std::size_t>(k)];
          },
          py::arg("face"));

  using GN = rheology::GeneralizedNewtonian;
  py::class_<GN>(m, "GeneralizedNewtonian",
                 "The viscosity of a generalised Newtonian fluid (Newtonian, Bingham, Herschel-Bulkley, "
                 "mu(I)) with its regularisation.")
      .def(py::init([](const std::string& kind, double viscosity, double yield_stress, double consistency,
                       double exponent, std::shared_ptr<const rheology::FrictionLaw> law, double d,
                       double rho_p, double shear_rate_min, double viscosity_max, double viscosity_min,
                       double pressure_smoothing) {
             GN v;
             v.kind = choose<GN::Kind>("kind", kind,
                                       {{"newtonian", GN::Kind::newtonian},
                                        {"bingham", GN::Kind::bingham},
                                        {"herschel_bulkley", GN::Kind::herschel_bulkley},
                                        {"mu_i", GN::Kind::mu_i}});
             v.viscosity = viscosity, v.yield_stress = yield_stress, v.consistency = consistency;
             v.exponent = exponent, v.law = std::move(law), v.d = d, v.rho_p = rho_p;
             v.shear_rate_min = shear_rate_min, v.viscosity_max = viscosity_max;
             v.viscosity_min = viscosity_min, v.pressure_smoothing = pressure_smoothing;
             v.validate();
             return v;
           }),
           py::arg("kind"), py::arg("viscosity") = 1.0, py::arg("yield_stress") = 0.0,
           py::arg("consistency") = 1.0, py::arg("exponent") = 1.0, py::arg("law") = nullptr,
           py::arg("d") = 0.0, py::arg("rho_p") = 0.0, py::arg("shear_rate_min") = 0.0,
           py::arg("viscosity_max") = 0.0, py::arg("viscosity_min") = 0.0,
           py::arg("pressure_smoothing") = 0.0)
      .def(
          "__call__",
          [](const GN& v, Array gd, Array p) {
            std::vector<double> a = as_vector(gd), b = as_vector(p), out(a.size());
            if (b.size() != a.size())
              throw core::InvalidArgument("shear_rate and p must have the same size");
            for (std::size_t k = 0; k < a.size(); ++k)
              out[k] = v(a[k], b[k]);
            return as_array(out);
          },
          py::arg("gd"), py::arg("p"))
      .def_property_readonly("name", &GN::name);

  py::class_<TemperatureModel2D>(m, "TemperatureModel2D",
                                 "Parameters of the 2D granular-temperature model (Eyring viscosity in "
                                 "theta, conduction, frictional cooling).")
      .def(py::init([](double rho, double d, double eta_0, double k_0, double theta_star, double friction,
                       double viscosity_max, double heat_capacity, double shear_rate_min) {
             TemperatureModel2D t;
             t.enabled = true;
             t.rho = rho, t.d = d, t.eta_0 = eta_0, t.k_0 = k_0, t.theta_star = theta_star;
             t.friction = friction, t.viscosity_max = viscosity_max, t.heat_capacity = heat_capacity;
             t.shear_rate_min = shear_rate_min;
             return t;
           }),
           py::arg("rho"), py::arg("d"), py::arg("eta_0"), py::arg("k_0"), py::arg("theta_star"),
           py::arg("friction"), py::arg("viscosity_max") = 1e6, py::arg("heat_capacity") = 1.5,
           py::arg("shear_rate_min") = 1e-3);

  py::class_<FlowState2D, std::shared_ptr<FlowState2D>>(
      m, "FlowState2D", "A 2D solver's state and time, kept distributed as the solver holds it")
      .def_readonly("time", &FlowState2D::time);

  py::class_<FlowSolver2D>(m, "FlowSolver2D",
                           "The 2D finite-volume solver (PETSc DMDA, SNES, TS): steady Newton with "
                           "pseudo-transient continuation, transients, exact Jacobian.")
      .def(py::init([](long comm_f, std::shared_ptr<const MappedGrid2D> grid, const GN& viscosity,
                       Array body_force, Array factor_cells, Array factor_i, Array factor_j,
                       py::tuple boundary, bool pin_pressure, double pressure_reference, double stabilisation,
                       double reference_viscosity, const std::string& prefix,
                       std::optional<TemperatureModel2D> temperature,
                       std::shared_ptr<const rheology::WallLaw> wall_law, py::object mask,
                       py::object mask_boundary, double density, bool inertia) {
             FlowProblem2D pr;
             pr.grid = std::move(grid);
             pr.viscosity = viscosity;
             if (temperature)
               pr.temperature = *temperature;
             pr.wall_law = std::move(wall_law);
             pr.density = density;
             pr.inertia = inertia;
             if (!mask.is_none())
             {
               const auto m = mask.cast<py::array_t<int, py::array::c_style | py::array::forcecast>>();
               pr.mask.assign(m.data(), m.data() + m.size());
               const BoundarySide& mb = mask_boundary.cast<const BoundarySide&>();
               if (mb.faces.size() != 1)
                 throw core::InvalidArgument("mask_boundary: one condition for all obstacle faces");
               pr.mask_boundary = mb.faces[0];
             }
             pr.body_force = as_vector(body_force);
             pr.viscosity_factor_cells = as_vector(factor_cells);
             pr.viscosity_factor_i_faces = as_vector(factor_i);
             pr.viscosity_factor_j_faces = as_vector(factor_j);
             if (boundary.size() != 4)
               throw core::InvalidArgument("boundary: four sides (west, east, south, north) needed");
             for (int s = 0; s < 4; ++s)
               pr.boundary[s] = boundary[s].is_none() ? std::vector<BoundaryFace>{}
                                                      : boundary[s].cast<const BoundarySide&>().faces;
             pr.pin_pressure = pin_pressure;
             pr.pressure_reference = pressure_reference;
             pr.pressure_stabilisation = stabilisation;
             pr.reference_viscosity = reference_viscosity;
             return std::make_unique<FlowSolver2D>(MPI_Comm_f2c(static_cast<MPI_Fint>(comm_f)), std::move(pr),
                                                   prefix);
           }),
           py::arg("comm"), py::arg("grid"), py::arg("viscosity"), py::arg("body_force"),
           py::arg("viscosity_factor_cells"), py::arg("viscosity_factor_i_faces"),
           py::arg("viscosity_factor_j_faces"), py::arg("boundary"), py::arg("pin_pressure"),
           py::arg("pressure_reference"), py::arg("pressure_stabilisation"), py::arg("reference_viscosity"),
           py::arg("prefix"), py::arg("temperature") = std::nullopt, py::arg("wall_law") = nullptr,
           py::arg("mask") = py::none(), py::arg("mask_boundary") = py::none(), py::arg("density") = 0.0,
           py::arg("inertia") = false)
      .def(
          "solve",
          [](FlowSolver2D& s, int pseudo_transient_steps) {
            const FlowSolveReport r = s.solve(pseudo_transient_steps);
            py::dict d;
            d["converged"] = r.converged;
            d["newton_iterations"] = r.newton_iterations;
            d["pseudo_transient_steps"] = r.pseudo_transient_steps;
            d["linear_iterations"] = r.linear_iterations;
            d["initial_residual_norm"] = r.initial_residual_norm;
            d["residual_norm"] = r.residual_norm;
            d["reason"] = r.reason;
            d["time"] = r.time;
            d["linear_solver"] = r.linear_solver;
            return d;
          },
          py::arg("pseudo_transient_steps") = -1)
      .def(
          "advance",
          [](FlowSolver2D& s, double duration, double dt, const std::string& method,
             const std::function<void(double, int)>& on_step) {
            return transient_report(s.advance(duration, dt, method, on_step));
          },
          py::arg("duration"), py::arg("dt"), py::arg("method"), py::arg("on_step") = nullptr,
          "Integrates over duration in steps of dt; on_step(time, steps) after each accepted step")
      .def(
          "step", [](FlowSolver2D& s, double dt) { return transient_report(s.step(dt)); }, py::arg("dt"))
      .def_property("time", &FlowSolver2D::time, &FlowSolver2D::set_time)
      .def("state",
           [](const FlowSolver2D& s) {
             const auto& g = *s.problem().grid;
             return shaped(s.state(), {g.ny(), g.nx(), s.dof()});
           })
      .def(
          "set_state", [](FlowSolver2D& s, Array a) { s.set_state(as_vector(a)); }, py::arg("a"))
      .def("snapshot", &FlowSolver2D::snapshot, "The state and time, kept distributed (no gather)")
      .def("restore", &FlowSolver2D::restore, py::arg("snapshot"), "Back to a snapshot of this solver")
      .def("scale_velocity", &FlowSolver2D::scale_velocity, py::arg("factor"),
           "Multiplies the velocity of every cell by factor")
      .def("prolong_from", &FlowSolver2D::prolong_from, py::arg("coarse"),
           "The state prolongated from a solver on the nested grid half as fine")
      .def("residual",
           [](const FlowSolver2D& s) {
             const auto& g = *s.problem().grid;
             return shaped(s.residual(), {g.ny(), g.nx(), s.dof()});
           })
      .def("cell_viscosity",
           [](const FlowSolver2D& s) {
             const auto& g = *s.problem().grid;
             return shaped(s.cell_viscosity(), {g.ny(), g.nx()});
           })
      .def_property_readonly("dof", &FlowSolver2D::dof)
      .def(
          "boundary_values",
          [](const FlowSolver2D& s, const std::string& side) {
            // Per face: u, v, p, t_x, t_y (sigma.n, n out of the domain), theta.
            const Side sd = choose<Side>(
                "side", side,
                {{"west", Side::west}, {"east", Side::east}, {"south", Side::south}, {"north", Side::north}});
            const std::vector<double> v = s.boundary_values(sd);
            return shaped(v, {static_cast<py::ssize_t>(v.size() / 6), 6});
          },
          py::arg("side"))
      .def("set_viscosity", &FlowSolver2D::set_viscosity, py::arg("viscosity"))
      .def("set_temperature", &FlowSolver2D::set_temperature, py::arg("model"))
      .def(
          "set_boundary",
          [](FlowSolver2D& s, const std::string& side, const BoundarySide& faces) {
            const Side sd = choose<Side>(
                "side", side,
                {{"west", Side::west}, {"east", Side::east}, {"south", Side::south}, {"north", Side::north}});
            s.set_boundary(sd, faces.faces);
          },
          py::arg("side"), py::arg("faces"))
      .def("time_residual", &FlowSolver2D::time_residual, py::arg("repeats"))
      .def("time_jacobian", &FlowSolver2D::time_jacobian, py::arg("repeats"), py::arg("exact") = true)
      .def_property_readonly("jacobian_directions", &FlowSolver2D::jacobian_directions,
                             "Directional derivatives per pass of the exact Jacobian (its merged colours)")
      .def("jacobian_discrepancy", &FlowSolver2D::jacobian_discrepancy)
      .def_property_readonly("exact_jacobian", &FlowSolver2D::exact_jacobian)
      .def("ownership", &FlowSolver2D::ownership);
}

} // namespace granular::wrappers
