// SPDX-License-Identifier: MIT
// The phases of one Monte Carlo relaxation step (He, Ekere & Cai 1999; closed forms in
// mc_packing.hpp and mc_moves.hpp): poses, candidate pairs, pair and wall evaluation, the
// mean relative overlap, the Jacobi or sequential moves, growth and periodic wrapping.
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

// A pair's sort key (i, j, shift) as two integers: the bodies, and the image code
// 9 (sx + 1) + 3 (sy + 1) + (sz + 1), which orders shifts lexicographically.
inline std::uint64_t body_key(std::uint32_t i, std::uint32_t j) {
  return (static_cast<std::uint64_t>(i) << 32) | j;
}
inline std::uint8_t image_code(const std::int8_t shift[3]) {
  return static_cast<std::uint8_t>(9 * (shift[0] + 1) + 3 * (shift[1] + 1) + (shift[2] + 1));
}

// Boxes a and b (translated by offset_b), each inflated by margin, overlap.
bool boxes_overlap(const Aabb& a, const Aabb& b, const Vec3& offset_b, double margin) {
  for (int k = 0; k < 3; ++k) {
    if (a.hi[k] + margin < b.lo[k] + offset_b[k] - margin) return false;
    if (b.hi[k] + offset_b[k] + margin < a.lo[k] - margin) return false;
  }
  return true;
}

// The same test without a margin (bitwise its answer for margin 0) and without branches: the
// near-pair pass asks it of every candidate, with an unpredictable outcome.
inline bool boxes_overlap(const Aabb& a, const Aabb& b, const Vec3& offset_b) {
  bool overlap = true;
  for (int k = 0; k < 3; ++k)
    overlap = overlap & !(a.hi[k] < b.lo[k] + offset_b[k]) & !(b.hi[k] + offset_b[k] < a.lo[k]);
  return overlap;
}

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

void MonteCarloPacking::update_poses() {
  const long n = static_cast<long>(size());
  const bool rotation = opt_.rotation;
#pragma omp parallel for schedule(static) num_threads(thread_count()) if (worth_parallel(n))
  for (long i = 0; i < n; ++i) {
    const Mat3 r = quat_[i].to_matrix();
    rot_[i] = r;
    Aabb& box = aabb_[i];
    if (sphere_[i]) {
      // Centred, and m I^-1 isotropic: the box and the mobility do not depend on q.
      const Vec3 o = centroid_[i];
      origin_[i] = o;
      if (rotation) mobility_[i] = inv_inertia_local_[i];
      for (int k = 0; k < 3; ++k) {
        box.hi[k] = o[k] + bound_[i];
        box.lo[k] = o[k] - bound_[i];
      }
      ball_[i] = {o.x, o.y, o.z, bound_[i]};
      continue;
    }
    const Vec3 o = centroid_[i] - r * shapes_[i].centroid();
    origin_[i] = o;
    ball_[i] = {o.x, o.y, o.z, bound_[i]};
    if (rotation) mobility_[i] = r * inv_inertia_local_[i] * r.transposed();
    // PolyEllipsoid::aabb inlined: world axis e_k in the shape frame is row k of R.
    const PolyEllipsoid& shape = shapes_[i];
    for (int k = 0; k < 3; ++k) {
      const Vec3 e{r(k, 0), r(k, 1), r(k, 2)};
      box.hi[k] = o[k] + shape.support_value(e);
      box.lo[k] = o[k] - shape.support_value(-e);
    }
  }
}

void MonteCarloPacking::find_candidates(double margin, std::vector<CandidatePair>& out) {
  out.clear();
  const std::size_t n = size();
  const bool periodic = opt_.boundary == McBoundary::Periodic;
  // The broad phase needs every inflated box under half the period along each axis: then a
  // pair meets in at most one image per axis, at the rebuild and (through the skin bound)
  // until the next. The current boxes decide, not the bounding diameters: a 1000-carrot box
  // is only a few diameters wide, and the brute force below costs O(27 n^2).
  bool boxes_fit = true;
  if (periodic) {
    Vec3 widest;  // written as BroadPhase checks it
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k)
        widest[k] = std::max(widest[k], (aabb_[i].hi[k] + margin) - (aabb_[i].lo[k] - margin));
    for (int k = 0; k < 3; ++k) boxes_fit = boxes_fit && widest[k] < 0.5 * box_size_[k];
  }
  if (!periodic || boxes_fit) {
    if (periodic) {
      broad_phase_.set_periodic(box_lo_, box_size_);
    } else {
      broad_phase_.set_open();
    }
    broad_phase_.find_pairs(aabb_.data(), n, margin, out);
    return;
  }
  // A box under two box widths: a pair may touch through several images, which the
  // broad phase (nearest image only) does not report. Brute force over the 27 images.
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t j = i + 1; j < n; ++j)
      for (std::int8_t sx = -1; sx <= 1; ++sx)
        for (std::int8_t sy = -1; sy <= 1; ++sy)
          for (std::int8_t sz = -1; sz <= 1; ++sz) {
            CandidatePair p;
            p.i = i;
            p.j = j;
            p.shift[0] = sx;
            p.shift[1] = sy;
            p.shift[2] = sz;
            if (boxes_overlap(aabb_[i], aabb_[j], image_offset(p.shift), margin)) out.push_back(p);
          }
}

void MonteCarloPacking::adapt_skin() {
  // A list that lasted at most two steps paid a rebuild for little: widen the skin by 1.2 (up
  // to max_skin); one that lasted four or more narrows it back (down to skin). Large early
  // moves then rebuild less often, the slow final approach evaluates fewer pairs.
  constexpr double kFactor = 1.2;
  const long lasted = steps() - last_rebuild_;
  last_rebuild_ = steps();
  double skin = skin_;
  if (lasted <= 2) skin = std::min(skin * kFactor, skin_max_);
  else if (lasted >= 4) skin = std::max(skin / kFactor, skin_min_);
  if (opt_.boundary == McBoundary::Periodic && skin > skin_) {
    // Keep every inflated box (width w + 2 skin) under half the period along each axis, as
    // find_candidates' fast path needs; a widening never goes below the current skin.
    Vec3 widest;
    for (const Aabb& b : aabb_)
      for (int k = 0; k < 3; ++k) widest[k] = std::max(widest[k], b.hi[k] - b.lo[k]);
    for (int k = 0; k < 3; ++k) skin = std::min(skin, 0.49 * (0.5 * box_size_[k] - widest[k]));
    skin = std::max(skin, skin_);
  }
  skin_ = skin;
}

bool MonteCarloPacking::needs_rebuild() const {
  if (rebuild_) return true;
  // The two largest surface displacements since the rebuild (mc_packing.hpp, step 1).
  double first = 0.0, second = 0.0;
  const std::size_t n = size();
  for (std::size_t i = 0; i < n; ++i) {
    double delta = norm(centroid_[i] - ref_centroid_[i]);
    if (!sphere_[i]) {  // a sphere occupies the same ball however it turns
      const Quat& q = quat_[i];
      const Quat& p = ref_quat_[i];
      // Vector part of q p*: its length is sin(theta / 2).
      const double vx = -q.w * p.x + q.x * p.w - q.y * p.z + q.z * p.y;
      const double vy = -q.w * p.y + q.x * p.z + q.y * p.w - q.z * p.x;
      const double vz = -q.w * p.z - q.x * p.y + q.y * p.x + q.z * p.w;
      delta += 2.0 * std::sqrt(vx * vx + vy * vy + vz * vz) * reach_[i];
    }
    if (delta > second) {
      second = std::min(delta, first);
      first = std::max(delta, first);
    }
  }
  return first + second >= 2.0 * skin_;
}

void MonteCarloPacking::set_reference_poses() {
  std::copy(centroid_.begin(), centroid_.end(), ref_centroid_.begin());
  std::copy(quat_.begin(), quat_.end(), ref_quat_.begin());
}

void MonteCarloPacking::merge_pairs(double margin) {
  find_candidates(margin, candidates_);
  set_reference_poses();
  rebuild_ = false;
  ++rebuilds_;
  // Both lists are sorted by (i, j, shift): the new pairs carry the warm-start caches of the
  // surviving ones (matched on the old pairs' packed keys).
  next_pairs_.resize(candidates_.size());
  std::size_t o = 0;
  const std::size_t old = pairs_.size();
  for (std::size_t k = 0; k < candidates_.size(); ++k) {
    const CandidatePair& c = candidates_[k];
    const std::uint64_t bodies = body_key(c.i, c.j);
    const std::uint8_t code = image_code(c.shift);
    while (o < old) {
      const std::uint64_t ob = body_key(keys_[o].i, keys_[o].j);
      if (ob > bodies || (ob == bodies && images_[o] >= code)) break;
      ++o;
    }
    const bool kept =
        o < old && body_key(keys_[o].i, keys_[o].j) == bodies && images_[o] == code;
    Pair& p = next_pairs_[k];
    p.i = c.i;
    p.j = c.j;
    std::copy(c.shift, c.shift + 3, p.shift);
    p.cache = kept ? pairs_[o].cache : ContactCache{};
  }
  pairs_.swap(next_pairs_);
  index_pairs();
}

inline double MonteCarloPacking::support(std::size_t i, const Vec3& n) const {
  return dot(n, origin_[i]) + shapes_[i].support_value(rot_[i].transpose_times(n));
}

bool MonteCarloPacking::separated(const Pair& p, const Vec3& offset) const {
  // For a near pair (boxes overlap): bounding spheres apart, or a separating plane:
  // h_i(n) + h_j(-n) < 0 is an exact certificate of no overlap, so the kernel is not needed
  // for pairs that stay apart.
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
  // Both supports inline: their square roots overlap instead of waiting one for the other.
  const double hi = support(p.i, n), hj = support(p.j, -n);
  return hi + (hj - dot(n, offset)) < 0.0;
}

void MonteCarloPacking::index_pairs() {
  keys_.resize(pairs_.size());
  images_.resize(pairs_.size());
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const Pair& p = pairs_[k];
    assert(std::abs(p.shift[0]) <= 1 && std::abs(p.shift[1]) <= 1 && std::abs(p.shift[2]) <= 1);
    keys_[k] = {p.i, p.j};
    images_[k] = image_code(p.shift);
  }
}

void MonteCarloPacking::find_near_pairs() {
  // One cheap test per candidate, bounding spheres or boxes: most candidates are apart, so
  // this pass over packed keys and balls or boxes leaves the rest of the evaluation to the few
  // near ones. Each thread scans a contiguous chunk into its own part of near_, then the
  // parts are closed up: pair order whatever the thread count.
  for (int code = 0; code < 27; ++code) {
    const std::int8_t shift[3] = {static_cast<std::int8_t>(code / 9 - 1),
                                  static_cast<std::int8_t>(code / 3 % 3 - 1),
                                  static_cast<std::int8_t>(code % 3 - 1)};
    image_table_[code] = image_offset(shift);  // code 13, inside the box: exactly 0
  }
  const std::size_t m = keys_.size();
  if (near_.size() < m) near_.resize(m);
  const int threads = worth_parallel(static_cast<long>(m)) ? thread_count() : 1;
  if (near_chunk_.size() < static_cast<std::size_t>(threads)) near_chunk_.resize(threads);
  const PairKey* key = keys_.data();
  const std::uint8_t* image = images_.data();
  const Ball* ball = ball_.data();
  const Vec3* table = image_table_;
  std::uint32_t* out = near_.data();
  std::size_t* found = near_chunk_.data();
  // Spheres only: the balls, which are the bodies. Otherwise the boxes, which are much tighter
  // than the balls for elongated or flat particles (the balls are tested in the next pass).
  const bool balls = all_spheres_;
  const Aabb* box = aabb_.data();
  int team = 1;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
#ifdef _OPENMP
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#else
    const int t = 0, nt = 1;
#endif
    const std::size_t lo = m * t / nt, hi = m * (t + 1) / nt;
    std::size_t c = lo;
    if (balls) {
      for (std::size_t k = lo; k < hi; ++k) {
        const Ball& bi = ball[key[k].i];
        const Ball& bj = ball[key[k].j];
        const Vec3& off = table[image[k]];
        const double dx = (bj.x + off.x) - bi.x, dy = (bj.y + off.y) - bi.y,
                     dz = (bj.z + off.z) - bi.z;
        const double reach = bi.r + bj.r;
        out[c] = static_cast<std::uint32_t>(k);
        c += dx * dx + dy * dy + dz * dz <= reach * reach ? 1 : 0;
      }
    } else {
      for (std::size_t k = lo; k < hi; ++k) {
        out[c] = static_cast<std::uint32_t>(k);
        c += boxes_overlap(box[key[k].i], box[key[k].j], table[image[k]]) ? 1 : 0;
      }
    }
    found[t] = c - lo;
    if (t == 0) team = nt;  // the team may be smaller than asked: the chunks are its own
  }
  std::size_t count = found[0];
  for (int t = 1; t < team; ++t) {
    const std::size_t lo = m * t / team;
    std::copy(out + lo, out + lo + found[t], out + count);
    count += found[t];
  }
  near_count_ = count;
}

void MonteCarloPacking::evaluate_pairs() {
  find_near_pairs();
  slots_.resize(near_count_);
  moves_.resize(near_count_);
  const long m = static_cast<long>(near_count_);
#pragma omp parallel for schedule(dynamic, 64) num_threads(thread_count()) if (worth_parallel(m))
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
      if (!(std::isfinite(r.depth) && r.depth > 0.0 && is_finite(r.normal))) continue;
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
    // A non-finite answer (never expected) is dropped rather than poisoning the packing.
    if (!(std::isfinite(r.depth) && r.depth > 0.0 && is_finite(r.normal) &&
          is_finite(r.point_a) && is_finite(r.point_b)))
      continue;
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
  const bool ls = combine_ == McCombine::LeastSquares || opt_.finish_overlap > 0.0;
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
        if (!(std::isfinite(r.depth) && r.depth > 0.0)) continue;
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
  if (combine_ == McCombine::LeastSquares) {
    t = solve_regularized(nn, t) * scale;
    scale /= count;
  } else {
    if (combine_ == McCombine::Average) scale /= count;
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

void MonteCarloPacking::move_jacobi() {
  // CSR of the overlapping pairs per particle; entries are (near position << 1) | side.
  const std::size_t n = size();
  build_adjacency(hits_.size(), [&](std::size_t k) {
    const std::uint32_t q = hits_[k];
    const PairKey& key = keys_[near_[q]];
    return std::array<std::uint32_t, 3>{q, key.i, key.j};
  });
  const bool walls = opt_.boundary == McBoundary::Walls;
  const bool ls = combine_ == McCombine::LeastSquares;
  const long nl = static_cast<long>(n);
#pragma omp parallel for schedule(static) num_threads(thread_count()) if (worth_parallel(nl))
  for (long i = 0; i < nl; ++i) {
    Vec3 t, r;
    Mat3 nn{};
    int count = 0;
    for (std::uint32_t e = adj_start_[i]; e < adj_start_[i + 1]; ++e) {
      const McPairMove& mv = moves_[adj_[e] >> 1];
      const Vec3& ti = (adj_[e] & 1u) ? mv.tj : mv.ti;
      t += ti;
      r += (adj_[e] & 1u) ? mv.rj : mv.ri;
      if (ls) add_normal(nn, ti);
      ++count;
    }
    if (walls) {
      t += walls_[i].t;
      r += walls_[i].r;
      if (ls) nn = nn + walls_[i].nn;
      count += walls_[i].count;
    }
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
  const bool ls = combine_ == McCombine::LeastSquares;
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
      if (!(std::isfinite(c.depth) && c.depth > 0.0 && is_finite(c.normal))) continue;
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
          if (!(std::isfinite(c.depth) && c.depth > 0.0)) continue;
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
  if (!(factor > 1.0)) return;
  // The reference poses grow with the box: the growth only widens the gaps between the
  // boxes (mc_packing.hpp, step 1), so only the moves count towards the skin.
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

Vec3 MonteCarloPacking::wrapped(Vec3 c) const {
  if (opt_.boundary != McBoundary::Periodic) return c;
  for (int k = 0; k < 3; ++k) {
    const double u = (c[k] - box_lo_[k]) / box_size_[k];
    if (u >= 0.0 && u < 1.0) continue;
    c[k] -= std::floor(u) * box_size_[k];
    if (c[k] >= box_lo_[k] + box_size_[k]) c[k] = box_lo_[k];  // rounding at the top edge
  }
  return c;
}

void MonteCarloPacking::wrap() {
  // Invalidates the pairs' image shifts: only at a neighbour-list rebuild or the end.
  if (opt_.boundary != McBoundary::Periodic) return;
  for (Vec3& c : centroid_) c = wrapped(c);
  rebuild_ = true;
}

}  // namespace polyell
