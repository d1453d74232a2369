// SPDX-License-Identifier: MIT
// Monte Carlo overlap relaxation of a poly-ellipsoid assembly. Reference: He, Ekere & Cai,
// "Computer simulation of random packing of unequal particles", Phys. Rev. E 60 (1999)
// 7098-7104, extended to (poly-)ellipsoids with rotations (the study, sec. "Extended Monte
// Carlo Model"). One step:
//   1. find overlapping pairs: candidates from BroadPhase on world AABBs inflated by a skin,
//      then a first pass over all candidates with the current AABBs (the bounding spheres
//      when every particle is a sphere), and for the near pairs it keeps, the bounding
//      spheres, a separating-plane certificate (the cached normal, or the centre line before
//      the first query) and the warm-started kernel (one ContactCache per pair, kept while it
//      is a candidate). The candidates are rebuilt only when two particles could have closed
//      the skin: with the reference poses of the last rebuild carried through the growth
//      (affine, so it only widens the gaps between boxes), no surface point of i has moved
//      further than
//          delta_i = |c_i - c_i^ref| + 2 sin(theta_i / 2) reach_i
//      (theta_i: angle of q_i q_i^ref*, reach_i: centroid-to-surface bound; no rotation term
//      for a sphere, which occupies the same ball however it turns), and the list is
//      rebuilt when the two largest delta_i add up to 2 skin. The skin adapts at each rebuild
//      between options().skin and max_skin (x mean radius): x1.2 after a list that lasted at
//      most two steps, /1.2 after one that lasted four or more;
//   2. eps = mean over overlapping pairs (and wall contacts) of the relative overlap
//            depth_ij / (R_i + R_j)    (R: volume-equivalent radius; a wall counts as a mirror
//            image, depth / (2 R_i)); eps = 0 without overlaps. eps is recorded every step;
//      the step stops here (converged) when eps < tolerance;
//   3. every overlapping particle moves by T_i = omega * combine_j t_ij and rotates by
//      omega * combine_j dtheta_ij (mc_moves.hpp), the angle capped at max_rotation;
//   4. the domain grows by the schedule's factor (growth.hpp); periodic positions are wrapped
//      into the box at each neighbour-list rebuild (which renews the image shifts) and at the
//      end.
// From the first step with eps < finish_overlap on, steps 3-4 are the finish's
// (mc_options.hpp): the least-squares combine with the growth, or the FIRE minimisation with
// its jamming control in place of the growth and of the convergence test of step 2
// (mc_fire.cpp).
// Particles are placed with uniform centroids and orientations (rng.hpp) in the cube of
// side L0 = [(1/phi0) sum v_i]^(1/3). Final packing fraction phi = sum v_i / box volume.
// Jacobi steps evaluate the near pairs in parallel into per-pair slots and sum them per
// particle in a fixed order: the result is bitwise independent of the thread count. Buffers
// are kept between steps, so a step allocates nothing once they have reached their
// high-water mark.
// Storage order: once the start poses exist, the particles are stored in the Morton (Z-curve)
// order of their start centroids over the box (10 bits per axis, ties by user index), for
// memory locality of the pair loops. The public API maps back: every accessor, contact and
// message uses the caller's particle ids and order. Sums over particles that the physics
// depends on (total volume, skin) are taken in the user order.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "contact/broad_phase.hpp"
#include "contact/contact.hpp"
#include "mc/growth.hpp"
#include "mc/mc_moves.hpp"
#include "mc/mc_options.hpp"

namespace polyell {

/// One particle-particle contact of the current configuration.
struct McContact {
  std::uint32_t i = 0, j = 0;  // i < j
  Vec3 point;                  // world, midpoint of the two contact points
  Vec3 normal;                 // world, unit, i -> j
  double depth = 0.0;          // m; > 0 overlap, < 0 gap
};

class MonteCarloPacking {
 public:
  /// Random placement (seeded) in the cube of side L0 with lower corner at the origin.
  MonteCarloPacking(const std::vector<std::array<double, 6>>& semi_axes, std::uint64_t seed,
                    const McOptions& options = {});
  /// Given start: centroids (world), orientations, and the box [box_lo, box_lo + box_size).
  MonteCarloPacking(const std::vector<std::array<double, 6>>& semi_axes,
                    const std::vector<Vec3>& centroids, const std::vector<Quat>& orientations,
                    const Vec3& box_lo, const Vec3& box_size, const McOptions& options = {});

  /// Up to k steps; stops early when converged. Returns the number of steps taken.
  long step(long k = 1);
  /// Steps until converged or max_steps; callback (if set) after each step, false stops.
  bool run(long max_steps, const std::function<bool()>& callback = {});

  std::size_t size() const { return shapes_.size(); }
  /// Per-particle accessors return copies in the caller's order (see "Storage order").
  std::vector<PolyEllipsoid> shapes() const;
  /// Centroids as stored: between neighbour-list rebuilds periodic ones may lie up to the
  /// skin outside the box. positions() wraps them into [box_lo, box_lo + box_size).
  std::vector<Vec3> centroids() const;
  std::vector<Vec3> positions() const;
  std::vector<Quat> orientations() const;
  /// Storage position of each user id and user id of each storage position.
  const std::vector<std::uint32_t>& storage_of() const { return internal_of_; }
  const std::vector<std::uint32_t>& user_of() const { return user_of_; }
  const Vec3& box_lo() const { return box_lo_; }
  const Vec3& box_size() const { return box_size_; }
  const McOptions& options() const { return opt_; }
  const std::vector<double>& overlap_history() const { return eps_history_; }
  const std::vector<double>& packing_fraction_history() const { return phi_history_; }
  /// Mean relative overlap of the last evaluated configuration (step 2 above); NaN before
  /// the first step.
  double mean_relative_overlap() const;
  /// Overlapping pairs (incl. wall contacts) of the last evaluated configuration.
  std::size_t overlap_count() const { return overlap_count_; }
  double packing_fraction() const;
  long steps() const { return static_cast<long>(eps_history_.size()); }
  bool converged() const { return converged_; }
  double total_volume() const { return total_volume_; }
  /// Neighbour-list (candidate pair) rebuilds so far.
  long rebuilds() const { return rebuilds_; }
  /// Whether the finish (options().finish) has begun.
  bool finishing() const { return finishing_; }
  /// Fire finish: the box's rescalings at minima so far (expansions and compressions).
  long jamming_cycles() const { return jam_cycles_; }

  /// The relaxation's state as a binary snapshot (mc_state.cpp): an engine built from the same
  /// semi-axes and options that is given it by load_state() continues bitwise as this one
  /// would (same thread count).
  std::string save_state() const;
  /// Restore save_state()'s snapshot. Throws std::invalid_argument naming the mismatch (a
  /// semi-axis, an option) or the damage (truncated or corrupted bytes); the engine is
  /// unchanged then.
  void load_state(const std::string& snapshot);

  /// Pairs closer than gap_tolerance (m, >= 0): depth > -gap_tolerance; i < j in user ids,
  /// sorted by (i, j).
  std::vector<McContact> contacts(double gap_tolerance);
  /// 2 * (number of contacts) / n.
  double coordination_number(double gap_tolerance);

 private:
  struct Pair {
    std::uint32_t i, j;
    std::int8_t shift[3];
    ContactCache cache;
  };
  struct PairKey {  // the pair loop's copy of a Pair's bodies (its image code: images_)
    std::uint32_t i, j;
  };
  struct Ball {  // bounding sphere about the shape-frame origin, world
    double x, y, z, r;
  };
  struct PairSlot {  // one near pair's evaluation; its move is in moves_ when overlapping
    double relative;  // depth / (R_i + R_j), 0 if not overlapping
    bool overlapping;
  };
  struct WallSlot {  // sum over the walls touching one particle
    Vec3 t, r;
    Mat3 nn;  // sum of the moves' u u^T, for the least-squares combine
    double relative = 0.0;
    int count = 0;
  };

  void init(const std::vector<std::array<double, 6>>& semi_axes);
  // Storage order: the Morton order of the current centroids, or a given one (user_of[k] =
  // user id stored at k); permutes every per-particle array into it and drops the pairs.
  std::vector<std::uint32_t> morton_order() const;
  void set_order(const std::vector<std::uint32_t>& user_of);
  void check_box() const;
  // Phases of a step: neighbour finding (mc_neighbours.cpp), evaluation and moves (mc_step.cpp).
  void update_poses();
  void find_candidates(double margin, std::vector<CandidatePair>& out);
  void merge_pairs(double margin);
  void adapt_skin();
  bool needs_rebuild() const;
  void set_reference_poses();
  void index_pairs();
  bool separated(const Pair& p, const Vec3& offset) const;
  void find_near_pairs();
  void evaluate_pairs();
  void evaluate_walls();
  double reduce_overlap();
  // adj_start_ / adj_: per particle, the entries (entry << 1) | side of the m pairs, where
  // pair(k) gives {entry, i, j}; the one adjacency builder of both move orders.
  template <class Pairs>
  void build_adjacency(std::size_t m, Pairs pair);
  void move_jacobi();
  void move_sequential();
  // Move i by its combined moves: t, r summed over its count overlaps, nn the sum of their
  // directions' u u^T (read by the least-squares combine only).
  void apply_move(std::size_t i, Vec3 t, Vec3 r, int count, const Mat3& nn);
  // The moves' combine this step: options().combine, or least squares in the least-squares
  // finish.
  McCombine combine() const {
    return finishing_ && opt_.finish == McFinish::LeastSquares ? McCombine::LeastSquares
                                                               : opt_.combine;
  }
  // The overlapping-pair adjacency of this step's evaluation (move_jacobi, fire_step).
  void build_hit_adjacency();
  // i's summed moves over its overlapping pairs and walls (count: how many).
  void net_move(std::size_t i, bool least_squares, Vec3& t, Vec3& r, Mat3& nn, int& count) const;
  // The Fire finish (mc_fire.cpp): one step of the minimisation or, at a minimum, of the
  // jamming control; true when jammed (converged).
  bool fire_step(double eps);
  void fire_reset();
  // Scale the box and the positions with it (affine); factor < 1 forces a rebuild.
  void grow(double factor);
  void wrap();
  Vec3 wrapped(Vec3 c) const;
  Vec3 image_offset(const std::int8_t shift[3]) const;
  McBody body(std::size_t i, const Vec3& offset) const;
  McBody current_body(std::size_t i, const Vec3& offset) const;
  Vec3 current_origin(std::size_t i) const;
  void weights(std::size_t i, std::size_t j, double& wi, double& wj) const;
  int thread_count() const;

  McOptions opt_;
  std::vector<std::uint32_t> user_of_, internal_of_;  // storage -> user id, user id -> storage
  std::vector<PolyEllipsoid> shapes_;
  std::vector<double> mass_, radius_;
  std::vector<double> bound_;          // bounding radius, by particle (the pair loop's copy)
  std::vector<std::uint8_t> sphere_;   // 1 for a sphere
  bool all_spheres_ = false;
  std::vector<Mat3> inv_inertia_local_;  // (m I_shape)^-1 * m = (I/m)^-1, shape frame
  std::vector<Mat3> gyration_local_;     // I/m, shape frame (the Fire finish's metric)
  double mean_radius_ = 0.0;
  std::vector<Vec3> centroid_;
  std::vector<Quat> quat_;
  Vec3 box_lo_, box_size_;
  double total_volume_ = 0.0;
  double max_extent_ = 0.0;  // largest bounding diameter
  double max_reach_ = 0.0;   // largest centroid-to-surface distance bound
  double skin_ = 0.0;        // m, of the current candidate list
  double skin_min_ = 0.0, skin_max_ = 0.0;  // m: options().skin, max_skin x mean radius
  long last_rebuild_ = 0;    // step of the last rebuild
  std::vector<double> reach_;
  std::vector<Vec3> ref_centroid_;  // centroids at the last rebuild, grown with the box
  std::vector<Quat> ref_quat_;      // orientations at the last rebuild
  bool rebuild_ = true;
  long rebuilds_ = 0;
  GrowthController growth_;

  // State of the last evaluation and the buffers each step reuses.
  std::vector<Vec3> origin_;
  std::vector<Mat3> rot_, mobility_;  // shape -> world; m I_world^-1
  std::vector<Aabb> aabb_;
  std::vector<CandidatePair> candidates_;
  std::vector<Pair> pairs_, next_pairs_;
  // pairs_ as the near-pair pass reads them (index_pairs() after every change of
  // pairs_): bodies, and the image shift as code 9 (sx + 1) + 3 (sy + 1) + (sz + 1).
  std::vector<PairKey> keys_;
  std::vector<std::uint8_t> images_;
  std::vector<Ball> ball_;
  Vec3 image_table_[27];  // image_offset() by code, for the current box
  // The near pairs (balls overlap if every particle is a sphere, else boxes), in pair order:
  // near_[0, near_count_).
  std::vector<std::uint32_t> near_;
  std::size_t near_count_ = 0;
  std::vector<std::size_t> near_chunk_;  // per thread: count found in its chunk
  std::vector<PairSlot> slots_;      // per near pair
  std::vector<std::uint32_t> hits_;  // overlapping near pairs (positions in near_), in pair order
  std::vector<McPairMove> moves_;    // per near pair, valid where its slot is overlapping
  std::vector<WallSlot> walls_;
  std::vector<std::uint32_t> adj_start_, adj_, cursor_;  // CSR: per particle, (pair << 1) | side
  BroadPhase broad_phase_;
  std::vector<double> eps_history_, phi_history_;
  std::size_t overlap_count_ = 0;
  bool converged_ = false;
  bool finishing_ = false;  // the finish has begun (step(): at the first eps below finish_overlap)
  // The Fire finish's state: velocities (m and rad per unit of FIRE time), its time step,
  // mixing and count of steps downhill, the last rescaling (relative, signed) and how many.
  std::vector<Vec3> vel_, spin_;
  std::vector<Vec3> net_t_, net_r_;  // this step's net moves, per particle
  double fire_dt_ = 0.0, fire_alpha_ = 0.0;
  long fire_downhill_ = 0;
  double last_scale_ = 0.0;
  double last_minimum_ = 0.0;  // eps at the last minimum that rescaled the box
  long jam_cycles_ = 0;
};

}  // namespace polyell
