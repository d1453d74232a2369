// SPDX-License-Identifier: MIT
// Python bindings of pkg/mc: the Monte Carlo overlap relaxation (He et al. 1999, extended).
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>
#include <vector>

#include "convert.hpp"
#include "options.hpp"
#include "mc/mc_packing.hpp"

namespace polyell::py {

namespace {

std::vector<std::array<double, 6>> semi_axes_rows(const pyb::handle& obj) {
  bool single = false;
  const Array rows = to_rows(obj, 6, "semi_axes", &single);
  std::vector<std::array<double, 6>> out(static_cast<std::size_t>(rows.shape(0)));
  const double* d = rows.data();
  for (std::size_t i = 0; i < out.size(); ++i)
    for (int k = 0; k < 6; ++k) out[i][k] = d[6 * i + k];
  return out;
}

Vec3 box_vector(const pyb::handle& obj, const char* what) {
  if (pyb::isinstance<pyb::float_>(obj) || pyb::isinstance<pyb::int_>(obj)) {
    const double s = obj.cast<double>();
    return {s, s, s};
  }
  return to_vec3(obj, what);
}

pyb::array_t<double> vector_array(const std::vector<double>& v) {
  pyb::array_t<double> out(pyb::ssize_t(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

double gap_or_default(const MonteCarloPacking& mc, const pyb::object& gap) {
  if (!gap.is_none()) return gap.cast<double>();
  double mean = 0.0;
  for (const auto& s : mc.shapes()) mean += s.equivalent_radius();
  return 1e-2 * mean / static_cast<double>(mc.size());
}

}  // namespace

void bind_mc(pyb::module_& m) {
  pyb::class_<MonteCarloPacking>(m, "MonteCarloPacking", R"doc(
Monte Carlo overlap relaxation (He, Ekere & Cai 1999, extended to poly-ellipsoids with
rotations). Particles start with uniform random centroids and orientations in the cube of
side L0 = (sum v / phi0)^(1/3) (or at the given ``positions``/``orientations`` in the box
``box_lo``/``box_size``). Each step every overlapping particle i moves by
omega * combine_j t_ij, t_ij = s w_ij Delta (Delta: from i's contact point to j's), and rotates
by omega * combine_j m_i I_i^-1 (d_i x t_ij); s <= 1 makes the pair's first-order separation
exactly the overlap when rotations are on (s = 1 when off). The box (and the positions with
it) grows on the ``growth`` schedule, checked every growth_window steps: "adaptive" (default:
x(1 + growth_rate * eps) when eps fell by less than the fraction growth_progress over the
window), "stall" (x(1 + growth_rate) on the same condition), "proportional"
(x(1 + growth_rate * eps) every step), "fixed" (x(1 + growth_rate) every step) or "none". Mean relative overlap eps = mean over
overlapping pairs of depth/(R_i+R_j), R = volume-equivalent radius (walls: depth/(2R_i)).
Below finish_overlap the finish takes over: "fire" (default) minimises the overlap energy at
fixed volume by FIRE and rescales the box at each minimum (O'Hern et al. 2003) until a minimum
keeps tolerance/10 <= eps <= tolerance: converged = jammed (an overlap-free start too is
compressed until it jams); "least-squares" combines the moves by
least squares with the growth going on: converged when eps < tolerance.

Options (McOptions fields, by keyword or ``options=``): boundary "periodic"|"walls"; weight "pair" (w_ij = m_j/(m_i+m_j)) | "as-written"
(m_i/(m_i+m_j)); combine "sum"|"average" (1/n_i); update "jacobi" (parallel, order-free)
| "sequential" (Gauss-Seidel in index order); relaxation omega in (0, 2]; max_rotation: cap
on one step's angle (rad); skin, max_skin: bounds of the neighbour-list skin as multiples of
the mean equivalent radius (it widens x1.2 after a list that lasted <= 2 steps and narrows
after one that lasted >= 4; max_skin = skin fixes it); kernel_tolerance: the relaxation's
contact-kernel residual, relative to the pair's size (depth error ~ its square; contacts()
always uses 1e-8); threads: 0 = OpenMP default. Results are bitwise reproducible for a seed,
independent of the thread count.)doc")
      .def(pyb::init([](const pyb::object& semi_axes, std::uint64_t seed,
                        const pyb::object& options, const pyb::object& positions,
                        const pyb::object& orientations, const pyb::object& box_size,
                        const pyb::object& box_lo, const pyb::kwargs& overrides) {
             const McOptions o = mc_options(options, overrides, "MonteCarloPacking");
             const auto axes = semi_axes_rows(semi_axes);
             const bool given = !positions.is_none() || !orientations.is_none() ||
                                !box_size.is_none();
             if (!given) {
               if (!box_lo.is_none())
                 throw std::invalid_argument("box_lo needs positions, orientations and box_size");
               return new MonteCarloPacking(axes, seed, o);
             }
             if (positions.is_none() || orientations.is_none() || box_size.is_none())
               throw std::invalid_argument(
                   "positions, orientations and box_size must be given together");
             const Vec3 lo = box_lo.is_none() ? Vec3{} : box_vector(box_lo, "box_lo");
             return new MonteCarloPacking(axes, to_vec3_rows(positions, "positions"),
                                          to_quat_rows(orientations, "orientations"), lo,
                                          box_vector(box_size, "box_size"), o);
           }),
           pyb::arg("semi_axes"), pyb::arg("seed") = 0, pyb::arg("options") = pyb::none(),
           pyb::arg("positions") = pyb::none(), pyb::arg("orientations") = pyb::none(),
           pyb::arg("box_size") = pyb::none(), pyb::arg("box_lo") = pyb::none(),
           "MonteCarloPacking(semi_axes, seed=0, options=McOptions(), positions=None, "
           "orientations=None, box_size=None, box_lo=None, **fields): the options are "
           "``options`` (default McOptions()) with any McOptions field given by keyword "
           "changed, e.g. ``MonteCarloPacking(a, seed=1, tolerance=1e-5, boundary=\"walls\")``.")
      .def_property_readonly("options", &MonteCarloPacking::options,
                             "the McOptions of this relaxation (a copy)")
      .def(
          "step",
          [](MonteCarloPacking& mc, long k) {
            if (k < 0) throw std::invalid_argument("k must be >= 0, got " + std::to_string(k));
            pyb::gil_scoped_release release;
            return mc.step(k);
          },
          pyb::arg("k") = 1, "Up to k steps (fewer if it converges); returns the number taken.")
      .def(
          "run",
          [](MonteCarloPacking& mc, long max_steps, const pyb::object& callback) {
            if (max_steps < 0)
              throw std::invalid_argument("max_steps must be >= 0, got " + std::to_string(max_steps));
            for (long s = 0; s < max_steps && !mc.converged(); ++s) {
              {
                pyb::gil_scoped_release release;
                mc.step(1);
              }
              if (!callback.is_none()) {
                const pyb::object r = callback(pyb::cast(&mc, pyb::return_value_policy::reference));
                if (!r.is_none() && !r.cast<bool>()) break;
              }
            }
            return mc.converged();
          },
          pyb::arg("max_steps") = 100000, pyb::arg("callback") = pyb::none(),
          "Step until converged or max_steps; callback(mc) after each step, returning False "
          "stops. Returns True when converged.")
      .def_property_readonly("n", &MonteCarloPacking::size)
      .def_property_readonly("positions", [](const MonteCarloPacking& mc) { return from_vec3_rows(mc.positions()); },
                             "(n, 3) centroids, world, m")
      .def_property_readonly(
          "orientations",
          [](const MonteCarloPacking& mc) {
            const std::vector<Quat> q = mc.orientations();  // user order
            pyb::array_t<double> out(std::vector<pyb::ssize_t>{pyb::ssize_t(q.size()), 4});
            double* o = out.mutable_data();
            for (std::size_t i = 0; i < q.size(); ++i) {
              o[4 * i] = q[i].w;
              o[4 * i + 1] = q[i].x;
              o[4 * i + 2] = q[i].y;
              o[4 * i + 3] = q[i].z;
            }
            return out;
          },
          "(n, 4) unit quaternions (w, x, y, z), shape frame -> world")
      .def_property_readonly(
          "semi_axes",
          [](const MonteCarloPacking& mc) {
            const std::vector<PolyEllipsoid> shapes = mc.shapes();  // user order, one copy
            pyb::array_t<double> out(std::vector<pyb::ssize_t>{pyb::ssize_t(shapes.size()), 6});
            double* o = out.mutable_data();
            for (std::size_t i = 0; i < shapes.size(); ++i)
              for (int k = 0; k < 6; ++k) o[6 * i + k] = shapes[i].semi_axes()[k];
            return out;
          },
          "(n, 6) semi-axes (x+, x-, y+, y-, z+, z-), m")
      .def_property_readonly("box_size", [](const MonteCarloPacking& mc) { return from_vec3(mc.box_size()); })
      .def_property_readonly("box_lo", [](const MonteCarloPacking& mc) { return from_vec3(mc.box_lo()); })
      .def_property_readonly("overlap_history",
                             [](const MonteCarloPacking& mc) { return vector_array(mc.overlap_history()); },
                             "mean relative overlap of each step's configuration")
      .def_property_readonly(
          "packing_fraction_history",
          [](const MonteCarloPacking& mc) { return vector_array(mc.packing_fraction_history()); },
          "box packing fraction at each step's evaluation")
      .def_property_readonly("mean_relative_overlap", &MonteCarloPacking::mean_relative_overlap,
                             "of the last evaluated configuration (NaN before the first step)")
      .def_property_readonly("overlap_count", &MonteCarloPacking::overlap_count,
                             "overlapping pairs (incl. wall contacts) at the last evaluation")
      .def_property_readonly("packing_fraction", &MonteCarloPacking::packing_fraction,
                             "sum of particle volumes / box volume")
      .def_property_readonly("steps", &MonteCarloPacking::steps)
      .def_property_readonly("rebuilds", &MonteCarloPacking::rebuilds,
                             "neighbour-list (candidate pair) rebuilds so far")
      .def_property_readonly("finishing", &MonteCarloPacking::finishing,
                             "whether the finish (options.finish) has begun")
      .def_property_readonly("jamming_cycles", &MonteCarloPacking::jamming_cycles,
                             "Fire finish: the box's rescalings at energy minima so far")
      .def_property_readonly("converged", &MonteCarloPacking::converged)
      .def(
          "save_state", [](const MonteCarloPacking& e) { return pyb::bytes(e.save_state()); },
          "The relaxation's state (poses, box, candidate pairs and warm starts, growth "
          "controller, histories) as bytes: load_state() on an engine built from the same "
          "semi-axes and options continues bitwise as this one would (same thread count).")
      .def(
          "load_state",
          [](MonteCarloPacking& e, const pyb::bytes& b) { e.load_state(std::string(b)); },
          pyb::arg("state"),
          "Restore save_state()'s bytes; ValueError naming the mismatch (a semi-axis, an "
          "option) or the damage (truncated or corrupted).")
      .def(
          "contacts",
          [](MonteCarloPacking& mc, const pyb::object& gap_tolerance) {
            const double gap = gap_or_default(mc, gap_tolerance);
            std::vector<McContact> c;
            {
              pyb::gil_scoped_release release;
              c = mc.contacts(gap);
            }
            const pyb::ssize_t k = static_cast<pyb::ssize_t>(c.size());
            pyb::array_t<std::int64_t> i(k), j(k);
            pyb::array_t<double> point(std::vector<pyb::ssize_t>{k, 3});
            pyb::array_t<double> normal(std::vector<pyb::ssize_t>{k, 3});
            pyb::array_t<double> depth(k);
            for (pyb::ssize_t e = 0; e < k; ++e) {
              i.mutable_data()[e] = c[e].i;
              j.mutable_data()[e] = c[e].j;
              depth.mutable_data()[e] = c[e].depth;
              for (int a = 0; a < 3; ++a) {
                point.mutable_data()[3 * e + a] = c[e].point[a];
                normal.mutable_data()[3 * e + a] = c[e].normal[a];
              }
            }
            pyb::dict out;
            out["i"] = i;
            out["j"] = j;
            out["point"] = point;
            out["normal"] = normal;
            out["depth"] = depth;
            return out;
          },
          pyb::arg("gap_tolerance") = pyb::none(),
          "Particle pairs closer than gap_tolerance (m; default 1e-2 x mean equivalent radius): "
          "dict of arrays i, j (i < j), point (midpoint), normal (unit, i -> j), depth (> 0 "
          "overlap, < 0 gap).")
      .def(
          "coordination_number",
          [](MonteCarloPacking& mc, const pyb::object& gap_tolerance) {
            const double gap = gap_or_default(mc, gap_tolerance);
            pyb::gil_scoped_release release;
            return mc.coordination_number(gap);
          },
          pyb::arg("gap_tolerance") = pyb::none(),
          "2 x contacts / n with contacts as in contacts(gap_tolerance).")
      .def("__repr__", [](const MonteCarloPacking& mc) {
        std::ostringstream o;
        o << "MonteCarloPacking(n=" << mc.size() << ", steps=" << mc.steps()
          << ", mean_relative_overlap=" << mc.mean_relative_overlap()
          << ", packing_fraction=" << mc.packing_fraction()
          << ", converged=" << (mc.converged() ? "True" : "False") << ")";
        return o.str();
      });
}

}  // namespace polyell::py
