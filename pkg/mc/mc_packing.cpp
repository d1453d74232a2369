// SPDX-License-Identifier: MIT
// Set-up, driver and queries of the Monte Carlo packing; the phases of one step are in
// mc_neighbours.cpp (neighbour finding) and mc_step.cpp (evaluation, moves, growth).
#include "mc/mc_packing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "base/morton.hpp"
#include "base/parallel.hpp"
#include "base/random.hpp"

namespace polyell {

void MonteCarloPacking::init(const std::vector<std::array<double, 6>>& semi_axes) {
  validate(opt_);
  if (semi_axes.empty()) throw std::invalid_argument("semi_axes must not be empty, got 0 particles");
  if (semi_axes.size() >= (std::size_t(1) << 31))
    throw std::invalid_argument("too many particles: " + std::to_string(semi_axes.size()));
  const std::size_t n = semi_axes.size();
  shapes_.reserve(n);
  mass_.resize(n);
  radius_.resize(n);
  inv_inertia_local_.resize(n);
  gyration_local_.resize(n);
  total_volume_ = 0.0;
  max_extent_ = 0.0;
  max_reach_ = 0.0;
  reach_.resize(n);
  bound_.resize(n);
  sphere_.resize(n);
  double mean_radius = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    shapes_.emplace_back(semi_axes[i]);  // validates, naming the bad semi-axis
    const PolyEllipsoid& s = shapes_.back();
    mass_[i] = s.volume();
    radius_[i] = s.equivalent_radius();
    total_volume_ += s.volume();
    max_extent_ = std::max(max_extent_, 2.0 * s.bounding_radius());
    reach_[i] = s.bounding_radius() + norm(s.centroid());
    bound_[i] = s.bounding_radius();
    sphere_[i] = s.kind() == ShapeKind::Sphere ? 1 : 0;
    all_spheres_ = (i == 0 || all_spheres_) && sphere_[i];
    max_reach_ = std::max(max_reach_, reach_[i]);
    mean_radius += radius_[i] / static_cast<double>(n);
    // m I^-1 = P diag(m / lambda) P^T from the principal decomposition.
    const Vec3& lam = s.principal_moments();
    const Mat3& p = s.principal_axes();
    const Mat3 d = Mat3::diagonal(mass_[i] / lam.x, mass_[i] / lam.y, mass_[i] / lam.z);
    inv_inertia_local_[i] = p * d * p.transposed();
    gyration_local_[i] =
        p * Mat3::diagonal(lam.x / mass_[i], lam.y / mass_[i], lam.z / mass_[i]) * p.transposed();
  }
  mean_radius_ = mean_radius;
  skin_ = skin_min_ = opt_.skin * mean_radius;
  skin_max_ = std::max(opt_.max_skin, opt_.skin) * mean_radius;
  growth_ = GrowthController(opt_.growth);
  origin_.resize(n);
  ball_.resize(n);
  rot_.resize(n);
  mobility_.resize(n);
  ref_centroid_.resize(n);
  ref_quat_.resize(n);
  aabb_.resize(n);
  walls_.resize(n);
  vel_.resize(n);
  spin_.resize(n);
  net_t_.resize(n);
  net_r_.resize(n);
  adj_start_.resize(n + 1);
  // The per-pair buffers reach ~5-15 pairs per particle: reserved once (address space only,
  // pages are touched when used), they never move while they grow.
  const std::size_t pairs = 16 * n;
  pairs_.reserve(pairs);
  next_pairs_.reserve(pairs);
  candidates_.reserve(pairs);
  keys_.reserve(pairs);
  images_.reserve(pairs);
  near_.reserve(pairs);
  slots_.reserve(pairs);
  moves_.reserve(pairs);
  hits_.reserve(pairs);
  cursor_.resize(n);
}

void MonteCarloPacking::check_box() const {
  for (int k = 0; k < 3; ++k) {
    if (!(std::isfinite(box_size_[k]) && box_size_[k] > 0.0)) {
      std::ostringstream msg;
      msg << "box_size[" << k << "] must be finite and > 0, got " << box_size_[k];
      throw std::invalid_argument(msg.str());
    }
  }
  validate_finite(box_lo_, "box_lo");
  const double smallest = std::min({box_size_.x, box_size_.y, box_size_.z});
  if (opt_.boundary == McBoundary::Periodic && !(max_extent_ < smallest)) {
    std::ostringstream msg;
    msg << "periodic box too small: its smallest side " << smallest
        << " m must exceed the largest particle diameter " << max_extent_
        << " m (use more particles or a larger box)";
    throw std::invalid_argument(msg.str());
  }
}

MonteCarloPacking::MonteCarloPacking(const std::vector<std::array<double, 6>>& semi_axes,
                                     std::uint64_t seed, const McOptions& options)
    : opt_(options) {
  init(semi_axes);
  const double side = std::cbrt(total_volume_ / opt_.phi0);
  box_lo_ = {0.0, 0.0, 0.0};
  box_size_ = {side, side, side};
  check_box();
  Xoshiro256 rng(seed);
  centroid_.resize(size());
  quat_.resize(size());
  for (std::size_t i = 0; i < size(); ++i) {
    const double x = rng.uniform(), y = rng.uniform(), z = rng.uniform();
    centroid_[i] = box_lo_ + Vec3{x * side, y * side, z * side};
    quat_[i] = rng.rotation();
  }
  set_order(morton_order());
}

MonteCarloPacking::MonteCarloPacking(const std::vector<std::array<double, 6>>& semi_axes,
                                     const std::vector<Vec3>& centroids,
                                     const std::vector<Quat>& orientations, const Vec3& box_lo,
                                     const Vec3& box_size, const McOptions& options)
    : opt_(options) {
  init(semi_axes);
  box_lo_ = box_lo;
  box_size_ = box_size;
  check_box();
  if (centroids.size() != size())
    throw std::invalid_argument("positions must have one row per particle (" +
                                std::to_string(size()) + "), got " +
                                std::to_string(centroids.size()));
  if (orientations.size() != size())
    throw std::invalid_argument("orientations must have one row per particle (" +
                                std::to_string(size()) + "), got " +
                                std::to_string(orientations.size()));
  centroid_ = centroids;
  quat_.resize(size());
  for (std::size_t i = 0; i < size(); ++i) {
    validate_finite(centroid_[i], "positions");
    quat_[i] = validated_orientation(orientations[i], "orientations");
  }
  wrap();
  set_order(morton_order());
}

std::vector<std::uint32_t> MonteCarloPacking::morton_order() const {
  std::vector<std::uint32_t> order = polyell::morton_order(centroid_, box_lo_, box_size_);
  if (!user_of_.empty())  // centroid_ is in storage order: name the bodies by user id
    for (std::uint32_t& k : order) k = user_of_[k];
  return order;
}

void MonteCarloPacking::set_order(const std::vector<std::uint32_t>& user_of) {
  const std::size_t n = size();
  std::vector<std::uint32_t> from(n);  // current storage index of each new one
  for (std::size_t k = 0; k < n; ++k)
    from[k] = internal_of_.empty() ? user_of[k] : internal_of_[user_of[k]];
  const auto permute = [&](auto& v) {
    if (v.size() != n) return;
    std::remove_reference_t<decltype(v)> out;
    out.reserve(n);
    for (std::size_t k = 0; k < n; ++k) out.push_back(std::move(v[from[k]]));
    v.swap(out);
  };
  permute(shapes_);
  permute(mass_);
  permute(radius_);
  permute(bound_);
  permute(sphere_);
  permute(inv_inertia_local_);
  permute(gyration_local_);
  permute(vel_);
  permute(spin_);
  permute(reach_);
  permute(centroid_);
  permute(quat_);
  permute(ref_centroid_);
  permute(ref_quat_);
  user_of_ = user_of;
  internal_of_.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) internal_of_[user_of_[k]] = std::uint32_t(k);
  pairs_.clear();  // stored by storage index
  index_pairs();
  rebuild_ = true;
}

std::vector<PolyEllipsoid> MonteCarloPacking::shapes() const {
  std::vector<PolyEllipsoid> out;
  out.reserve(size());
  for (std::size_t u = 0; u < size(); ++u) out.push_back(shapes_[internal_of_[u]]);
  return out;
}

std::vector<Vec3> MonteCarloPacking::centroids() const {
  std::vector<Vec3> out(size());
  for (std::size_t u = 0; u < size(); ++u) out[u] = centroid_[internal_of_[u]];
  return out;
}

std::vector<Quat> MonteCarloPacking::orientations() const {
  std::vector<Quat> out(size());
  for (std::size_t u = 0; u < size(); ++u) out[u] = quat_[internal_of_[u]];
  return out;
}

int MonteCarloPacking::thread_count() const {
#ifdef _OPENMP
  return opt_.threads > 0 ? opt_.threads : omp_get_max_threads();
#else
  return 1;
#endif
}

long MonteCarloPacking::step(long k) {
  long done = 0;
  for (; done < k && !converged_; ++done) {
    const bool rebuild = needs_rebuild();
    if (rebuild) wrap();
    update_poses();
    if (rebuild) {
      adapt_skin();
      merge_pairs(skin_);
    }
    evaluate_pairs();
    evaluate_walls();
    const double eps = reduce_overlap();
    eps_history_.push_back(eps);
    phi_history_.push_back(packing_fraction());
    // The finish begins at the first eps below finish_overlap. The Fire finish's convergence
    // is a jammed minimum, so it takes over at any eps below that, none at all included: a
    // dilute or overlap-free start is compressed until it jams. The least-squares finish
    // converges below the tolerance: a configuration already there converges as it is.
    const bool fire_finish = opt_.finish == McFinish::Fire;
    if (!finishing_ && eps < opt_.finish_overlap && (fire_finish || !(eps < opt_.tolerance))) {
      finishing_ = true;
      if (fire_finish) fire_reset();
    }
    const bool fire = finishing_ && fire_finish;
    const bool jammed = fire ? fire_step(eps) : eps < opt_.tolerance;
    if (jammed) {
      converged_ = true;
      wrap();
      ++done;
      break;
    }
    if (fire) continue;  // fire_step moved
    if (opt_.update == McUpdate::Jacobi) {
      move_jacobi();
    } else {
      move_sequential();
    }
    grow(growth_.factor(steps() - 1, eps));
  }
  return done;
}

bool MonteCarloPacking::run(long max_steps, const std::function<bool()>& callback) {
  if (max_steps < 0) throw std::invalid_argument("max_steps must be >= 0, got " + std::to_string(max_steps));
  eps_history_.reserve(eps_history_.size() + static_cast<std::size_t>(max_steps));
  phi_history_.reserve(phi_history_.size() + static_cast<std::size_t>(max_steps));
  for (long s = 0; s < max_steps && !converged_; ++s) {
    step(1);
    if (callback && !callback()) break;
  }
  return converged_;
}

std::vector<Vec3> MonteCarloPacking::positions() const {
  std::vector<Vec3> out(centroid_.size());
  for (std::size_t u = 0; u < out.size(); ++u) out[u] = wrapped(centroid_[internal_of_[u]]);
  return out;
}

double MonteCarloPacking::mean_relative_overlap() const {
  return eps_history_.empty() ? std::numeric_limits<double>::quiet_NaN() : eps_history_.back();
}

double MonteCarloPacking::packing_fraction() const {
  return total_volume_ / (box_size_.x * box_size_.y * box_size_.z);
}

std::vector<McContact> MonteCarloPacking::contacts(double gap_tolerance) {
  if (!(std::isfinite(gap_tolerance) && gap_tolerance >= 0.0))
    throw std::invalid_argument("gap_tolerance must be finite and >= 0, got " +
                                std::to_string(gap_tolerance));
  update_poses();
  std::vector<CandidatePair> found;
  find_candidates(0.5 * gap_tolerance, found);
  std::vector<Pair> candidates(found.size());
  for (std::size_t k = 0; k < found.size(); ++k) {
    candidates[k].i = found[k].i;
    candidates[k].j = found[k].j;
    std::copy(found[k].shift, found[k].shift + 3, candidates[k].shift);
    candidates[k].cache = ContactCache{};
  }
  // Warm starts from the relaxation's caches where the pair is known.
  auto key_less = [](const Pair& a, const Pair& b) {
    if (a.i != b.i) return a.i < b.i;
    if (a.j != b.j) return a.j < b.j;
    return std::lexicographical_compare(a.shift, a.shift + 3, b.shift, b.shift + 3);
  };
  for (Pair& p : candidates) {
    auto it = std::lower_bound(pairs_.begin(), pairs_.end(), p, key_less);
    if (it != pairs_.end() && !key_less(p, *it)) p.cache = it->cache;
  }
  // Reported contacts at a fixed accuracy, whatever the relaxation's kernel tolerance.
  ContactOptions report = opt_.contact;
  report.tolerance = std::min(report.tolerance, McOptions::kReportTolerance);
  std::vector<ContactResult> results(candidates.size());
  const long m = static_cast<long>(candidates.size());
#pragma omp parallel for schedule(dynamic, 64) num_threads(thread_count()) if (worth_parallel(m))
  for (long k = 0; k < m; ++k) {
    Pair& p = candidates[k];
    const Vec3 off = image_offset(p.shift);
    results[k] = contact(shapes_[p.i], origin_[p.i], quat_[p.i], shapes_[p.j], origin_[p.j] + off,
                         quat_[p.j], &p.cache, report);
  }
  std::vector<McContact> out;
  for (long k = 0; k < m; ++k) {
    const ContactResult& r = results[k];
    if (!(std::isfinite(r.depth) && r.depth > -gap_tolerance && is_finite(r.normal))) continue;
    McContact c;
    c.i = user_of_[candidates[k].i];
    c.j = user_of_[candidates[k].j];
    c.point = (r.point_a + r.point_b) * 0.5;
    c.normal = r.normal;
    c.depth = r.depth;
    if (c.i > c.j) {  // user ids: i < j, the normal still from i to j
      std::swap(c.i, c.j);
      c.normal = -c.normal;
    }
    out.push_back(c);
  }
  // By (i, j); several periodic images of one pair keep the candidates' fixed order.
  std::stable_sort(out.begin(), out.end(), [](const McContact& a, const McContact& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  return out;
}

double MonteCarloPacking::coordination_number(double gap_tolerance) {
  return 2.0 * static_cast<double>(contacts(gap_tolerance).size()) / static_cast<double>(size());
}

}  // namespace polyell
