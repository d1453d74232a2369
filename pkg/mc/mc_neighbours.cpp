// SPDX-License-Identifier: MIT
// Neighbour finding of the Monte Carlo relaxation (mc_packing.hpp, step 1): poses and boxes,
// the candidate list with its adaptive skin and the rebuild test, the near-pair pass, and
// periodic wrapping. The evaluation and the moves are in mc_step.cpp.
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include "base/parallel.hpp"
#include "mc/mc_packing.hpp"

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

}  // namespace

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
    broad_phase_.set_threads(thread_count());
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
  if (lasted <= 2)
    skin = std::min(skin * kFactor, skin_max_);
  else if (lasted >= 4)
    skin = std::max(skin / kFactor, skin_min_);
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
  // surviving ones (matched on the old pairs' packed keys). Each thread merges a contiguous
  // range of the new list from the old pair its first one would meet (a binary search).
  const std::size_t m = candidates_.size(), old = pairs_.size();
  next_pairs_.resize(m);
  const auto before = [&](std::size_t o, std::uint64_t bodies, std::uint8_t code) {
    const std::uint64_t ob = body_key(keys_[o].i, keys_[o].j);
    return ob < bodies || (ob == bodies && images_[o] < code);
  };
  const int threads = worth_parallel(static_cast<long>(m)) ? thread_count() : 1;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const TeamMember me = team_member();
    const std::size_t k_lo = me.lo(m), k_hi = me.hi(m);
    std::size_t o = 0;
    if (k_lo < k_hi && me.thread > 0) {
      const CandidatePair& c = candidates_[k_lo];
      const std::uint64_t bodies = body_key(c.i, c.j);
      const std::uint8_t code = image_code(c.shift);
      std::size_t lo = 0, hi = old;  // the first old pair not before c
      while (lo < hi) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (before(mid, bodies, code)) {
          lo = mid + 1;
        } else {
          hi = mid;
        }
      }
      o = lo;
    }
    for (std::size_t k = k_lo; k < k_hi; ++k) {
      const CandidatePair& c = candidates_[k];
      const std::uint64_t bodies = body_key(c.i, c.j);
      const std::uint8_t code = image_code(c.shift);
      while (o < old && before(o, bodies, code)) ++o;
      const bool kept = o < old && body_key(keys_[o].i, keys_[o].j) == bodies && images_[o] == code;
      Pair& p = next_pairs_[k];
      p.i = c.i;
      p.j = c.j;
      std::copy(c.shift, c.shift + 3, p.shift);
      p.cache = kept ? pairs_[o].cache : ContactCache{};
    }
  }
  pairs_.swap(next_pairs_);
  index_pairs();
}

void MonteCarloPacking::index_pairs() {
  keys_.resize(pairs_.size());
  images_.resize(pairs_.size());
  const long m = static_cast<long>(pairs_.size());
#pragma omp parallel for schedule(static) num_threads(thread_count()) if (worth_parallel(m))
  for (long k = 0; k < m; ++k) {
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
    const TeamMember me = team_member();
    const int t = me.thread, nt = me.size;
    const std::size_t lo = me.lo(m), hi = me.hi(m);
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
