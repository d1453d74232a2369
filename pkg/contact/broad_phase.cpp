// SPDX-License-Identifier: MIT
#include "contact/broad_phase.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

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

  // Cell ranges of each box (unwrapped indices), relative to the grid origin.
  auto range = [&](const Aabb& b, int k, long& c0, long& c1) {
    c0 = floor_index(b.lo[k] - glo[k], edge[k]);
    c1 = floor_index(b.hi[k] - glo[k], edge[k]);
    if (!periodic_) {
      c0 = std::clamp(c0, 0L, dims[k] - 1);
      c1 = std::clamp(c1, 0L, dims[k] - 1);
    }
  };
  // Wrapped cell index and periodic image of unwrapped index u along axis k. A box lies within
  // one period of the box, so the integer division is only the fallback.
  auto wrap_axis = [&](long u, int k, long& w, std::int8_t& image) {
    const long d = dims[k];
    if (!periodic_ || (u >= 0 && u < d)) {
      w = u;
      image = 0;
    } else if (u < 0 && u >= -d) {
      w = u + d;
      image = -1;
    } else if (u >= d && u < 2 * d) {
      w = u - d;
      image = 1;
    } else {
      w = wrap(u, d);
      image = static_cast<std::int8_t>((u - w) / d);
    }
  };
  // Visits every cell a box covers: f(wrapped cell id, image per axis, first), where bit k of
  // `first` says the cell is the box's first along axis k (its lower corner's cell there).
  auto for_cells = [&](const long* r0, const long* r1, auto&& f) {
    std::int8_t image[3];
    long w[3];
    for (long cz = r0[2]; cz <= r1[2]; ++cz) {
      wrap_axis(cz, 2, w[2], image[2]);
      for (long cy = r0[1]; cy <= r1[1]; ++cy) {
        wrap_axis(cy, 1, w[1], image[1]);
        const std::size_t row = static_cast<std::size_t>((w[2] * dims[1] + w[1]) * dims[0]);
        const unsigned first_yz = (cy == r0[1] ? 2u : 0u) | (cz == r0[2] ? 4u : 0u);
        for (long cx = r0[0]; cx <= r1[0]; ++cx) {
          wrap_axis(cx, 0, w[0], image[0]);
          f(row + static_cast<std::size_t>(w[0]), image, first_yz | (cx == r0[0] ? 1u : 0u));
        }
      }
    }
  };

  // Counting sort of (cell, body) entries: count, prefix-sum, fill.
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t b = 0; b < n; ++b) {
    long r0[3], r1[3];
    for (int k = 0; k < 3; ++k) range(inflated_[b], k, r0[k], r1[k]);
    for_cells(r0, r1, [&](std::size_t c, const std::int8_t*, unsigned) { ++cell_start_[c + 1]; });
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  entries_.resize(cell_start_[ncell]);
  grouped_.resize(entries_.size());
  cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t b = 0; b < n; ++b) {
    long r0[3], r1[3];
    for (int k = 0; k < 3; ++k) range(inflated_[b], k, r0[k], r1[k]);
    for_cells(r0, r1, [&](std::size_t c, const std::int8_t* image, unsigned first) {
      Entry& e = entries_[cursor_[c]++];
      e.body = static_cast<std::uint32_t>(b);
      e.first = static_cast<std::uint8_t>(first);
      for (int k = 0; k < 3; ++k) e.image[k] = image[k];
    });
  }

  auto test_pair = [&](const Entry& ep, const Entry& eq) {
    const bool swap = ep.body > eq.body;
    const Entry& ei = swap ? eq : ep;
    const Entry& ej = swap ? ep : eq;
    const Aabb& bi = inflated_[ei.body];
    const Aabb& bj = inflated_[ej.body];
    CandidatePair pair;
    pair.i = ei.body;
    pair.j = ej.body;
    for (int k = 0; k < 3; ++k) {
      // In this cell's frame body b is displaced by -image_b periods, so j is seen at
      // image shift (image_i - image_j) relative to i.
      const int shift = ei.image[k] - ej.image[k];
      pair.shift[k] = static_cast<std::int8_t>(shift);
      const double off = periodic_ ? shift * size_[k] : 0.0;
      if (!(bi.lo[k] <= bj.hi[k] + off && bj.lo[k] + off <= bi.hi[k])) return;
    }
    out.push_back(pair);
  };
  // Pairs per cell, reported only by the cell that owns their intersection's lower corner:
  // both boxes cover the cell, so that corner lies in it exactly when, along every axis, one
  // of the two starts there (first_p | first_q == 7). Grouping a cell's entries by `first`
  // enumerates just those pairs: group 7 meets every group, 3 meets 4, 5 and 6, 5 meets 2 and
  // 6, 6 meets 1.
  static constexpr unsigned kMeets[][2] = {{0, 7}, {1, 7}, {2, 7}, {3, 7}, {4, 7}, {5, 7},
                                           {6, 7}, {3, 4}, {3, 5}, {3, 6}, {5, 6}, {1, 6},
                                           {2, 5}};
  for (std::size_t c = 0; c < ncell; ++c) {
    const std::uint32_t s = cell_start_[c], e = cell_start_[c + 1];
    if (e - s < 2) continue;
    std::uint32_t group[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (std::uint32_t p = s; p < e; ++p) ++group[entries_[p].first + 1];
    for (int g = 0; g < 8; ++g) group[g + 1] += group[g];
    std::uint32_t fill[8];
    for (int g = 0; g < 8; ++g) fill[g] = s + group[g];
    for (std::uint32_t p = s; p < e; ++p) grouped_[fill[entries_[p].first]++] = entries_[p];
    const Entry* cell = grouped_.data() + s;
    for (std::uint32_t p = group[7]; p < group[8]; ++p)
      for (std::uint32_t q = p + 1; q < group[8]; ++q) test_pair(cell[p], cell[q]);
    for (const auto& m : kMeets)
      for (std::uint32_t p = group[m[0]]; p < group[m[0] + 1]; ++p)
        for (std::uint32_t q = group[m[1]]; q < group[m[1] + 1]; ++q) test_pair(cell[p], cell[q]);
  }
  // Order by (i, j) in O(pairs): bucket by i (counting sort), then each short bucket by j.
  count_.assign(n + 1, 0);
  for (const CandidatePair& p : out) ++count_[p.i + 1];
  for (std::size_t b = 0; b < n; ++b) count_[b + 1] += count_[b];
  scratch_.resize(out.size());
  cursor_.assign(count_.begin(), count_.end() - 1);
  for (const CandidatePair& p : out) scratch_[cursor_[p.i]++] = p;
  for (std::size_t b = 0; b < n; ++b) {
    CandidatePair* first = scratch_.data() + count_[b];
    CandidatePair* last = scratch_.data() + count_[b + 1];
    for (CandidatePair* x = first + 1; x < last; ++x) {  // insertion sort: buckets are short
      const CandidatePair v = *x;
      CandidatePair* y = x;
      for (; y > first && (y - 1)->j > v.j; --y) *y = *(y - 1);
      *y = v;
    }
  }
  out.swap(scratch_);
}

}  // namespace polyell
