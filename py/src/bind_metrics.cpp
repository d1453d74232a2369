// SPDX-License-Identifier: MIT
// Python bindings of pkg/metrics. Every function takes the packing as arrays (semi_axes
// (n, 6), centroids (n, 3), quaternions (n, 4) w-first, optional box_lo / box_size / periodic)
// and returns plain dicts of NumPy arrays; polyell.metrics wraps them with documentation.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>
#include <string>

#include "convert.hpp"
#include "metrics/coordination.hpp"
#include "metrics/fabric.hpp"
#include "metrics/force_chains.hpp"
#include "metrics/geometric_contacts.hpp"
#include "metrics/packing_fraction.hpp"
#include "metrics/radial_distribution.hpp"

namespace polyell::py {

namespace {

using namespace polyell::metrics;
using IndexArray = pyb::array_t<std::int64_t, pyb::array::c_style | pyb::array::forcecast>;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

std::vector<std::int64_t> index_array(const pyb::handle& obj, const char* what) {
  pyb::array a = pyb::array::ensure(obj);
  if (!a || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u') || a.ndim() != 1)
    fail(std::string(what) + " must be a 1-D integer array, got " +
         std::string(pyb::str(pyb::repr(obj))));
  const IndexArray ia = IndexArray::ensure(a);
  return std::vector<std::int64_t>(ia.data(), ia.data() + ia.size());
}

std::vector<char> mask_array(const pyb::handle& obj, std::size_t n, const char* what) {
  if (obj.is_none()) return {};
  pyb::array a = pyb::array::ensure(obj);
  if (!a || a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n)
    fail(std::string(what) + " must be a 1-D boolean array of length " + std::to_string(n));
  const auto b = pyb::array_t<bool, pyb::array::c_style | pyb::array::forcecast>::ensure(a);
  return std::vector<char>(b.data(), b.data() + b.size());
}

bool parse_box(const pyb::handle& lo, const pyb::handle& size, bool periodic, Box& box) {
  if (lo.is_none() && size.is_none()) {
    if (periodic) fail("periodic = True needs box_lo and box_size, got none");
    return false;
  }
  if (lo.is_none() || size.is_none()) fail("box_lo and box_size must be given together");
  box.lo = to_vec3(lo, "box_lo");
  box.size = to_vec3(size, "box_size");
  box.periodic = periodic;
  validate_box(box);
  return true;
}

Packing packing_of(const pyb::handle& semi_axes, const pyb::handle& centroids,
                   const pyb::handle& quaternions, const pyb::handle& box_lo,
                   const pyb::handle& box_size, bool periodic) {
  bool single = false;
  const Array a = to_rows(semi_axes, 6, "semi_axes", &single);
  const Array c = to_rows(centroids, 3, "centroids", &single);
  const Array q = to_rows(quaternions, 4, "quaternions", &single);
  if (a.shape(0) != c.shape(0) || a.shape(0) != q.shape(0)) {
    std::ostringstream msg;
    msg << "semi_axes, centroids and quaternions must have the same number of rows, got "
        << a.shape(0) << ", " << c.shape(0) << ", " << q.shape(0);
    fail(msg.str());
  }
  Box box;
  const bool has_box = parse_box(box_lo, box_size, periodic, box);
  return make_packing(a.data(), c.data(), q.data(), static_cast<std::size_t>(a.shape(0)),
                      has_box ? &box : nullptr);
}

ContactList contacts_of(const pyb::handle& i, const pyb::handle& j, const pyb::handle& normal,
                        const pyb::handle& force, std::size_t n) {
  ContactList c;
  c.i = index_array(i, "i");
  c.j = index_array(j, "j");
  c.normal = to_vec3_rows(normal, "normal");
  if (!force.is_none()) c.force = to_vec3_rows(force, "force");
  validate_contacts(c, n);
  return c;
}

template <class T, class U = T>
pyb::array_t<U> array_of(const std::vector<T>& v) {
  pyb::array_t<U> out(static_cast<pyb::ssize_t>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k) out.mutable_data()[k] = static_cast<U>(v[k]);
  return out;
}

pyb::dict fabric_dict(const Fabric& f) {
  pyb::dict d;
  d["tensor"] = from_mat3(f.tensor);
  d["eigenvalues"] = from_vec3(f.eigenvalues);
  d["eigenvectors"] = from_mat3(f.eigenvectors);
  d["deviator"] = from_mat3(f.deviator);
  d["anisotropy"] = f.anisotropy;
  d["fourier_anisotropy"] = f.fourier_anisotropy;
  d["count"] = f.count;
  return d;
}

pyb::dict fractions_dict(const std::vector<FractionEstimate>& e) {
  std::vector<double> v, s, vol;
  std::vector<std::size_t> k;
  for (const FractionEstimate& x : e) {
    v.push_back(x.value);
    s.push_back(x.standard_error);
    vol.push_back(x.region_volume);
    k.push_back(x.sampled);
  }
  pyb::dict d;
  d["value"] = array_of(v);
  d["standard_error"] = array_of(s);
  d["region_volume"] = array_of(vol);
  d["sampled"] = array_of<std::size_t, std::int64_t>(k);
  return d;
}

SamplingOptions sampling(int samples, std::int64_t seed) {
  if (seed < 0) fail("seed must be >= 0, got " + std::to_string(seed));
  SamplingOptions o;
  o.samples_per_particle = samples;
  o.seed = static_cast<std::uint64_t>(seed);
  return o;
}

#define POLYELL_PACKING_ARGS                                                             \
  pyb::arg("semi_axes"), pyb::arg("centroids"), pyb::arg("quaternions"), pyb::kw_only(), \
      pyb::arg("box_lo") = pyb::none(), pyb::arg("box_size") = pyb::none(),              \
      pyb::arg("periodic") = false

}  // namespace

void bind_metrics(pyb::module_& m) {
  using H = const pyb::object&;

  m.def(
      "metrics_mean_equivalent_diameter",
      [](H semi_axes) {
        bool single = false;
        const Array a = to_rows(semi_axes, 6, "semi_axes", &single);
        const std::size_t n = static_cast<std::size_t>(a.shape(0));
        std::vector<double> c(3 * n, 0.0), q(4 * n, 0.0);
        for (std::size_t i = 0; i < n; ++i) q[4 * i] = 1.0;
        return mean_equivalent_diameter(make_packing(a.data(), c.data(), q.data(), n, nullptr));
      },
      pyb::arg("semi_axes"), "mean volume-equivalent diameter, m");

  m.def(
      "metrics_box_packing_fraction",
      [](H a, H c, H q, H lo, H size, bool periodic) {
        return box_packing_fraction(packing_of(a, c, q, lo, size, periodic));
      },
      POLYELL_PACKING_ARGS, "sum of particle volumes / box volume");

  m.def(
      "metrics_region_packing_fraction",
      [](H a, H c, H q, H lo, H size, bool periodic, H region_lo, H region_hi, int samples,
         std::int64_t seed) {
        const Packing p = packing_of(a, c, q, lo, size, periodic);
        const std::vector<Vec3> rlo = to_vec3_rows(region_lo, "region_lo");
        const std::vector<Vec3> rhi = to_vec3_rows(region_hi, "region_hi");
        if (rlo.size() != rhi.size())
          fail("region_lo and region_hi must have the same number of rows, got " +
               std::to_string(rlo.size()) + " and " + std::to_string(rhi.size()));
        std::vector<Region> regions;
        for (std::size_t r = 0; r < rlo.size(); ++r) regions.push_back({rlo[r], rhi[r]});
        const SamplingOptions so = sampling(samples, seed);
        std::vector<FractionEstimate> e;
        {
          pyb::gil_scoped_release release;
          e = region_packing_fraction(p, regions, so);
        }
        return fractions_dict(e);
      },
      POLYELL_PACKING_ARGS, pyb::arg("region_lo"), pyb::arg("region_hi"),
      pyb::arg("samples_per_particle") = 1024, pyb::arg("seed") = 0,
      "packing fraction of each region (rows of region_lo / region_hi)");

  m.def(
      "metrics_packing_fraction_profile",
      [](H a, H c, H q, H lo, H size, bool periodic, int axis, double zlo, double zhi, int n_slabs,
         int samples, std::int64_t seed) {
        const Packing p = packing_of(a, c, q, lo, size, periodic);
        const std::vector<Region> slabs = slab_regions(p, axis, zlo, zhi, n_slabs);
        const SamplingOptions so = sampling(samples, seed);
        std::vector<FractionEstimate> e;
        {
          pyb::gil_scoped_release release;
          e = region_packing_fraction(p, slabs, so);
        }
        pyb::dict d = fractions_dict(e);
        std::vector<double> edges;
        for (const Region& r : slabs) edges.push_back(r.lo[axis]);
        edges.push_back(slabs.back().hi[axis]);
        d["edges"] = array_of(edges);
        return d;
      },
      POLYELL_PACKING_ARGS, pyb::arg("axis"), pyb::arg("lo"), pyb::arg("hi"), pyb::arg("n_slabs"),
      pyb::arg("samples_per_particle") = 512, pyb::arg("seed") = 0,
      "packing fraction in n_slabs equal slabs along axis between lo and hi");

  m.def(
      "metrics_deposit_interior",
      [](H a, H c, H q, H lo, H size, bool periodic, double wall_layer, double surface_layer,
         int up_axis) {
        const Region r = deposit_interior(packing_of(a, c, q, lo, size, periodic), wall_layer,
                                          surface_layer, up_axis);
        return pyb::make_tuple(from_vec3(r.lo), from_vec3(r.hi));
      },
      POLYELL_PACKING_ARGS, pyb::arg("wall_layer"), pyb::arg("surface_layer"),
      pyb::arg("up_axis") = 2, "(lo, hi) of the interior region of a walled deposit");

  m.def(
      "metrics_geometric_contacts",
      [](H a, H c, H q, H lo, H size, bool periodic, double gap_tolerance, bool include_walls) {
        const Packing p = packing_of(a, c, q, lo, size, periodic);
        GeometricContactOptions o;
        o.gap_tolerance = gap_tolerance;
        o.include_walls = include_walls;
        GeometricContacts g;
        {
          pyb::gil_scoped_release release;
          g = find_geometric_contacts(p, o);
        }
        pyb::dict d;
        d["i"] = array_of(g.list.i);
        d["j"] = array_of(g.list.j);
        d["normal"] = from_vec3_rows(g.list.normal);
        d["depth"] = array_of(g.depth);
        d["point"] = from_vec3_rows(g.point);
        d["not_converged"] = g.not_converged;
        return d;
      },
      POLYELL_PACKING_ARGS, pyb::arg("gap_tolerance"), pyb::arg("include_walls") = true,
      "contacts with common-normal gap <= gap_tolerance (j = -1 - face for walls)");

  m.def(
      "metrics_coordination_number",
      [](std::int64_t n, H i, H j, H normal, H force, int min_contacts, double force_threshold,
         H include) {
        if (n < 0) fail("n must be >= 0, got " + std::to_string(n));
        const auto un = static_cast<std::size_t>(n);
        CoordinationOptions o;
        o.min_contacts = min_contacts;
        o.force_threshold = force_threshold;
        o.include = mask_array(include, un, "include");
        const Coordination r = coordination_number(un, contacts_of(i, j, normal, force, un), o);
        pyb::dict d;
        d["contacts"] = array_of<int, std::int64_t>(r.contacts);
        d["wall_contacts"] = array_of<int, std::int64_t>(r.wall_contacts);
        d["rattler"] = array_of<char, bool>(r.rattler);
        d["contacts_backbone"] = array_of<int, std::int64_t>(r.contacts_backbone);
        d["mean"] = r.mean;
        d["mean_without_rattlers"] = r.counted > r.rattlers ? pyb::object(pyb::float_(r.mean_without_rattlers))
                                                            : pyb::object(pyb::none());  // no backbone
        d["counted"] = r.counted;
        d["rattlers"] = r.rattlers;
        d["histogram"] = array_of(r.histogram);
        d["histogram_without_rattlers"] = array_of(r.histogram_without_rattlers);
        return d;
      },
      pyb::arg("n"), pyb::arg("i"), pyb::arg("j"), pyb::arg("normal"), pyb::kw_only(),
      pyb::arg("force") = pyb::none(), pyb::arg("min_contacts") = 4,
      pyb::arg("force_threshold") = -1.0, pyb::arg("include") = pyb::none(),
      "coordination number with and without rattlers (walls excluded)");

  m.def(
      "metrics_radial_distribution",
      [](H centroids, double diameter, H lo, H size, bool periodic, double r_max, int n_bins) {
        const std::vector<Vec3> x = to_vec3_rows(centroids, "centroids");
        Box box;
        const bool has_box = parse_box(lo, size, periodic, box);
        RdfOptions o;
        o.diameter = diameter;
        o.r_max = r_max;
        o.n_bins = n_bins;
        Rdf r;
        {
          pyb::gil_scoped_release release;
          r = radial_distribution(x, has_box ? &box : nullptr, o);
        }
        pyb::dict d;
        d["r"] = array_of(r.r);
        d["g"] = array_of(r.g);
        d["pair_counts"] = array_of(r.pair_counts);
        d["diameter"] = r.diameter;
        d["density"] = r.density;
        d["reference_particles"] = r.reference_particles;
        return d;
      },
      pyb::arg("centroids"), pyb::kw_only(), pyb::arg("diameter"), pyb::arg("box_lo") = pyb::none(),
      pyb::arg("box_size") = pyb::none(), pyb::arg("periodic") = false, pyb::arg("r_max") = 5.0,
      pyb::arg("n_bins") = 250, "g(r) of centroid distances, r in units of diameter");

  m.def(
      "metrics_fabric_tensor",
      [](H directions, H weights) {
        std::vector<double> w;
        if (!weights.is_none()) {
          const Array a = Array::ensure(weights);
          if (!a || a.ndim() != 1) fail("weights must be a 1-D array of numbers");
          w.assign(a.data(), a.data() + a.size());
        }
        return fabric_dict(fabric_tensor(to_vec3_rows(directions, "directions"), w));
      },
      pyb::arg("directions"), pyb::kw_only(), pyb::arg("weights") = pyb::none(),
      "fabric tensor of unit vectors (sign-free), eigenvalues and anisotropy");

  m.def(
      "metrics_particle_axes",
      [](H a, H q, const std::string& axis) {
        if (axis != "major" && axis != "minor")
          fail("axis must be 'major' or 'minor', got '" + axis + "'");
        bool single = false;
        const Array qa = to_rows(q, 4, "quaternions", &single);
        const Array aa = to_rows(a, 6, "semi_axes", &single);
        if (aa.shape(0) != qa.shape(0))
          fail("semi_axes and quaternions must have the same number of rows, got " +
               std::to_string(aa.shape(0)) + " and " + std::to_string(qa.shape(0)));
        const std::size_t n = static_cast<std::size_t>(aa.shape(0));
        std::vector<double> c(3 * n, 0.0);
        const Packing p = make_packing(aa.data(), c.data(), qa.data(), n, nullptr);
        std::vector<std::size_t> used;
        const std::vector<Vec3> v =
            particle_axes(p, axis == "major" ? ParticleAxis::Major : ParticleAxis::Minor, &used);
        return pyb::make_tuple(from_vec3_rows(v), array_of<std::size_t, std::int64_t>(used));
      },
      pyb::arg("semi_axes"), pyb::arg("quaternions"), pyb::kw_only(), pyb::arg("axis") = "major",
      "(axes (k, 3) world unit vectors, indices (k,)) of the particles with a unique axis");

  m.def(
      "metrics_force_chains",
      [](H a, H c, H q, H lo, H size, bool periodic, H i, H j, H normal, H force, double max_angle,
         int min_length) {
        const Packing p = packing_of(a, c, q, lo, size, periodic);
        if (force.is_none()) fail("force chains need force, got None");
        const ContactList cl = contacts_of(i, j, normal, force, p.size());
        ForceChainOptions o;
        o.max_angle = max_angle;
        o.min_length = min_length;
        const ForceChains r = find_force_chains(p, cl, o);
        pyb::dict d;
        d["mean_force"] = r.mean_force;
        d["strong"] = array_of<char, bool>(r.strong);
        d["link"] = array_of<char, bool>(r.link);
        d["major_direction"] = from_vec3_rows(r.major_direction);
        d["chain"] = array_of<long, std::int64_t>(r.chain);
        d["lengths"] = array_of<int, std::int64_t>(r.lengths);
        d["chain_particles"] = r.chain_particles;
        return d;
      },
      POLYELL_PACKING_ARGS, pyb::arg("i"), pyb::arg("j"), pyb::arg("normal"), pyb::arg("force"),
      pyb::arg("max_angle") = 0.7853981633974483, pyb::arg("min_length") = 3,
      "force chains (Peters et al. 2005): strong contacts aligned with both particles' major "
      "principal stress directions, linked into chains of >= min_length particles");
}

#undef POLYELL_PACKING_ARGS

}  // namespace polyell::py
