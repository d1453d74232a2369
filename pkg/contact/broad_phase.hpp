// SPDX-License-Identifier: MIT
// Broad phase: candidate pairs of overlapping axis-aligned boxes on a uniform cell grid.
// Reference: the linked-cell method (Allen & Tildesley, "Computer Simulation of Liquids",
// 2nd ed. 2017, sec. 5.3), here with multi-cell insertion so polydisperse boxes (size ratio
// 12.5) need no hierarchy, and an owner-cell rule instead of a hash set to report each pair
// once: a pair is reported by the cell that holds the lower corner of the two boxes'
// intersection. The owner test is done on integer cell indices before any coordinate is
// read (floor is monotonic, so the owner of max(lo_i, lo_j) is max of the two lo cells): each
// entry records along which axes the cell is its box's first, and a cell pairs only the
// entries that together are first along all three. Periodic images are integers carried by
// the entries, so no rounding decides a pair.
// Cost O(n + cells + pairs) per call; buffers are reused, so repeated calls with a similar n
// do not allocate.
//
// Periodic mode (cube or box [lo, lo + size)): boxes may straddle the boundary; a pair (i, j)
// is reported with the integer image `shift` such that box j translated by shift * size
// overlaps box i. Requires every box extent + margin < size / 2 along each axis.
#pragma once

#include <cstdint>
#include <vector>

#include "shape/poly_ellipsoid.hpp"

namespace polyell {

struct CandidatePair {
  std::uint32_t i = 0, j = 0;  // i < j
  std::int8_t shift[3] = {0, 0, 0};  // periodic image of j: position_j + shift * size
};

class BroadPhase {
 public:
  /// Non-periodic (the default).
  void set_open();
  /// Periodic box [lo, lo + size); size components > 0 (else std::invalid_argument).
  void set_periodic(const Vec3& lo, const Vec3& size);
  bool periodic() const { return periodic_; }

  /// Cell edge length; 0 (the default) picks 1.2 x the median box extent, enlarged if the grid
  /// would exceed 8 cells per box.
  void set_cell_size(double cell_size) { fixed_cell_ = cell_size; }
  /// OpenMP threads of find_pairs (1, the default: serial; from 2048 boxes on). The cell tests
  /// run over contiguous ranges of cells and the two sorts as per-thread counting sorts over
  /// contiguous ranges of pairs: the output is the serial one, bitwise, whatever the team.
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }

  /// All pairs (i < j) whose boxes, each inflated by `margin` on every side, overlap.
  /// Output is sorted by (i, j) (ties, i.e. several periodic images, in a fixed order) and
  /// deterministic. Boxes must be finite.
  void find_pairs(const Aabb* boxes, std::size_t n, double margin, std::vector<CandidatePair>& out);

  /// Cell size used by the last call (for diagnostics and benchmarks).
  double cell_size() const { return cell_; }

 private:
  bool periodic_ = false;
  Vec3 lo_, size_;
  double fixed_cell_ = 0.0, cell_ = 0.0;
  int threads_ = 1;
  // One (cell, body) entry: the body's inflated box as seen in this cell, i.e. translated by
  // -image periods (so a pair's test in a cell is a plain box test), the body and the image.
  // Entries are sorted by (cell, first), where bit k of first says the box's lower corner lies
  // in this cell's slab along axis k.
  struct Entry {
    double lo[3], hi[3];
    std::uint32_t body;
    std::int8_t image[3];
  };
  struct Tested {  // a tested pair of entries, kept when the boxes overlap
    std::uint32_t p, q;
  };
  struct Span {  // a box's cell range per axis, unwrapped, inclusive
    long c0[3], c1[3];
  };
  // Reused buffers.
  std::vector<std::uint32_t> cell_start_, cursor_;  // cell_start_: per (cell, first)
  std::vector<Tested> scratch_;
  std::vector<CandidatePair> by_j_;  // the found pairs ordered by j (first of the two sorts)
  std::vector<std::vector<Tested>> team_scratch_;  // per thread of the cell tests (team > 1)
  std::vector<std::size_t> team_found_;
  std::vector<std::uint32_t> team_count_;  // per thread x body: the counting sorts' offsets
  std::vector<Span> spans_;
  std::vector<Entry> entries_;
  std::vector<double> extents_;
  std::vector<Aabb> inflated_;
};

}  // namespace polyell
