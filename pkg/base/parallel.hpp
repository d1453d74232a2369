// SPDX-License-Identifier: MIT
// OpenMP helpers of both engines. Loops write per-item results only; sums over items run in
// fixed chunks added in chunk order, so a result does not depend on the number of threads.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#define POLYELL_PRAGMA(x) _Pragma(#x)
#ifdef _OPENMP
#define POLYELL_PARALLEL_FOR(threads) \
  POLYELL_PRAGMA(omp parallel for schedule(static) num_threads(threads) if (threads > 1))
#else
#define POLYELL_PARALLEL_FOR(threads)
#endif

namespace polyell {

/// Below this many items a parallel region costs more than it saves (and on a loaded machine a
/// descheduled thread stalls the barrier): the MC engine's loops run serially there.
constexpr long kParallelMinItems = 2048;
inline bool worth_parallel(long items) { return items >= kParallelMinItems; }

/// Inside a parallel region: this thread's number and the team's size (0 and 1 without
/// OpenMP), and the thread's share [lo, hi) of m items in contiguous ranges in thread order.
struct TeamMember {
  int thread = 0, size = 1;
  std::size_t lo(std::size_t m) const { return m * thread / size; }
  std::size_t hi(std::size_t m) const { return m * (thread + 1) / size; }
};
inline TeamMember team_member() {
#ifdef _OPENMP
  return {omp_get_thread_num(), omp_get_num_threads()};
#else
  return {};
#endif
}

inline int default_thread_count() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

/// Items per chunk of chunked_sum (a serial loop that restarts its partial sum every kSumChunk
/// items and adds the partials in order reproduces chunked_sum bitwise).
constexpr std::size_t kSumChunk = 2048;

/// Sum of f(i, acc) over i < n; T needs T{} and +=. Chunk partials are added in order.
template <class T, class F>
T chunked_sum(std::size_t n, int threads, F f) {
  constexpr std::size_t kChunk = kSumChunk;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  if (chunks <= 1) {
    T acc{};
    for (std::size_t i = 0; i < n; ++i) f(i, acc);
    return acc;
  }
  std::vector<T> partial(chunks);
  const long nc = static_cast<long>(chunks);
  POLYELL_PARALLEL_FOR(threads)
  for (long c = 0; c < nc; ++c) {
    T acc{};
    const std::size_t end = std::min(n, (c + 1) * kChunk);
    for (std::size_t i = c * kChunk; i < end; ++i) f(i, acc);
    partial[c] = acc;
  }
  T total{};
  for (const T& p : partial) total += p;
  return total;
}

}  // namespace polyell
