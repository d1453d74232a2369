// SPDX-License-Identifier: MIT
#include "contact/broad_phase.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "base/parallel.hpp"

namespace polyell {

namespace {

inline long floor_index(double x, double cell) { return static_cast<long>(std::floor(x / cell)); }
inline long wrap(long k, long n) {
  const long r = k % n;
  return r < 0 ? r + n : r;
}

}  // namespace

void BroadPhase::set_open() { periodic_ = false; }

void BroadPhase::set_periodic(const Vec3& lo, const Vec3& size) {
  validate_finite(lo, "periodic box lo");
  validate_finite(size, "periodic box size");
  for (int k = 0; k < 3; ++k) {
    if (!(size[k] > 0.0)) {
      std::ostringstream msg;
      msg << "periodic box size[" << k << "] must be > 0, got " << size[k];
      throw std::invalid_argument(msg.str());
    }
  }
  periodic_ = true;
  lo_ = lo;
  size_ = size;
}

void BroadPhase::find_pairs(const Aabb* boxes, std::size_t n, double margin,
                            std::vector<CandidatePair>& out) {
  out.clear();
  if (n < 2) return;
  inflated_.resize(n);
  extents_.resize(n);
  Vec3 glo{1e300, 1e300, 1e300}, ghi{-1e300, -1e300, -1e300};
  for (std::size_t b = 0; b < n; ++b) {
    Aabb box = boxes[b];
    for (int k = 0; k < 3; ++k) {
      box.lo[k] -= margin;
      box.hi[k] += margin;
      glo[k] = std::min(glo[k], box.lo[k]);
      ghi[k] = std::max(ghi[k], box.hi[k]);
    }
    inflated_[b] = box;
    extents_[b] = std::max({box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z});
  }
  if (periodic_) {
    for (std::size_t b = 0; b < n; ++b) {
      for (int k = 0; k < 3; ++k) {
        if (inflated_[b].hi[k] - inflated_[b].lo[k] >= 0.5 * size_[k]) {
          std::ostringstream msg;
          msg << "periodic box too small: body " << b << " spans "
              << inflated_[b].hi[k] - inflated_[b].lo[k] << " m along axis " << k
              << " (with margin), which must be < half the box size " << 0.5 * size_[k];
          throw std::invalid_argument(msg.str());
        }
      }
    }
    glo = lo_;
    ghi = lo_ + size_;
  }

  // Cell size: 1.2 x median extent, enlarged until the grid has at most ~8 cells per box.
  if (fixed_cell_ > 0.0) {
    cell_ = fixed_cell_;
  } else {
    const std::size_t mid = n / 2;  // extents_ is scratch: reordering it is fine
    std::nth_element(extents_.begin(), extents_.begin() + mid, extents_.end());
    cell_ = 1.2 * extents_[mid];
  }
  long dims[3];
  for (;;) {
    double cells = 1.0;
    for (int k = 0; k < 3; ++k) {
      dims[k] = std::max(1L, static_cast<long>(std::ceil((ghi[k] - glo[k]) / cell_)));
      if (periodic_) dims[k] = std::max(1L, static_cast<long>(std::floor(size_[k] / cell_)));
      cells *= static_cast<double>(dims[k]);
    }
    if (cells <= 8.0 * static_cast<double>(n) + 64.0) break;
    cell_ *= 1.25;
  }
  // In periodic mode the cell edge is size/dims (>= cell_) so the grid tiles the box exactly.
  double edge[3];
  for (int k = 0; k < 3; ++k) edge[k] = periodic_ ? size_[k] / dims[k] : cell_;
  const std::size_t ncell = static_cast<std::size_t>(dims[0] * dims[1] * dims[2]);

  // Cell range of each box along each axis (unwrapped indices), relative to the grid origin.
  spans_.resize(n);
  for (std::size_t b = 0; b < n; ++b) {
    for (int k = 0; k < 3; ++k) {
      long c0 = floor_index(inflated_[b].lo[k] - glo[k], edge[k]);
      long c1 = floor_index(inflated_[b].hi[k] - glo[k], edge[k]);
      if (!periodic_) {
        c0 = std::clamp(c0, 0L, dims[k] - 1);
        c1 = std::clamp(c1, 0L, dims[k] - 1);
      }
      spans_[b].c0[k] = c0;
      spans_[b].c1[k] = c1;
    }
  }
  // Wrapped cell index and periodic image of the unwrapped index u along axis k; the cell
  // loops below then step the wrapped index incrementally.
  auto wrap_axis = [&](long u, int k, long& w, int& image) {
    if (!periodic_) {
      w = u;
      image = 0;
      return;
    }
    w = wrap(u, dims[k]);
    image = static_cast<int>((u - w) / dims[k]);
  };
  // Visits every cell a box covers: f(key, image per axis) with key = 8 x (wrapped cell id) +
  // first, where bit k of `first` says the cell is the box's first along axis k.
  auto for_cells = [&](const Span& sp, auto&& f) {
    long w0[3];
    int i0[3];
    for (int k = 0; k < 3; ++k) wrap_axis(sp.c0[k], k, w0[k], i0[k]);
    std::int8_t image[3];
    long wz = w0[2];
    image[2] = static_cast<std::int8_t>(i0[2]);
    for (long cz = sp.c0[2]; cz <= sp.c1[2]; ++cz) {
      long wy = w0[1];
      image[1] = static_cast<std::int8_t>(i0[1]);
      for (long cy = sp.c0[1]; cy <= sp.c1[1]; ++cy) {
        const std::size_t row = static_cast<std::size_t>((wz * dims[1] + wy) * dims[0]);
        const unsigned first_yz = (cy == sp.c0[1] ? 2u : 0u) | (cz == sp.c0[2] ? 4u : 0u);
        long wx = w0[0];
        image[0] = static_cast<std::int8_t>(i0[0]);
        for (long cx = sp.c0[0]; cx <= sp.c1[0]; ++cx) {
          f(8 * (row + static_cast<std::size_t>(wx)) + (first_yz | (cx == sp.c0[0] ? 1u : 0u)),
            image);
          if (++wx == dims[0]) wx = 0, ++image[0];
        }
        if (++wy == dims[1]) wy = 0, ++image[1];
      }
      if (++wz == dims[2]) wz = 0, ++image[2];
    }
  };

  // Counting sort of (cell, body) entries keyed by (cell, first), so each cell's entries come
  // grouped by `first` (and by body within a group): count, prefix-sum, fill.
  const std::size_t nkey = 8 * ncell;
  cell_start_.assign(nkey + 1, 0);
  for (std::size_t b = 0; b < n; ++b)
    for_cells(spans_[b], [&](std::size_t key, const std::int8_t*) { ++cell_start_[key + 1]; });
  for (std::size_t c = 0; c < nkey; ++c) cell_start_[c + 1] += cell_start_[c];
  entries_.resize(cell_start_[nkey]);
  cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
  const double period[3] = {periodic_ ? size_[0] : 0.0, periodic_ ? size_[1] : 0.0,
                            periodic_ ? size_[2] : 0.0};
  for (std::size_t b = 0; b < n; ++b) {
    const Aabb& box = inflated_[b];
    for_cells(spans_[b], [&](std::size_t key, const std::int8_t* image) {
      Entry& e = entries_[cursor_[key]++];
      for (int k = 0; k < 3; ++k) {
        const double off = image[k] * period[k];  // 0 in open mode: the box exactly
        e.lo[k] = box.lo[k] - off;
        e.hi[k] = box.hi[k] - off;
        e.image[k] = image[k];
      }
      e.body = static_cast<std::uint32_t>(b);
    });
  }

  // Pairs per cell, reported only by the cell that owns their intersection's lower corner:
  // both boxes cover the cell, so that corner lies in it exactly when, along every axis, one
  // of the two starts there (first_p | first_q == 7). The grouping by `first` enumerates just
  // those pairs: group 7 meets every group, 3 meets 4, 5 and 6, 5 meets 2 and 6, 6 meets 1.
  // The box test has no branches: every tested pair of entries is written and kept if the
  // boxes (as seen in the cell) overlap; bodies and images are looked up for the kept ones.
  static constexpr unsigned kMeets[][2] = {{0, 7}, {1, 7}, {2, 7}, {3, 7}, {4, 7}, {5, 7},
                                           {6, 7}, {3, 4}, {3, 5}, {3, 6}, {5, 6}, {1, 6},
                                           {2, 5}};
  const Entry* cell = entries_.data();
  // One range of cells: every tested pair of entries is written to buf (grown as needed) and
  // kept if the boxes overlap; returns how many were kept.
  auto test_cells = [&](std::size_t c_lo, std::size_t c_hi, std::vector<Tested>& buf) {
    std::size_t found = 0;
    auto test_range = [&](std::uint32_t p, std::uint32_t q0, std::uint32_t q1) {
      const Entry& ep = cell[p];
      const double lx = ep.lo[0], ly = ep.lo[1], lz = ep.lo[2];
      const double hx = ep.hi[0], hy = ep.hi[1], hz = ep.hi[2];
      Tested* out_pairs = buf.data();
      for (std::uint32_t q = q0; q < q1; ++q) {
        const Entry& eq = cell[q];
        const bool overlap = (lx <= eq.hi[0]) & (eq.lo[0] <= hx) & (ly <= eq.hi[1]) &
                             (eq.lo[1] <= hy) & (lz <= eq.hi[2]) & (eq.lo[2] <= hz);
        out_pairs[found] = {p, q};
        found += overlap ? 1 : 0;
      }
    };
    for (std::size_t c = c_lo; c < c_hi; ++c) {
      const std::uint32_t* g = cell_start_.data() + 8 * c;  // group f: [g[f], g[f + 1])
      const std::uint32_t count = g[8] - g[0];
      if (count < 2) continue;
      // At most count (count - 1) / 2 tests, each writing one slot.
      const std::size_t bound = found + std::size_t(count) * (count - 1) / 2;
      if (buf.size() < bound) buf.resize(std::max(bound, 2 * buf.size()));
      for (std::uint32_t p = g[7]; p < g[8]; ++p) test_range(p, p + 1, g[8]);
      for (const auto& m : kMeets) {
        if (g[m[0]] == g[m[0] + 1] || g[m[1]] == g[m[1] + 1]) continue;
        for (std::uint32_t p = g[m[0]]; p < g[m[0] + 1]; ++p) test_range(p, g[m[1]], g[m[1] + 1]);
      }
    }
    return found;
  };
  const int threads = threads_ > 1 && worth_parallel(static_cast<long>(n)) ? threads_ : 1;
  if (scratch_.size() < 4 * n) scratch_.resize(4 * n);
  std::size_t found = 0;
  int team = 1;
  if (threads == 1) {
    found = test_cells(0, ncell, scratch_);
  } else {
    // Contiguous ranges of cells, closed up in cell order: the serial order of the pairs.
    if (team_scratch_.size() < static_cast<std::size_t>(threads)) team_scratch_.resize(threads);
    team_found_.assign(threads, 0);
#pragma omp parallel num_threads(threads)
    {
      const TeamMember me = team_member();
      const int t = me.thread, nt = me.size;
      std::vector<Tested>& buf = team_scratch_[t];
      if (buf.size() < 4 * n / nt + 64) buf.resize(4 * n / nt + 64);
      // Counted locally (team_found_'s slots share a cache line), stored once.
      team_found_[t] = test_cells(me.lo(ncell), me.hi(ncell), buf);
      if (t == 0) team = nt;
    }
    for (int t = 0; t < team; ++t) found += team_found_[t];
    if (scratch_.size() < found) scratch_.resize(found);
    std::size_t at = 0;
    for (int t = 0; t < team; ++t) {
      std::copy(team_scratch_[t].begin(), team_scratch_[t].begin() + team_found_[t], scratch_.begin() + at);
      at += team_found_[t];
    }
  }
  // The kept pairs as (i < j, image of j relative to i): in a cell's frame body b is displaced
  // by -image_b periods, so j is seen at image shift (image_i - image_j) relative to i.
  auto candidate = [&](const Tested& t) {
    const Entry& ep = cell[t.p];
    const Entry& eq = cell[t.q];
    const bool swap = ep.body > eq.body;
    const Entry& ei = swap ? eq : ep;
    const Entry& ej = swap ? ep : eq;
    CandidatePair pair;
    pair.i = ei.body;
    pair.j = ej.body;
    for (int k = 0; k < 3; ++k) pair.shift[k] = static_cast<std::int8_t>(ei.image[k] - ej.image[k]);
    return pair;
  };
  // Order by (i, j) in O(pairs + n): two stable counting sorts, by j, then by i (ties, the
  // images of one pair, stay in the order they were found). Each thread counts its contiguous
  // range of the input per body, the offsets run over (body, thread) in that order, and each
  // thread scatters its range from its own offsets: every body's items keep the input order
  // whatever the team (on one thread, the plain serial sort).
  by_j_.resize(found);
  out.resize(found);
  const int sort_threads = found < static_cast<std::size_t>(kParallelMinItems) ? 1 : threads;
  team_count_.resize(static_cast<std::size_t>(sort_threads) * n);
#pragma omp parallel num_threads(sort_threads) if (sort_threads > 1)
  {
    const TeamMember me = team_member();
    const int t = me.thread, nt = me.size;
    const std::size_t lo = me.lo(found), hi = me.hi(found);
    std::uint32_t* mine = team_count_.data() + static_cast<std::size_t>(t) * n;
    auto offsets = [&] {  // (body, thread) order; one thread, the others wait
#pragma omp barrier
#pragma omp single
      {
        std::uint32_t at = 0;
        for (std::size_t b = 0; b < n; ++b)
          for (int u = 0; u < nt; ++u) {
            std::uint32_t& c = team_count_[static_cast<std::size_t>(u) * n + b];
            const std::uint32_t k = c;
            c = at;
            at += k;
          }
      }
    };
    std::fill(mine, mine + n, 0u);
    for (std::size_t p = lo; p < hi; ++p) {
      const Tested& e = scratch_[p];
      ++mine[std::max(cell[e.p].body, cell[e.q].body)];
    }
    offsets();
    for (std::size_t p = lo; p < hi; ++p) {
      const CandidatePair c = candidate(scratch_[p]);
      by_j_[mine[c.j]++] = c;
    }
#pragma omp barrier
    std::fill(mine, mine + n, 0u);
    for (std::size_t p = lo; p < hi; ++p) ++mine[by_j_[p].i];
    offsets();
    for (std::size_t p = lo; p < hi; ++p) out[mine[by_j_[p].i]++] = by_j_[p];
  }
}

}  // namespace polyell
