// SPDX-License-Identifier: MIT
// The moves of one Monte Carlo relaxation step (He, Ekere & Cai 1999; closed forms in
// mc_packing.hpp and mc_moves.hpp): pair and wall evaluation, the mean relative overlap, the
// Jacobi or sequential moves and growth. Neighbour finding is in mc_neighbours.cpp.
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdlib>

#include "base/parallel.hpp"
#include "mc/mc_packing.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace polyell {

namespace {

// The least-squares combine (mc_options.hpp): x = (N + lambda I)^-1 b for N = sum_j u_j u_j^T
// over the unit directions u_j of a particle's moves t_j and b = sum_j t_j, the minimiser of
// sum_j (u_j . x - |t_j|)^2 + lambda |x|^2: every overlap's share removed along its own
// direction as well as the others allow. lambda bounds the move where the directions span
// less than three dimensions or nearly coincide (N's small eigenvalues): one move alone gives
// t / (1 + lambda). Solved by the adjugate (N + lambda I is symmetric positive definite).
constexpr double kLeastSquaresLambda = 0.05;

inline Vec3 solve_regularized(const Mat3& n, const Vec3& b) {
  constexpr double lambda = kLeastSquaresLambda;
  const double a00 = n(0, 0) + lambda, a11 = n(1, 1) + lambda, a22 = n(2, 2) + lambda;
  const double a01 = n(0, 1), a02 = n(0, 2), a12 = n(1, 2);
  const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22, c02 = a01 * a12 - a02 * a11;
  const double c11 = a00 * a22 - a02 * a02, c12 = a01 * a02 - a00 * a12, c22 = a00 * a11 - a01 * a01;
  const double det = a00 * c00 + a01 * c01 + a02 * c02;
  return Vec3{c00 * b.x + c01 * b.y + c02 * b.z, c01 * b.x + c11 * b.y + c12 * b.z,
              c02 * b.x + c12 * b.y + c22 * b.z} /
         det;
}

// A kernel answer a move can use: a finite overlap, normal and contact points (a non-finite
// answer, never expected, is dropped rather than poisoning the packing).
inline bool usable_overlap(const ContactResult& r) {
  return std::isfinite(r.depth) && r.depth > 0.0 && is_finite(r.normal) && is_finite(r.point_a) &&
         is_finite(r.point_b);
}

// N += u u^T for the direction u of the move t (none for a zero move).
inline void add_normal(Mat3& nn, const Vec3& t) {
  const double t2 = norm2(t);
  if (t2 > 0.0) nn = nn + outer(t, t) * (1.0 / t2);
}

}  // namespace

Vec3 MonteCarloPacking::image_offset(const std::int8_t shift[3]) const {
  return {shift[0] * box_size_.x, shift[1] * box_size_.y, shift[2] * box_size_.z};
}

Vec3 MonteCarloPacking::current_origin(std::size_t i) const {
  return centroid_[i] - quat_[i].rotate(shapes_[i].centroid());
}

McBody MonteCarloPacking::body(std::size_t i, const Vec3& offset) const {
  return {centroid_[i] + offset, mass_[i], mobility_[i]};
}

McBody MonteCarloPacking::current_body(std::size_t i, const Vec3& offset) const {
  const Mat3 r = quat_[i].to_matrix();
  return {centroid_[i] + offset, mass_[i], r * inv_inertia_local_[i] * r.transposed()};
}

void MonteCarloPacking::weights(std::size_t i, std::size_t j, double& wi, double& wj) const {
  const double total = mass_[i] + mass_[j];
  if (opt_.weight == McWeight::Pair) {
    wi = mass_[j] / total;
    wj = mass_[i] / total;
  } else {
    wi = mass_[i] / total;
    wj = mass_[j] / total;
  }
}

bool MonteCarloPacking::separated(const Pair& p, const Vec3& offset) const {
  // For a near pair (boxes overlap): bounding spheres apart, or a separating plane
  // (plane_gap < 0, contact.hpp) is an exact certificate of no overlap, so the kernel is not
  // needed for pairs that stay apart.
  const Vec3 d = origin_[p.j] + offset - origin_[p.i];
  const double reach = bound_[p.i] + bound_[p.j];
  const double d2 = norm2(d);
  if (d2 > reach * reach) return true;
  // The cached normal (the last query's), else the line between the origins: the kernel's
  // cache is left as it is, so a first query still takes the kernel's global search.
  Vec3 n;
  if (p.cache.valid) {
    n = p.cache.normal;
  } else {
    if (!(d2 > 0.0)) return false;
    n = d / std::sqrt(d2);
  }
  return plane_gap(shapes_[p.i], rot_[p.i], shapes_[p.j], rot_[p.j], n, d) < 0.0;
}

void MonteCarloPacking::evaluate_pairs() {
  find_near_pairs();
  slots_.resize(near_count_);
  moves_.resize(near_count_);
  const long m = static_cast<long>(near_count_);
  // Split statically: the near pairs are in pair order (sorted by body), so each step a thread
  // takes the same pairs and bodies, whose caches and poses stay in its core's cache (chunks
  // of 64 handed out dynamically cost 20 % a step at 10^4 carrots on two threads).
#pragma omp parallel for schedule(static) num_threads(thread_count()) if (worth_parallel(m))
  for (long q = 0; q < m; ++q) {
    const std::uint32_t k = near_[q];
    Pair& p = pairs_[k];
    PairSlot& slot = slots_[q];
    slot.overlapping = false;
    slot.relative = 0.0;
    const Vec3& off = image_table_[images_[k]];
    if (sphere_[p.i] & sphere_[p.j]) {
      // Two spheres: the centre distance decides (as in the first pass when every particle is
      // a sphere), contact()'s own analytic path gives the depth, and the move has no rotation
      // (the normal passes through both centres).
      const Vec3 d = origin_[p.j] + off - origin_[p.i];
      const double reach = bound_[p.i] + bound_[p.j];
      if (norm2(d) > reach * reach) continue;
      const ContactResult r = sphere_sphere_contact(bound_[p.i], origin_[p.i], bound_[p.j],
                                                    origin_[p.j] + off, &p.cache);
      if (!usable_overlap(r)) continue;
      double wi, wj;
      weights(p.i, p.j, wi, wj);
      const Vec3 delta = r.normal * (-r.depth);
      McPairMove& mv = moves_[q];
      mv.ti = delta * wi;
      mv.tj = delta * (-wj);
      mv.ri = Vec3{};
      mv.rj = Vec3{};
      slot.relative = r.depth / (radius_[p.i] + radius_[p.j]);
      slot.overlapping = true;
      continue;
    }
    if (separated(p, off)) continue;
    const ContactResult r = contact(shapes_[p.i], origin_[p.i], rot_[p.i], shapes_[p.j],
                                    origin_[p.j] + off, rot_[p.j], &p.cache, opt_.contact);
    if (!usable_overlap(r)) continue;
    double wi, wj;
    weights(p.i, p.j, wi, wj);
    moves_[q] = pair_move(body(p.i, {}), body(p.j, off), r.point_a, r.point_b, r.normal, r.depth,
                          wi, wj, opt_.rotation);
    slot.relative = r.depth / (radius_[p.i] + radius_[p.j]);
    slot.overlapping = true;
  }
}

void MonteCarloPacking::evaluate_walls() {
  if (opt_.boundary != McBoundary::Walls) return;
  const long n = static_cast<long>(size());
  const Vec3 lo = box_lo_, hi = box_lo_ + box_size_;
  // The directions too wherever this step's moves may combine by least squares (the finish
  // begins after this evaluation).
  const bool ls = combine() == McCombine::LeastSquares ||
                  (opt_.finish == McFinish::LeastSquares && opt_.finish_overlap > 0.0);
#pragma omp parallel for schedule(static) num_threads(thread_count()) if (worth_parallel(n))
  for (long i = 0; i < n; ++i) {
    WallSlot& w = walls_[i];
    w = WallSlot{};
    const McBody b = body(i, {});
    for (int k = 0; k < 3; ++k) {
      for (int side = 0; side < 2; ++side) {
        const bool low = side == 0;
        if (low ? aabb_[i].lo[k] >= lo[k] : aabb_[i].hi[k] <= hi[k]) continue;
        Vec3 point, normal;
        point[k] = low ? lo[k] : hi[k];
        normal[k] = low ? 1.0 : -1.0;  // out of the wall, into the box
        const ContactResult r = wall_contact(shapes_[i], origin_[i], quat_[i], point, normal);
        if (!usable_overlap(r)) continue;
        Vec3 t, rot;
        wall_move(b, r.point_a, r.normal, r.depth, opt_.rotation, t, rot);
        w.t += t;
        w.r += rot;
        if (ls) add_normal(w.nn, t);
        w.relative += r.depth / (2.0 * radius_[i]);
        ++w.count;
      }
    }
  }
}

double MonteCarloPacking::reduce_overlap() {
  // Also lists the overlapping near pairs, in pair order, for the moves.
  double sum = 0.0;
  std::size_t count = 0;
  hits_.clear();
  for (std::size_t q = 0; q < near_count_; ++q) {
    if (!slots_[q].overlapping) continue;
    sum += slots_[q].relative;
    ++count;
    hits_.push_back(static_cast<std::uint32_t>(q));
  }
  if (opt_.boundary == McBoundary::Walls) {
    for (const WallSlot& w : walls_) {
      sum += w.relative;
      count += static_cast<std::size_t>(w.count);
    }
  }
  overlap_count_ = count;

  return count == 0 ? 0.0 : sum / static_cast<double>(count);
}

void MonteCarloPacking::apply_move(std::size_t i, Vec3 t, Vec3 r, int count, const Mat3& nn) {
  if (count == 0) return;
  double scale = opt_.relaxation;
  if (combine() == McCombine::LeastSquares) {
    t = solve_regularized(nn, t) * scale;
    scale /= count;
  } else {
    if (combine() == McCombine::Average) scale /= count;
    t *= scale;
  }
  centroid_[i] += t;
  if (!opt_.rotation || (sphere_[i] && r.x == 0.0 && r.y == 0.0 && r.z == 0.0)) return;
  r *= scale;
  double angle = norm(r);
  if (angle > opt_.max_rotation) {
    r *= opt_.max_rotation / angle;
    angle = opt_.max_rotation;
  }
  quat_[i] = (Quat::from_rotation_vector(r) * quat_[i]).normalized();
}

template <class Pairs>
void MonteCarloPacking::build_adjacency(std::size_t m, Pairs pair) {
  // Two passes over the m pairs (counts, then entries): entries keep pair order within each
  // particle, so the sums over them do not depend on the thread count.
  const std::size_t n = size();
  std::fill(adj_start_.begin(), adj_start_.end(), 0u);
  for (std::size_t k = 0; k < m; ++k) {
    const auto [entry, i, j] = pair(k);
    ++adj_start_[i + 1];
    ++adj_start_[j + 1];
  }
  for (std::size_t i = 0; i < n; ++i) adj_start_[i + 1] += adj_start_[i];
  adj_.resize(2 * m);
  std::copy(adj_start_.begin(), adj_start_.end() - 1, cursor_.begin());
  for (std::size_t k = 0; k < m; ++k) {
    const auto [entry, i, j] = pair(k);
    adj_[cursor_[i]++] = entry << 1;
    adj_[cursor_[j]++] = (entry << 1) | 1u;
  }
}

void MonteCarloPacking::build_hit_adjacency() {
  // CSR of the overlapping pairs per particle; entries are (near position << 1) | side.
  build_adjacency(hits_.size(), [&](std::size_t k) {
    const std::uint32_t q = hits_[k];
    const PairKey& key = keys_[near_[q]];
    return std::array<std::uint32_t, 3>{q, key.i, key.j};
  });
}

void MonteCarloPacking::net_move(std::size_t i, bool least_squares, Vec3& t, Vec3& r, Mat3& nn,
                                 int& count) const {
  t = Vec3{};
  r = Vec3{};
  nn = Mat3{};
  count = 0;
  for (std::uint32_t e = adj_start_[i]; e < adj_start_[i + 1]; ++e) {
    const McPairMove& mv = moves_[adj_[e] >> 1];
    const Vec3& ti = (adj_[e] & 1u) ? mv.tj : mv.ti;
    t += ti;
    r += (adj_[e] & 1u) ? mv.rj : mv.ri;
    if (least_squares) add_normal(nn, ti);
    ++count;
  }
  if (opt_.boundary == McBoundary::Walls) {
    t += walls_[i].t;
    r += walls_[i].r;
    if (least_squares) nn = nn + walls_[i].nn;
    count += walls_[i].count;
  }
}

void MonteCarloPacking::move_jacobi() {
  build_hit_adjacency();
  const bool ls = combine() == McCombine::LeastSquares;
  const long nl = static_cast<long>(size());
#pragma omp parallel for schedule(static) num_threads(thread_count()) if (worth_parallel(nl))
  for (long i = 0; i < nl; ++i) {
    Vec3 t, r;
    Mat3 nn;
    int count;
    net_move(static_cast<std::size_t>(i), ls, t, r, nn, count);
    apply_move(static_cast<std::size_t>(i), t, r, count, nn);
  }
}

void MonteCarloPacking::move_sequential() {
  // CSR of all candidate pairs (entries (pair << 1) | side): each particle re-evaluates its
  // pairs at the current poses.
  const std::size_t n = size();
  build_adjacency(pairs_.size(), [&](std::size_t k) {
    return std::array<std::uint32_t, 3>{static_cast<std::uint32_t>(k), pairs_[k].i, pairs_[k].j};
  });
  const bool walls = opt_.boundary == McBoundary::Walls;
  const Vec3 lo = box_lo_, hi = box_lo_ + box_size_;
  const bool ls = combine() == McCombine::LeastSquares;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 t, r;
    Mat3 nn{};
    int count = 0;
    for (std::uint32_t e = adj_start_[i]; e < adj_start_[i + 1]; ++e) {
      Pair& p = pairs_[adj_[e] >> 1];
      const Vec3 off = image_offset(p.shift);
      // Bounding spheres about the current origins first: most candidates are apart.
      const Vec3 oi = current_origin(p.i), oj = current_origin(p.j) + off;
      const double reach = bound_[p.i] + bound_[p.j];
      if (norm2(oj - oi) > reach * reach) continue;
      const ContactResult c =
          sphere_[p.i] & sphere_[p.j]
              ? sphere_sphere_contact(bound_[p.i], oi, bound_[p.j], oj, &p.cache)
              : contact(shapes_[p.i], oi, quat_[p.i], shapes_[p.j], oj, quat_[p.j], &p.cache,
                        opt_.contact);
      if (!usable_overlap(c)) continue;
      double wi, wj;
      weights(p.i, p.j, wi, wj);
      const McPairMove mv = pair_move(current_body(p.i, {}), current_body(p.j, off), c.point_a,
                                      c.point_b, c.normal, c.depth, wi, wj, opt_.rotation);
      const Vec3& ti = (adj_[e] & 1u) ? mv.tj : mv.ti;
      t += ti;
      r += (adj_[e] & 1u) ? mv.rj : mv.ri;
      if (ls) add_normal(nn, ti);
      ++count;
    }
    if (walls) {
      const McBody b = current_body(i, {});
      const Vec3 o = current_origin(i);
      for (int k = 0; k < 3; ++k) {
        for (int side = 0; side < 2; ++side) {
          Vec3 point, normal;
          point[k] = side == 0 ? lo[k] : hi[k];
          normal[k] = side == 0 ? 1.0 : -1.0;
          const ContactResult c = wall_contact(shapes_[i], o, quat_[i], point, normal);
          if (!usable_overlap(c)) continue;
          Vec3 tw, rw;
          wall_move(b, c.point_a, c.normal, c.depth, opt_.rotation, tw, rw);
          t += tw;
          r += rw;
          if (ls) add_normal(nn, tw);
          ++count;
        }
      }
    }
    apply_move(i, t, r, count, nn);
  }
}

void MonteCarloPacking::grow(double factor) {
  if (factor == 1.0) return;
  // The reference poses grow with the box: the growth only widens the gaps between the
  // boxes (mc_packing.hpp, step 1), so only the moves count towards the skin. A shrink (the
  // Fire finish's compressions) narrows them: the list is rebuilt.
  if (factor < 1.0) rebuild_ = true;
  const std::size_t n = size();
  if (opt_.boundary == McBoundary::Periodic) {
    for (std::size_t i = 0; i < n; ++i) {
      centroid_[i] = box_lo_ + (centroid_[i] - box_lo_) * factor;
      ref_centroid_[i] = box_lo_ + (ref_centroid_[i] - box_lo_) * factor;
    }
    box_size_ *= factor;
    return;
  }
  const Vec3 centre = box_lo_ + box_size_ * 0.5;
  for (std::size_t i = 0; i < n; ++i) {
    centroid_[i] = centre + (centroid_[i] - centre) * factor;
    ref_centroid_[i] = centre + (ref_centroid_[i] - centre) * factor;
  }
  box_size_ *= factor;
  box_lo_ = centre - box_size_ * 0.5;
}

}  // namespace polyell
