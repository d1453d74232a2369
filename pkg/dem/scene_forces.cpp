// SPDX-License-Identifier: MIT
// DemScene contact pass: narrow phase per candidate pair and wall, contact law, per-body
// gathering in a fixed order, Cundall local damping, energy tallies; one code path for any
// number of threads (compute_forces).
#include <algorithm>
#include <cmath>
#include <limits>

#include "base/parallel.hpp"
#include "dem/scene.hpp"

namespace polyell {

namespace {

inline double effective_radius(double ra, double rb, double floor) {
  const double r = std::isinf(rb) ? ra : (ra * rb) / (ra + rb);
  return r > floor ? r : floor;
}

inline double sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

}  // namespace

void DemScene::build_pair_constants() {
  pair_mass_.resize(pairs_.size());
  pair_radius_.resize(pairs_.size());
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const std::uint32_t i = pairs_[p].i, j = pairs_[p].j;
    pair_mass_[p] = mass_[i] * mass_[j] / (mass_[i] + mass_[j]);
    pair_radius_[p] = sphere_[i] && sphere_[j]
                          ? effective_radius(bound_[i], bound_[j], 1e-6 * std::min(bound_[i], bound_[j]))
                          : 0.0;
  }
}

void DemScene::release(PairState& state, ContactOutput& out, double dt_advance) const {
  if (quiet(state, out)) return;
  // The springs' energy is lost when the contact opens (it vanishes with k_t, k_r as d -> 0).
  const double stored = state.active ? state.history.stored_energy() : 0.0;
  if (state.active) {
    state.active = false;
    state.history = ContactHistory{};
  }
  out.active = out.sliding = out.not_converged = out.cold = false;
  out.iterations = -1;
  out.elastic = out.damping_work = 0.0;
  out.friction_work = dt_advance > 0.0 ? stored : 0.0;
}

void DemScene::pair_contact(std::size_t p, double dt_advance) {
  const std::uint32_t i = pairs_[p].i, j = pairs_[p].j;
  PairState& st = pair_state_[p];
  ContactOutput& o = pair_out_[p];
  const double reach = bound_[i] + bound_[j];
  const Vec3 centre_line = origin_[j] - origin_[i];
  if (norm2(centre_line) >= reach * reach) return release(st, o, dt_advance);
  const bool spheres = sphere_[i] && sphere_[j];
  const double travel = travel_[i] + travel_[j];
  if (!st.active && st.cache.valid && !spheres) {
    // Certificate of separation: any n with h_A(n) + h_B(-n) < 0 separates the pair; the last
    // query's normal usually still does, which saves the Newton solve for most candidates.
    // While the bodies have moved less than the certified gap it need not even be evaluated
    // (5 % allowance for the rotation within a step).
    if (st.certified && 1.05 * (travel - st.cert_travel) < -st.cert_gap)
      return release(st, o, dt_advance);
    const Vec3& n = st.cache.normal;
    const double gap = shape_[i].support_value(q_shape_[i].inverse_rotate(n)) +
                       shape_[j].support_value(q_shape_[j].inverse_rotate(-n)) - dot(n, centre_line);
    if (gap < 0.0) {
      st.certified = true;
      st.cert_gap = gap;
      st.cert_travel = travel;
      return release(st, o, dt_advance);
    }
  }
  st.certified = false;
  const bool cold = !st.cache.valid;
  const ContactResult r =
      spheres ? sphere_sphere_contact(bound_[i], origin_[i], bound_[j], origin_[j], &st.cache)
              : contact(shape_[i], origin_[i], q_shape_[i], shape_[j], origin_[j], q_shape_[j],
                        &st.cache, contact_options_);
  if (!(r.depth > 0.0)) {
    release(st, o, dt_advance);
    o.not_converged = r.status == ContactStatus::NotConverged;
    o.iterations = r.iterations;
    o.cold = cold;
    if (st.cache.valid && r.status == ContactStatus::Separated) {
      st.certified = true;  // -depth is the distance, attained along the new cached normal
      st.cert_gap = r.depth;
      st.cert_travel = travel;
    }
    return;
  }
  const double radius =
      spheres ? pair_radius_[p]
              : effective_radius(r.radius_a, r.radius_b, 1e-6 * std::min(bound_[i], bound_[j]));
  contact_force(st, o, r, i, long(j), radius, pair_mass_[p], dt_advance);
  o.not_converged = r.status == ContactStatus::NotConverged;
  o.iterations = r.iterations;
  o.cold = cold;
}

void DemScene::contact_force(PairState& st, ContactOutput& o, const ContactResult& r,
                             std::size_t i, long j, double radius, double mass,
                             double dt_advance) const {
  // Body i is A; B is body j, or for j < 0 a wall: at rest, of infinite mass and arm.
  if (!st.active) {
    st.active = true;
    st.history = ContactHistory{};
  }
  const bool wall = j < 0;
  const std::size_t b = wall ? i : std::size_t(j);
  const Vec3 point = (r.point_a + r.point_b) * 0.5;
  const Vec3 arm_a = point - pos_[i], arm_b = point - pos_[b];
  const Vec3 va = vel_[i] + cross(omega_half_[i], arm_a);
  ContactKinematics k;
  k.overlap = r.depth;
  k.normal = r.normal;
  k.effective_radius = radius;
  k.effective_mass = mass;
  k.velocity = wall ? -va : (vel_[b] + cross(omega_half_[b], arm_b)) - va;
  k.displacement = k.velocity * dt_advance;
  k.spin = 0.5 * dot(wall ? omega_half_[i] : omega_half_[i] + omega_half_[b], r.normal);
  if (law_.rolling().enabled()) {
    const double inf = std::numeric_limits<double>::infinity();
    const double la = norm(arm_a), lb = wall ? inf : norm(arm_b);
    k.angular_velocity = wall ? -omega_half_[i] : omega_half_[b] - omega_half_[i];
    k.rolling_radius = RollingResistance::radius(la, lb);
    k.rolling_inertia = RollingResistance::inertia(mass_[i], la, wall ? inf : mass_[b], lb);
  }
  ContactForces f;
  law_.evaluate(k, dt_advance, st.history, f);
  o.active = true;
  o.sliding = f.sliding;
  o.force = f.force;
  o.torque_a = cross(arm_a, -f.force) - f.torque;
  if (!wall) o.torque_b = cross(arm_b, f.force) + f.torque;
  o.point = point;
  o.normal = r.normal;
  o.depth = r.depth;
  o.elastic = f.elastic_energy;
  o.damping_work = f.damping_work;
  o.friction_work = f.friction_work;
}

void DemScene::wall_contacts(std::size_t i, double dt_advance) {
  const std::size_t nw = container_.walls.size();
  const double travel = travel_[i];
  for (std::size_t w = 0; w < nw; ++w) {
    double& clear = wall_clear_[i * nw + w];
    if (travel < clear) continue;  // still out of reach: released and quiet, nothing to do
    const Wall& wall = container_.walls[w];
    PairState& st = wall_state_[i * nw + w];
    ContactOutput& o = wall_out_[i * nw + w];
    const double height = dot(origin_[i] - wall.point, wall.normal);
    if (height >= bound_[i]) {
      release(st, o, dt_advance);
      // The origin moves at most 1.05 x the travel bound (as for the pair certificates); the
      // wall cannot be reached before the body has travelled 0.9 x the gap, which stays far
      // above the rounding of the travel sum for gaps above 1e-4 bound. Certified only once
      // release() has nothing left to book (its next calls would return at once).
      const double gap = height - bound_[i];
      if (gap > 1e-4 * bound_[i] && o.friction_work == 0.0) clear = travel + 0.9 * gap;
      continue;
    }
    const ContactResult r =
        sphere_[i] ? sphere_wall_contact(bound_[i], origin_[i], wall.point, wall.normal)
                   : wall_contact(shape_[i], origin_[i], q_shape_[i], wall.point, wall.normal);
    if (!(r.depth > 0.0)) {
      release(st, o, dt_advance);
      continue;
    }
    contact_force(st, o, r, i, -1, effective_radius(r.radius_a, r.radius_b, 1e-6 * bound_[i]),
                  mass_[i], dt_advance);
  }
}

inline bool DemScene::runaway(std::size_t i) const {
  // Not finite, or faster than the runaway speed (check_blow_up() reports it).
  const bool finite = is_finite(pos_[i]) && is_finite(vel_[i]) && is_finite(force_[i]) &&
                      is_finite(ang_mom_[i]) && std::isfinite(q_principal_[i].w);
  return !finite || norm2(vel_[i]) > runaway_speed_ * runaway_speed_;
}

bool DemScene::finish_body(std::size_t i, Vec3 f, Vec3 t, double dt_advance) {
  resultant_[i] = f;
  if (blocked_[i]) t = Vec3{};
  const double lambda = material_.local_damping;
  if (lambda > 0.0) {
    // Cundall: F_k -= lambda |F_k| sign(v_k); work booked by the trapezoid over the drift.
    Vec3 fl, tl;
    for (int c = 0; c < 3; ++c) {
      fl[c] = -lambda * std::fabs(f[c]) * sign(vel_[i][c]);
      tl[c] = -lambda * std::fabs(t[c]) * sign(omega_half_[i][c]);
    }
    local_work_[i] = dt_advance > 0.0
                         ? -0.5 * dt_advance * (dot(local_force_[i] + fl, vel_[i]) +
                                                dot(local_torque_[i] + tl, omega_half_[i]))
                         : 0.0;
    local_force_[i] = fl;
    local_torque_[i] = tl;
    f += fl;
    t += tl;
  } else {
    local_work_[i] = 0.0;
  }
  force_[i] = f;
  torque_[i] = t;
  return runaway(i);  // the blow-up check, while the body is in cache
}

namespace {

template <class Output, class Tally>
void tally(const Output& o, Tally& t) {
  t.damping += o.damping_work;
  t.friction += o.friction_work;
  t.not_converged += o.not_converged;
  if (o.iterations >= 0) {
    ++t.queries;
    t.iterations += o.iterations;
    t.cold += o.cold;
  }
  if (!o.active) return;
  t.elastic += o.elastic;
  ++t.active;
}

}  // namespace

void DemScene::pair_chunk(std::size_t c, double dt_advance, Tally& t) {
  const std::size_t end = std::min(pairs_.size(), (c + 1) * kPassChunk);
  for (std::size_t p = c * kPassChunk; p < end; ++p) {
    pair_contact(p, dt_advance);
    tally(pair_out_[p], t);  // while the output is in cache
  }
}

long DemScene::body_chunk(std::size_t c, double dt_advance, Tally& t) {
  // A body's force in a fixed order: gravity, its pairs in pair order, its walls in wall order.
  const std::size_t end = std::min(size(), (c + 1) * kPassChunk), nw = container_.walls.size();
  long bad = long(size());
  for (std::size_t i = c * kPassChunk; i < end; ++i) {
    if (nw > 0) wall_contacts(i, dt_advance);
    Vec3 f = options_.gravity * mass_[i], tq;
    for (std::uint32_t e = body_start_[i]; e < body_start_[i + 1]; ++e) {
      const std::uint32_t entry = body_entries_[e];
      const ContactOutput& o = pair_out_[entry >> 1];
      if (!o.active) continue;
      if (entry & 1u) {
        f += o.force;
        tq += o.torque_b;
      } else {
        f -= o.force;
        tq += o.torque_a;
      }
    }
    for (std::size_t w = 0; w < nw; ++w) {
      // A wall certified out of reach has a quiet output: it would add +0 and no counts.
      if (travel_[i] < wall_clear_[i * nw + w]) continue;
      const ContactOutput& o = wall_out_[i * nw + w];
      tally(o, t);
      if (!o.active) continue;
      f -= o.force;
      tq += o.torque_a;
    }
    if (finish_body(i, f, tq, dt_advance) && bad == long(size())) bad = long(i);
    t.local += local_work_[i];
  }
  return bad;
}

void DemScene::compute_forces(double dt_advance) {
  // One pass, whatever the thread count: the pairs in chunks (narrow phase, law, tallies),
  // then the bodies in chunks (walls, forces gathered, damping). Each chunk's tallies are one
  // sequential sum, the chunks' sums are added in chunk order: the same bits on any number of
  // threads, and on one thread the loops a serial pass would run.
  const std::size_t pair_chunks = (pairs_.size() + kPassChunk - 1) / kPassChunk;
  const std::size_t body_chunks = (size() + kPassChunk - 1) / kPassChunk;
  chunk_tally_.assign(pair_chunks + body_chunks, Tally{});  // capacity kept: no allocation
  Tally* part = chunk_tally_.data();
  const long npc = long(pair_chunks), nbc = long(body_chunks);
  POLYELL_PARALLEL_FOR_CHUNKS(threads_)
  for (long c = 0; c < npc; ++c) pair_chunk(std::size_t(c), dt_advance, part[c]);
  long bad = long(size());
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_) if (threads_ > 1) reduction(min : bad)
#endif
  for (long c = 0; c < nbc; ++c) bad = std::min(bad, body_chunk(std::size_t(c), dt_advance, part[npc + c]));
  runaway_ = bad;
  Tally sum;
  for (const Tally& t : chunk_tally_) sum += t;
  elastic_ = sum.elastic;
  active_contacts_ = std::size_t(sum.active);
  if (dt_advance > 0.0) {
    dissipated_.dissipated_damping += sum.damping;
    dissipated_.dissipated_friction += sum.friction;
    dissipated_.dissipated_local += sum.local;
    stats_.not_converged += sum.not_converged;
    stats_.narrow_queries += sum.queries;
    stats_.newton_iterations += sum.iterations;
    stats_.cold_queries += sum.cold;
  }
}

double DemScene::mean_contact_force() const {
  // Only the rest check asks for it (every check_every steps), so it is summed here rather than
  // in every contact pass; fixed chunks, pairs then walls: independent of the thread count.
  const auto add = [](const ContactOutput& o, double& t) {
    if (o.active) t += norm(o.force);
  };
  double sum = chunked_sum<double>(pair_out_.size(), threads_,
                                   [&](std::size_t p, double& t) { add(pair_out_[p], t); });
  sum += chunked_sum<double>(wall_out_.size(), threads_,
                             [&](std::size_t k, double& t) { add(wall_out_[k], t); });
  return active_contacts_ > 0 ? sum / double(active_contacts_) : 0.0;
}

}  // namespace polyell
