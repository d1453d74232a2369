// SPDX-License-Identifier: MIT
// The Fire finish of the Monte Carlo relaxation (mc_options.hpp): a fixed-volume minimisation
// of the overlap energy inside a jamming protocol.
//
// Energy and metric. With the pair weight w_ij = m_j / (m_i + m_j), the Sum move of i,
// t_i = sum_j t_ij (mc_moves.hpp), is M^-1 times the force of the harmonic overlap energy
// U = sum_pairs mu_ij s_ij delta_ij^2 / 2 (mu: reduced mass, s: the rotation share) and the
// rotation move r_i = m_i I_i^-1 (d_i x t_ij) summed is I^-1 times its torque: the moves are
// the mass-preconditioned gradient. FIRE (Bitzek et al., PRL 97 (2006) 170201; the FIRE 2.0
// form of Guenole et al., Comput. Mater. Sci. 175 (2020) 109584: mixing after the kick,
// half-step back on an uphill step, no dt decrease during the first N_delay steps) integrates
// unit-time dynamics in that metric: v += t dt, w += r dt, x += v dt, q <- exp(w dt) q, with
// the power P = sum_i m_i (t_i . v_i + r_i . (I_i/m_i) w_i) and norms |a| = (sum_i m_i
// (a_t . a_t + a_r . (I_i/m_i) a_r))^(1/2). One unit of time from rest moves a lone
// overlapping pair apart by its overlap. dt_max = 1 by measurement (1000 spheres and carrots,
// bench/results/2026-12-21-fire.md): 0.5 takes ~1.5x the steps, 1.5-2 turns unstable (FIRE
// resets every few steps, 3-4x the steps).
//
// Jamming control (O'Hern, Silbert, Liu & Nagel, PRE 68 (2003) 011306: grow or shrink at
// each energy minimum, by bisection, until the minimum's overlaps are small but non-zero).
// A minimum: the rms net move |t|_rms = |a| / (sum m)^(1/2), the sum over the particles that
// touch, below force_tolerance x eps x mean R (the net move of a particle small against its
// overlaps). There
//   eps > tolerance             over-compressed: the box expands by e = (eps - tolerance / 2)
//                               / c, where c = d eps / d strain, 1 at first (an affine strain
//                               lowers each overlap by its share of the pair's size), then
//                               the secant of the last expansion's two minima, in [1/4, 1]
//                               (the minimisation relaxes part of the strain non-affinely);
//                               at most half the last compression;
//   otherwise                   jammed: converged (a minimum with overlaps, so a rigid
//                               network just above jamming).
// At any step, eps < tolerance / 10 (the overlaps vanish: the minimum is at zero energy,
// below jamming): the box shrinks by h = tolerance / 2 at first, twice the last compression
// (at most 1/4) after a compression, half the last expansion after an expansion; a periodic
// box by at most half its room above the largest particle diameter (a box loose down to that
// limit cannot jam: std::invalid_argument).
// After a rescaling FIRE starts again from rest.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "base/parallel.hpp"
#include "mc/mc_packing.hpp"

namespace polyell {

namespace {

// FIRE 2.0's parameters (Guenole et al. 2020, table 1), time in units of the Sum move.
constexpr double kDtStart = 0.1, kDtMax = 1.0, kDtMin = 0.002;
constexpr int kDelay = 5;
constexpr double kGrow = 1.1, kShrink = 0.5, kAlphaStart = 0.1, kAlphaShrink = 0.99;
// Overlaps below this x tolerance (mean relative) have vanished: the packing is unjammed.
constexpr double kVanished = 0.1;
// The largest compression of one rescaling (relative): the doubling steps stop there.
constexpr double kMaxCompression = 0.25;

}  // namespace

void MonteCarloPacking::fire_reset() {
  std::fill(vel_.begin(), vel_.end(), Vec3{});
  std::fill(spin_.begin(), spin_.end(), Vec3{});
  fire_dt_ = kDtStart;
  fire_alpha_ = kAlphaStart;
  fire_downhill_ = 0;
}

bool MonteCarloPacking::fire_step(double eps) {
  const double tol = opt_.tolerance;
  const auto rescale = [&](double relative) {
    grow(1.0 + relative);
    last_scale_ = relative;
    ++jam_cycles_;
    fire_reset();
    return false;
  };
  if (eps < kVanished * tol) {
    double h = 0.5 * tol;
    if (last_scale_ < 0.0) h = std::min(-2.0 * last_scale_, kMaxCompression);
    if (last_scale_ > 0.0) h = 0.5 * last_scale_;
    // A periodic box must stay wider than every particle (no particle meets its own image):
    // a compression takes at most half the room left, and a packing still loose within the
    // tolerance of that limit cannot jam (one particle, say).
    if (opt_.boundary == McBoundary::Periodic) {
      const double smallest = std::min({box_size_.x, box_size_.y, box_size_.z});
      const double room = 1.0 - max_extent_ / smallest;
      if (!(room > tol)) {
        std::ostringstream msg;
        msg << "cannot jam " << size() << " particles: the periodic box's smallest side "
            << smallest << " m is down to the largest particle diameter " << max_extent_
            << " m and the packing is still loose (use more particles)";
        throw std::invalid_argument(msg.str());
      }
      h = std::min(h, 0.5 * room);
    }
    return rescale(-h);
  }

  // The net moves, then the sums of the power and norms in storage order (a fixed order:
  // the result does not depend on the thread count).
  build_hit_adjacency();
  const std::size_t n = size();
  const long nl = static_cast<long>(n);
#pragma omp parallel for schedule(static) num_threads(thread_count()) if (worth_parallel(nl))
  for (long i = 0; i < nl; ++i) {
    Mat3 nn;
    int count;
    net_move(static_cast<std::size_t>(i), false, net_t_[i], net_r_[i], nn, count);
  }
  const bool turn = opt_.rotation;
  // The minimum test's rms is over the particles that touch (an overlap or a wall): where a
  // few overlaps are left in a dilute packing, an rms over all particles would be diluted
  // by the free ones and find a false minimum (300 carrots at phi 0.5 "jammed" with 2-7
  // overlapping pairs).
  double power = 0.0, ff = 0.0, vv = 0.0, mass = 0.0;
  const bool walls = opt_.boundary == McBoundary::Walls;
  for (std::size_t i = 0; i < n; ++i) {
    const double m = mass_[i];
    const Vec3& t = net_t_[i];
    const Vec3& v = vel_[i];
    double p = dot(t, v), f = dot(t, t), w = dot(v, v);
    if (turn && !sphere_[i]) {
      const Vec3 hr = rot_[i].transpose_times(net_r_[i]), hw = rot_[i].transpose_times(spin_[i]);
      const Vec3 ghw = gyration_local_[i] * hw;
      p += dot(hr, ghw);
      f += dot(hr, gyration_local_[i] * hr);
      w += dot(hw, ghw);
    }
    power += m * p;
    ff += m * f;
    vv += m * w;
    if (adj_start_[i + 1] > adj_start_[i] || (walls && walls_[i].count > 0)) mass += m;
  }
  if (mass > 0.0 && std::sqrt(ff / mass) < opt_.force_tolerance * eps * mean_radius_) {
    if (eps <= tol) return true;
    double e = eps - 0.5 * tol;
    if (last_scale_ > 0.0 && last_minimum_ > eps)
      e /= std::clamp((last_minimum_ - eps) / last_scale_, 0.25, 1.0);
    if (last_scale_ < 0.0) e = std::min(e, -0.5 * last_scale_);
    last_minimum_ = eps;
    return rescale(e);
  }

  // FIRE 2.0: adapt dt and the mixing, step back half a step after an uphill one.
  double back = 0.0;  // share of the old velocity to step back by
  if (power > 0.0) {
    if (++fire_downhill_ > kDelay) {
      fire_dt_ = std::min(fire_dt_ * kGrow, kDtMax);
      fire_alpha_ *= kAlphaShrink;
    }
  } else {
    fire_downhill_ = 0;
    fire_dt_ = std::max(fire_dt_ * kShrink, kDtMin);
    fire_alpha_ = kAlphaStart;
    back = -0.5 * fire_dt_;
    vv = 0.0;
    power = 0.0;
  }
  const double dt = fire_dt_, alpha = fire_alpha_;
  // |v + t dt| from the sums, for the mixing v <- (1 - alpha) v + alpha |v| t / |t|.
  const double vnew = std::sqrt(std::max(0.0, vv + 2.0 * dt * power + dt * dt * ff));
  const double steer = ff > 0.0 ? alpha * vnew / std::sqrt(ff) : 0.0;
  const bool stop = back != 0.0;
#pragma omp parallel for schedule(static) num_threads(thread_count()) if (worth_parallel(nl))
  for (long i = 0; i < nl; ++i) {
    const Vec3& t = net_t_[i];
    Vec3 v = stop ? Vec3{} : vel_[i];
    const Vec3 dx_back = vel_[i] * back;
    v = (v + t * dt) * (1.0 - alpha) + t * steer;
    vel_[i] = v;
    centroid_[i] += dx_back + v * dt;
    if (!turn || sphere_[i]) continue;
    const Vec3& r = net_r_[i];
    Vec3 w = stop ? Vec3{} : spin_[i];
    const Vec3 da_back = spin_[i] * back;
    w = (w + r * dt) * (1.0 - alpha) + r * steer;
    spin_[i] = w;
    Vec3 angle = da_back + w * dt;
    const double a = norm(angle);
    if (a > opt_.max_rotation) angle *= opt_.max_rotation / a;
    if (a > 0.0) quat_[i] = (Quat::from_rotation_vector(angle) * quat_[i]).normalized();
  }
  return false;
}

}  // namespace polyell
