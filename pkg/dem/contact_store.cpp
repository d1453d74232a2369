// SPDX-License-Identifier: MIT
// ContactStore: the Verlet list's rebuild with the state of persisting pairs carried over,
// each body's pairs, the per-pair constants.
#include "dem/contact_store.hpp"

#include <algorithm>
#include <limits>

#include "base/parallel.hpp"

namespace polyell {

void ContactStore::init(std::size_t n, std::size_t nw, bool with_rolling) {
  pairs.clear();
  pair_state.clear();
  pair_out.clear();
  rolling = with_rolling;
  pair_rolling.clear();
  wall_state.assign(n * nw, PairState{});
  wall_out.assign(n * nw, Output{});
  wall_rolling.assign(rolling ? n * nw : 0, Rolling{});
  pair_couple.clear();
  wall_couple.assign(rolling ? n * nw : 0, Vec3{});
  wall_clear.assign(n * nw, -std::numeric_limits<double>::infinity());
  need_rebuild = true;
}

double ContactStore::rebuild(const BodyStore& bodies, double margin) {
  const std::size_t n = bodies.size();
  boxes.resize(n);
  const long ln = static_cast<long>(n);
  POLYELL_PARALLEL_FOR(threads)
  for (long i = 0; i < ln; ++i)
    boxes[i] = bodies.shape[i].aabb(bodies.origin[i], bodies.shape_orientation(std::size_t(i)));
  fresh_.reserve(pairs.size() + n);
  broad_phase.set_threads(threads);
  broad_phase.find_pairs(boxes.data(), n, 0.5 * margin, fresh_);
  // Carry the state of persisting pairs (both lists are sorted by (i, j)); every entry is
  // written once, carried or new (no fill first: the list is rebuilt every few steps).
  carried_.resize(fresh_.size());
  carried_rolling_.resize(rolling ? fresh_.size() : 0);
  std::size_t old = 0;
  double released = 0.0;
  for (std::size_t p = 0; p < fresh_.size(); ++p) {
    const std::uint64_t key = (std::uint64_t(fresh_[p].i) << 32) | fresh_[p].j;
    while (old < pairs.size()) {
      const std::uint64_t k = (std::uint64_t(pairs[old].i) << 32) | pairs[old].j;
      if (k >= key) break;
      if (pair_state[old].active) released += stored_energy(pair_state[old], pair_roll(old));
      ++old;
    }
    const bool kept = old < pairs.size() && pairs[old].i == fresh_[p].i && pairs[old].j == fresh_[p].j;
    carried_[p] = kept ? pair_state[old] : PairState{};
    if (rolling) carried_rolling_[p] = kept ? pair_rolling[old] : Rolling{};
    if (kept) ++old;
  }
  for (; old < pairs.size(); ++old)
    if (pair_state[old].active) released += stored_energy(pair_state[old], pair_roll(old));
  pairs.swap(fresh_);
  pair_state.swap(carried_);
  pair_rolling.swap(carried_rolling_);
  pair_out.resize(pairs.size());  // every field read is rewritten by the next contact pass
  pair_couple.resize(rolling ? pairs.size() : 0);
  index(bodies);
  need_rebuild = false;
  return released;
}

void ContactStore::index(const BodyStore& b) {
  const std::size_t n = b.size();
  // CSR of each body's pairs in pair order: entry = 2 * pair + (body is B).
  body_start.assign(n + 1, 0);
  for (const CandidatePair& c : pairs) {
    ++body_start[c.i + 1];
    ++body_start[c.j + 1];
  }
  for (std::size_t i = 0; i < n; ++i) body_start[i + 1] += body_start[i];
  body_entries.resize(2 * pairs.size());
  fill_.assign(body_start.begin(), body_start.end() - 1);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    body_entries[fill_[pairs[p].i]++] = std::uint32_t(2 * p);
    body_entries[fill_[pairs[p].j]++] = std::uint32_t(2 * p + 1);
  }
  // The thread that runs a body's first pair adds the forces of its pairs in its run; the
  // body loop gathers those of later runs (contact_store.hpp).
  owner_end.resize(n);
  gather_from.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t s = body_start[i], e = body_start[i + 1];
    std::uint32_t end = 0, g = e;
    if (s < e) {
      const std::size_t first = body_entries[s] >> 1;
      int t = 0;
      while (pass_end(t) <= first) ++t;
      end = std::uint32_t(pass_end(t));
      for (g = s; g < e && (body_entries[g] >> 1) < end;) ++g;
    }
    owner_end[i] = end;
    gather_from[i] = g;
  }
  pair_mass.resize(pairs.size());
  pair_radius.resize(pairs.size());
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const std::uint32_t i = pairs[p].i, j = pairs[p].j;
    pair_mass[p] = b.mass[i] * b.mass[j] / (b.mass[i] + b.mass[j]);
    pair_radius[p] =
        b.sphere[i] && b.sphere[j]
            ? effective_radius(b.bound[i], b.bound[j], 1e-6 * std::min(b.bound[i], b.bound[j]))
            : 0.0;
  }
}

}  // namespace polyell
