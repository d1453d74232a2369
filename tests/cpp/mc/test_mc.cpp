// SPDX-License-Identifier: MIT
// Monte Carlo overlap relaxation (He, Ekere & Cai 1999, extended): analytic pair limits,
// random-close-packing range, rotation benefit, determinism, extremes, boundaries.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "base/random.hpp"
#include "base/snapshot.hpp"
#include "common/refusal.hpp"
#include "contact/contact.hpp"
#include "mc/mc_packing.hpp"
#include "metrics/coordination.hpp"

namespace polyell {
namespace {

using Axes = std::array<double, 6>;

Axes sphere_axes(double r) { return {r, r, r, r, r, r}; }
Axes scaled(const Axes& ratios, double r) {
  Axes a;
  for (int k = 0; k < 6; ++k) a[k] = ratios[k] * r;
  return a;
}

McOptions no_growth() {
  McOptions o;
  o.growth.kind = GrowthKind::None;
  o.growth.rate = 0.0;
  return o;
}

double pair_depth(const MonteCarloPacking& mc, std::size_t i, std::size_t j) {
  const auto& s = mc.shapes();
  const Quat qi = mc.orientations()[i], qj = mc.orientations()[j];
  const Vec3 oi = mc.centroids()[i] - qi.rotate(s[i].centroid());
  const Vec3 oj = mc.centroids()[j] - qj.rotate(s[j].centroid());
  return contact(s[i], oi, qi, s[j], oj, qj).depth;
}

// Two bodies in a large periodic box, centroids given, identity orientations.
MonteCarloPacking two_bodies(const Axes& a, const Axes& b, const Vec3& ca, const Vec3& cb,
                             const McOptions& o, const Quat& qb = {}) {
  return MonteCarloPacking({a, b}, {ca, cb}, {Quat{}, qb}, {0, 0, 0}, {40, 40, 40}, o);
}

TEST(McOptions, BadParametersNameTheValue) {
  const std::vector<Axes> one = {sphere_axes(1.0)};
  for (double phi0 : {0.0, 1.0, -0.5, 1.5}) {
    McOptions o;
    o.phi0 = phi0;
    EXPECT_NE(test::refusal([&] { MonteCarloPacking(one, 0, o); }).find("phi0"), std::string::npos);
  }
  McOptions o;
  o.tolerance = 0.0;
  EXPECT_NE(test::refusal([&] { MonteCarloPacking(one, 0, o); }).find("tolerance"), std::string::npos);
  for (double t : {0.0, -1e-6, 0.1}) {
    McOptions k;
    k.contact.tolerance = t;
    EXPECT_NE(test::refusal([&] { MonteCarloPacking(one, 0, k); }).find("kernel_tolerance"),
              std::string::npos);
  }
  McOptions narrow;
  narrow.max_skin = 0.5 * narrow.skin;
  EXPECT_NE(test::refusal([&] { MonteCarloPacking(one, 0, narrow); }).find("max_skin"),
            std::string::npos);
  EXPECT_NE(test::refusal([&] { MonteCarloPacking({}, 0, McOptions{}); }).find("empty"),
            std::string::npos);
  EXPECT_NE(test::refusal([] { parse_weight("heavy"); }).find("'heavy'"), std::string::npos);
  EXPECT_NE(test::refusal([] { parse_boundary("box"); }).find("'box'"), std::string::npos);
  EXPECT_NE(test::refusal([] { parse_combine("max"); }).find("'max'"), std::string::npos);
  EXPECT_NE(test::refusal([] { parse_update("async"); }).find("'async'"), std::string::npos);
  EXPECT_NE(test::refusal([] { parse_growth("exp"); }).find("'exp'"), std::string::npos);
  EXPECT_NE(test::refusal([&] { MonteCarloPacking({Axes{1, 1, 1, -1, 1, 1}}, 0, McOptions{}); }),
            "(accepted)");
  for (double f : {-1e-3, 1.0, std::nan("")}) {
    McOptions k;
    k.finish_overlap = f;
    EXPECT_NE(test::refusal([&] { MonteCarloPacking(one, 0, k); }).find("finish_overlap"),
              std::string::npos);
  }
  for (double f : {0.0, 1.0, -0.1, std::nan("")}) {
    McOptions k;
    k.force_tolerance = f;
    EXPECT_NE(test::refusal([&] { MonteCarloPacking(one, 0, k); }).find("force_tolerance"),
              std::string::npos);
  }
  EXPECT_NE(test::refusal([] { parse_finish("cg"); }).find("'cg'"), std::string::npos);
  EXPECT_NE(test::refusal([] { mc_preset("slowest"); }).find("'slowest'"), std::string::npos);
}

TEST(McOptions, PresetsAreTheDefaultsAndTheFastSchedule) {
  const McOptions jammed = mc_preset("jammed"), fast = mc_preset("fast"),
                  settled = mc_preset("least-squares"), d;
  EXPECT_EQ(jammed.growth.rate, d.growth.rate);
  EXPECT_EQ(jammed.finish_overlap, d.finish_overlap);
  EXPECT_EQ(jammed.finish, McFinish::Fire);
  EXPECT_EQ(settled.finish, McFinish::LeastSquares);
  EXPECT_EQ(settled.finish_overlap, 1e-3);
  EXPECT_EQ(settled.growth.rate, d.growth.rate);
  EXPECT_EQ(fast.growth.rate, 0.3);
  EXPECT_EQ(fast.finish_overlap, 0.0);
  EXPECT_EQ(fast.combine, McCombine::Sum);
  EXPECT_EQ(fast.tolerance, d.tolerance);
}

TEST(McGrowth, SchedulesGiveTheirFactors) {
  GrowthController fixed({GrowthKind::Fixed, 0.01, 10, 0.2});
  EXPECT_DOUBLE_EQ(fixed.factor(0, 0.5), 1.01);
  GrowthController prop({GrowthKind::Proportional, 0.5, 10, 0.2});
  EXPECT_DOUBLE_EQ(prop.factor(0, 0.1), 1.05);
  GrowthController none({GrowthKind::None, 0.0, 10, 0.2});
  EXPECT_DOUBLE_EQ(none.factor(3, 0.5), 1.0);
  // Adaptive: grows only at window boundaries where eps fell by less than `progress`.
  GrowthController adaptive({GrowthKind::Adaptive, 0.5, 2, 0.2});
  EXPECT_DOUBLE_EQ(adaptive.factor(0, 0.10), 1.0);   // reference
  EXPECT_DOUBLE_EQ(adaptive.factor(1, 0.09), 1.0);   // inside the window
  EXPECT_DOUBLE_EQ(adaptive.factor(2, 0.09), 1.045); // 10% < 20% progress: stalled
  EXPECT_DOUBLE_EQ(adaptive.factor(4, 0.01), 1.0);   // fast progress: no growth
}

TEST(McRng, UniformAndRotationsAreWellFormed) {
  Xoshiro256 a(42), b(42);
  double mean = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double u = a.uniform();
    ASSERT_EQ(u, b.uniform());
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    mean += u / 20000;
  }
  EXPECT_NEAR(mean, 0.5, 0.01);
  Vec3 axis_mean;
  for (int k = 0; k < 20000; ++k) {
    const Quat q = a.rotation();
    ASSERT_NEAR(q.norm(), 1.0, 1e-12);
    axis_mean += q.rotate({0, 0, 1}) / 20000.0;  // uniform rotations: isotropic axes
  }
  EXPECT_LT(norm(axis_mean), 0.03);
}

TEST(McPair, TwoSpheresSeparateInOneStepWithPairWeight) {
  for (double rb : {1.0, 2.0}) {
    McOptions o = no_growth();
    o.finish = McFinish::LeastSquares;  // converged below the tolerance (Fire would jam them)
    const Vec3 ca{10, 10, 10}, cb{10 + 0.6 * (1.0 + rb), 10.3, 9.8};
    MonteCarloPacking mc = two_bodies(sphere_axes(1.0), sphere_axes(rb), ca, cb, o);
    ASSERT_GT(pair_depth(mc, 0, 1), 0.3);
    EXPECT_EQ(mc.step(1), 1);
    EXPECT_NEAR(pair_depth(mc, 0, 1), 0.0, 1e-12);
    // Pair weight: displacements inversely proportional to mass.
    const double di = norm(mc.centroids()[0] - ca), dj = norm(mc.centroids()[1] - cb);
    EXPECT_NEAR(di / dj, rb * rb * rb, 1e-9);
    EXPECT_EQ(mc.step(1), 1);
    EXPECT_TRUE(mc.converged());
    EXPECT_LT(mc.mean_relative_overlap(), 1e-12);  // touching, up to rounding
  }
}

TEST(McPair, LeastSquaresMovesOnePairByItsShareOverOnePlusLambda) {
  // One overlap: N = u u^T, so (N + lambda I)^-1 t = t / (1 + lambda) along t: each sphere
  // moves its half of the depth shrunk by 1 + lambda (lambda = 0.05), the pair keeps
  // depth * lambda / (1 + lambda), and only along the centre line.
  McOptions o = no_growth();
  o.combine = McCombine::LeastSquares;
  const Vec3 ca{10, 10, 10}, cb{11.2, 10.3, 9.8};
  MonteCarloPacking mc = two_bodies(sphere_axes(1.0), sphere_axes(1.0), ca, cb, o);
  const double before = pair_depth(mc, 0, 1);
  ASSERT_GT(before, 0.5);
  mc.step(1);
  EXPECT_NEAR(pair_depth(mc, 0, 1), before * 0.05 / 1.05, 1e-12);
  const Vec3 line = (cb - ca) / norm(cb - ca);
  EXPECT_NEAR(norm(cross(mc.centroids()[0] - ca, line)), 0.0, 1e-12);
  EXPECT_NEAR(dot(mc.centroids()[0] - ca, line), -0.5 * before / 1.05, 1e-12);
}

TEST(McPair, AsWrittenWeightMovesTheHeavierMore) {
  McOptions o = no_growth();
  o.weight = McWeight::AsWritten;
  const Vec3 ca{10, 10, 10}, cb{12, 10, 10};
  MonteCarloPacking mc = two_bodies(sphere_axes(1.0), sphere_axes(2.0), ca, cb, o);
  mc.step(1);
  const double di = norm(mc.centroids()[0] - ca), dj = norm(mc.centroids()[1] - cb);
  EXPECT_NEAR(dj / di, 8.0, 1e-9);
  EXPECT_NEAR(pair_depth(mc, 0, 1), 0.0, 1e-12);  // w_ij + w_ji = 1 here too
}

TEST(McPair, EllipsoidPairTranslationClosesTheOverlapExactly) {
  const Axes prolate{1.0, 1.0, 0.4, 0.4, 0.4, 0.4};
  const Quat tilt = Quat::from_rotation_vector({0.3, 0.5, 0.7});
  McOptions o = no_growth();
  o.rotation = false;
  MonteCarloPacking translate = two_bodies(prolate, prolate, {10, 10, 10}, {11.2, 10.5, 10}, o, tilt);
  const double before = pair_depth(translate, 0, 1);
  ASSERT_GT(before, 0.05);
  translate.step(1);
  EXPECT_NEAR(pair_depth(translate, 0, 1), 0.0, 1e-9);
  // With rotation the first-order move closes it; the remainder is second order.
  o.rotation = true;
  MonteCarloPacking rotate = two_bodies(prolate, prolate, {10, 10, 10}, {11.2, 10.5, 10}, o, tilt);
  rotate.step(1);
  EXPECT_LT(std::fabs(pair_depth(rotate, 0, 1)), 0.1 * before);
  EXPECT_NE(rotate.orientations()[1].w, tilt.w);
}

TEST(McPair, WallPushesABodyBackInside) {
  McOptions o = no_growth();
  o.boundary = McBoundary::Walls;
  o.finish = McFinish::LeastSquares;
  MonteCarloPacking mc({sphere_axes(1.0)}, {Vec3{0.5, 5, 5}}, {Quat{}}, {0, 0, 0}, {10, 10, 10}, o);
  mc.step(1);
  EXPECT_NEAR(mc.centroids()[0].x, 1.0, 1e-12);
  mc.step(1);
  EXPECT_TRUE(mc.converged());
  // The Fire default jams it instead: the walls close in until the sphere touches all six
  // (a cube of side 2 R, phi = pi / 6), a minimum with overlaps below the tolerance.
  o.finish = McFinish::Fire;
  MonteCarloPacking jam({sphere_axes(1.0)}, {Vec3{0.5, 5, 5}}, {Quat{}}, {0, 0, 0}, {10, 10, 10}, o);
  ASSERT_TRUE(jam.run(5000));
  EXPECT_NEAR(jam.packing_fraction(), std::acos(-1.0) / 6.0, 1e-3);
  EXPECT_EQ(jam.overlap_count(), 6u);
  // One particle in a periodic box cannot jam (it never meets its own image): refused by
  // name once the box is down to its diameter.
  McOptions periodic = no_growth();
  periodic.phi0 = 0.3;
  MonteCarloPacking lone({sphere_axes(1.0)}, 0, periodic);
  EXPECT_NE(test::refusal([&] { lone.run(5000); }).find("cannot jam 1 particles"), std::string::npos);
}

TEST(McPacking, DenseMonodisperseSpheresRelaxIntoRandomClosePacking) {
  const std::vector<Axes> axes(400, sphere_axes(1.0));
  MonteCarloPacking mc(axes, 3);
  EXPECT_DOUBLE_EQ(mc.packing_fraction(), 0.86);
  EXPECT_TRUE(mc.run(3000));
  EXPECT_LT(mc.mean_relative_overlap(), 1e-4);
  EXPECT_GT(mc.packing_fraction(), 0.60);
  EXPECT_LT(mc.packing_fraction(), 0.66);
  EXPECT_EQ(mc.overlap_history().size(), static_cast<std::size_t>(mc.steps()));
  const double z = mc.coordination_number(1e-2);
  EXPECT_GT(z, 3.0);
  EXPECT_LT(z, 7.0);
  for (const McContact& c : mc.contacts(1e-2)) {
    EXPECT_LT(c.i, c.j);
    EXPECT_GT(c.depth, -1e-2);
    EXPECT_NEAR(norm(c.normal), 1.0, 1e-9);
  }
}

// Mean backbone coordination (rattlers with < 4 contacts removed iteratively) of the pairs
// closer than gap (m).
double backbone_z(MonteCarloPacking& mc, double gap) {
  metrics::ContactList list;
  for (const McContact& c : mc.contacts(gap)) {
    list.i.push_back(c.i);
    list.j.push_back(c.j);
    list.normal.push_back(c.normal);
  }
  return metrics::coordination_number(mc.size(), list).mean_without_rattlers;
}

TEST(McPacking, JammedDefaultIsIsostaticAtRandomClosePacking) {
  // 1000 monodisperse spheres (d = 2 m). The default (slow growth, the Fire finish) jams at
  // random close packing, phi = 0.64 +- 0.005 (Scott & Kilgour 1969; O'Hern et al. 2003), and
  // is isostatic: the backbone's Z = 2 x 3 degrees of freedom = 6 (within 5 %), the same
  // across two decades of contact gap (a jammed packing's next neighbours start further out).
  // The least-squares preset reaches the density but not the contacts (Z ~ 5.6, growing with
  // the gap); the fast preset ends below both.
  const std::vector<Axes> axes(1000, sphere_axes(1.0));
  MonteCarloPacking jammed(axes, 0);
  ASSERT_TRUE(jammed.run(30000));
  EXPECT_GT(jammed.packing_fraction(), 0.635);
  EXPECT_LT(jammed.packing_fraction(), 0.645);
  EXPECT_LE(jammed.mean_relative_overlap(), jammed.options().tolerance);
  EXPECT_GE(jammed.mean_relative_overlap(), 0.1 * jammed.options().tolerance);
  const double d = 2.0;
  const double z_touch = backbone_z(jammed, 1e-5 * d), z = backbone_z(jammed, 1e-4 * d),
               z_near = backbone_z(jammed, 1e-3 * d);
  EXPECT_GT(z, 5.7);
  EXPECT_LT(z, 6.3);
  EXPECT_GT(z_touch / z_near, 0.95);
  MonteCarloPacking settled(axes, 0, mc_preset("least-squares"));
  ASSERT_TRUE(settled.run(20000));
  EXPECT_GT(settled.packing_fraction(), 0.635);
  EXPECT_LT(backbone_z(settled, 1e-4 * d), z - 0.2);
  MonteCarloPacking fast(axes, 0, mc_preset("fast"));
  ASSERT_TRUE(fast.run(20000));
  EXPECT_LT(fast.packing_fraction(), 0.63);
  EXPECT_LT(fast.coordination_number(2e-5) / fast.coordination_number(2e-4), 0.85);
  EXPECT_LT(fast.steps(), jammed.steps() / 3);
}

TEST(McPacking, FireFinishCompressesAnUnjammedStartToJamming) {
  // 400 spheres placed at phi0 = 0.5, no growth, the Fire finish from the first step: the
  // first minimum has no overlaps left (below jamming), so the box shrinks, by doubling steps
  // and then bisection, until a minimum keeps small overlaps: jammed, isostatic, at the
  // density a quench from random placement jams at (O'Hern et al. 2003: phi_J = 0.639 for
  // large n; lower for a small periodic box).
  const std::vector<Axes> axes(400, sphere_axes(1.0));
  McOptions o;
  o.phi0 = 0.5;
  o.growth.kind = GrowthKind::None;
  o.finish_overlap = 0.9;
  MonteCarloPacking mc(axes, 3, o);
  ASSERT_TRUE(mc.run(20000));
  EXPECT_GE(mc.jamming_cycles(), 3);  // compressions, then at least one step back
  EXPECT_GT(mc.packing_fraction(), 0.62);
  EXPECT_LT(mc.packing_fraction(), 0.645);
  const double z = backbone_z(mc, 2e-4);
  EXPECT_GT(z, 5.7);
  EXPECT_LT(z, 6.3);
  // The defaults from a dilute placement (phi0 = 0.3, overlapping where particles landed on
  // each other): the descent removes the overlaps, the finish compresses to jamming.
  McOptions dilute;
  dilute.phi0 = 0.3;
  MonteCarloPacking d(axes, 3, dilute);
  ASSERT_TRUE(d.run(20000));
  EXPECT_GT(d.packing_fraction(), 0.62);
  EXPECT_GT(backbone_z(d, 2e-4), 5.7);
  // A start already below the tolerance (the least-squares preset's packing, unjammed by
  // its Z) is not taken as converged by the Fire finish: it is compressed until it jams.
  MonteCarloPacking relaxed(axes, 3, mc_preset("least-squares"));
  ASSERT_TRUE(relaxed.run(20000));
  MonteCarloPacking again(axes, relaxed.centroids(), relaxed.orientations(), relaxed.box_lo(),
                          relaxed.box_size(), McOptions{});
  ASSERT_TRUE(again.run(20000));
  EXPECT_GE(again.jamming_cycles(), 1);
  EXPECT_GT(again.packing_fraction(), relaxed.packing_fraction());
  EXPECT_GT(backbone_z(again, 2e-4), 5.7);
  EXPECT_LT(backbone_z(again, 2e-4), 6.3);
}

TEST(McPacking, RotationLowersTheOverlapFasterThanTranslation) {
  const Axes prolate{1.0, 1.0, 0.5, 0.5, 0.5, 0.5};
  const std::vector<Axes> axes(300, prolate);
  McOptions o = no_growth();
  o.phi0 = 0.68;
  MonteCarloPacking with(axes, 5, o);
  o.rotation = false;
  MonteCarloPacking without(axes, 5, o);
  with.step(60);
  without.step(60);
  EXPECT_LT(with.mean_relative_overlap(), 0.5 * without.mean_relative_overlap());
}

TEST(McPacking, SameSeedGivesTheSamePackingBitwise) {
  const Axes carrot{1.0, 0.4, 0.4, 0.4, 0.4, 0.4};
  std::vector<Axes> axes;
  for (int k = 0; k < 1500; ++k) axes.push_back(scaled(carrot, 0.5 + 0.001 * k));  // > 2048 pairs: threaded
  McOptions o;
  o.threads = 1;
  MonteCarloPacking a(axes, 11, o);
  o.threads = 2;
  MonteCarloPacking b(axes, 11, o);
  MonteCarloPacking c(axes, 12, o);
  a.step(12);
  b.step(12);
  c.step(12);
  ASSERT_EQ(a.steps(), b.steps());
  EXPECT_EQ(std::memcmp(a.centroids().data(), b.centroids().data(), sizeof(Vec3) * axes.size()), 0);
  EXPECT_EQ(std::memcmp(a.orientations().data(), b.orientations().data(), sizeof(Quat) * axes.size()),
            0);
  EXPECT_EQ(a.overlap_history(), b.overlap_history());
  EXPECT_NE(std::memcmp(a.centroids().data(), c.centroids().data(), sizeof(Vec3) * axes.size()), 0);
  // The Fire finish too (its sums are taken in storage order).
  o.finish_overlap = 0.9;
  o.threads = 1;
  MonteCarloPacking f1(axes, 11, o);
  o.threads = 2;
  MonteCarloPacking f2(axes, 11, o);
  f1.step(12);
  f2.step(12);
  ASSERT_TRUE(f1.finishing());
  EXPECT_EQ(f1.save_state(), f2.save_state());
}

TEST(McPacking, MeanRelativeOverlapNeverNaNAtTheExtremes) {
  // Aspect ratio 10 (needles and plates) and size ratio 12.5 (r = 0.2 and 2.5), mixed.
  const Axes needle{1.0, 1.0, 0.1, 0.1, 0.1, 0.1}, plate{1.0, 1.0, 1.0, 1.0, 0.1, 0.1};
  const Axes spike{1.0, 0.1, 0.1, 0.1, 0.1, 0.1};
  std::vector<Axes> axes;
  for (int k = 0; k < 400; ++k) {
    if (k % 20 == 0) {
      axes.push_back(k % 40 == 0 ? sphere_axes(2.5) : scaled(plate, 2.5));
    } else {
      axes.push_back(scaled(k % 3 == 0 ? needle : (k % 3 == 1 ? plate : spike), k % 2 ? 0.2 : 1.0));
    }
  }
  MonteCarloPacking mc(axes, 9);
  mc.run(150);
  for (double e : mc.overlap_history()) ASSERT_TRUE(std::isfinite(e));
  for (const Vec3& c : mc.centroids()) ASSERT_TRUE(is_finite(c));
  for (const Quat& q : mc.orientations()) ASSERT_NEAR(q.norm(), 1.0, 1e-12);
  EXPECT_LT(mc.overlap_history().back(), mc.overlap_history().front());
}

TEST(McPacking, LooseKernelToleranceKeepsTheDepthsAtTheExtremes) {
  // The relaxation's default kernel tolerance (1e-5) against 1e-10, on the same deep-overlap
  // start of needles, plates and spikes (aspect ratio 10, size ratio 12.5): the depth is
  // stationary in the normal, so the first evaluation's mean relative overlap agrees to far
  // better than the residual, with the same overlapping pairs.
  const Axes needle{1.0, 1.0, 0.1, 0.1, 0.1, 0.1}, plate{1.0, 1.0, 1.0, 1.0, 0.1, 0.1};
  const Axes spike{1.0, 0.1, 0.1, 0.1, 0.1, 0.1};
  std::vector<Axes> axes;
  for (int k = 0; k < 400; ++k)
    axes.push_back(k % 20 == 0 ? scaled(plate, 2.5)
                               : scaled(k % 3 == 0 ? needle : (k % 3 == 1 ? plate : spike),
                                        k % 2 ? 0.2 : 1.0));
  McOptions strict;
  strict.contact.tolerance = 1e-10;
  MonteCarloPacking loose(axes, 9), exact(axes, 9, strict);
  ASSERT_EQ(loose.options().contact.tolerance, 1e-5);
  loose.step(1);
  exact.step(1);
  ASSERT_GT(exact.overlap_count(), axes.size());
  EXPECT_EQ(loose.overlap_count(), exact.overlap_count());
  EXPECT_NEAR(loose.overlap_history()[0], exact.overlap_history()[0],
              1e-10 * exact.overlap_history()[0]);
}

TEST(McPacking, AdaptiveSkinNeverMissesAnOverlap) {
  // Before every step, an independent query (a fresh broad phase, contacts()) counts the
  // overlapping pairs of the configuration that step evaluates: the candidate list, with the
  // skin widened while the early moves are large, must find every one of them. Spheres (exact
  // on both paths; the near-pair pass tests balls), prolates (the queries' tolerances differ:
  // grazing pairs aside, touching or a hair apart; the pass tests boxes) and both mixed.
  for (const char* kind : {"spheres", "prolates", "mixed"}) {
    const std::string k_name = kind;
    std::vector<Axes> axes;
    for (int k = 0; k < 400; ++k) {
      const double r = 0.6 + 0.8 * (k % 7) / 6.0;
      const bool sphere = k_name == "spheres" || (k_name == "mixed" && k % 2 == 0);
      axes.push_back(sphere ? sphere_axes(r) : scaled({1.0, 1.0, 0.4, 0.4, 0.4, 0.4}, r));
    }
    MonteCarloPacking mc(axes, 3);
    for (int s = 0; s < 80 && !mc.converged(); ++s) {
      std::size_t expected = 0, grazing = 0;
      for (const McContact& c : mc.contacts(1e-6)) {  // a hair apart included
        expected += c.depth > 0.0 ? 1 : 0;
        grazing += std::fabs(c.depth) < 1e-9 ? 1 : 0;
      }
      mc.step(1);
      EXPECT_NEAR(static_cast<double>(mc.overlap_count()), static_cast<double>(expected),
                  static_cast<double>(grazing))
          << kind << ", step " << s;
    }
    EXPECT_GT(mc.rebuilds(), 10);
  }
}

TEST(McPacking, AdaptiveSkinRebuildsLessWithTheSamePacking) {
  // The dense start rebuilds at nearly every step with the fixed skin; the adaptive one
  // rebuilds less and relaxes to the same packing fraction.
  std::vector<Axes> axes;
  for (int k = 0; k < 500; ++k) axes.push_back(sphere_axes(0.8 + 0.4 * (k % 5) / 4.0));
  McOptions fixed;
  fixed.max_skin = fixed.skin;
  MonteCarloPacking a(axes, 8), f(axes, 8, fixed);
  ASSERT_TRUE(a.run(5000));
  ASSERT_TRUE(f.run(5000));
  EXPECT_LT(a.rebuilds(), 0.8 * f.rebuilds());
  EXPECT_NEAR(a.packing_fraction(), f.packing_fraction(), 2e-3);
}

TEST(McPacking, WallsKeepTheRelaxedPackingInsideTheBox) {
  std::vector<Axes> axes;
  for (int k = 0; k < 300; ++k) axes.push_back(sphere_axes(0.8 + 0.4 * (k % 5) / 4.0));
  McOptions o;
  o.boundary = McBoundary::Walls;
  MonteCarloPacking mc(axes, 4, o);
  ASSERT_TRUE(mc.run(20000));
  const Vec3 lo = mc.box_lo(), hi = mc.box_lo() + mc.box_size();
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const Aabb b = mc.shapes()[i].aabb(mc.centroids()[i], mc.orientations()[i]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(b.lo[k], lo[k] - 1e-2);
      EXPECT_LT(b.hi[k], hi[k] + 1e-2);
    }
  }
  EXPECT_GT(mc.packing_fraction(), 0.5);  // walls lower phi below the periodic value
}

TEST(McPacking, SequentialAndAverageVariantsConverge) {
  const std::vector<Axes> axes(200, Axes{1.0, 1.0, 1.0, 1.0, 0.5, 0.5});
  for (int variant = 0; variant < 2; ++variant) {
    McOptions o;
    if (variant == 0) o.update = McUpdate::Sequential;
    if (variant == 1) o.combine = McCombine::Average;
    MonteCarloPacking mc(axes, 2, o);
    EXPECT_TRUE(mc.run(12000)) << variant;  // the descent's variants, then the Fire finish
    EXPECT_GT(mc.packing_fraction(), 0.55) << variant;
    EXPECT_LT(mc.packing_fraction(), 0.80) << variant;
  }
}

TEST(McPacking, SmallPeriodicBoxUsesEveryImage) {
  // Box under two diameters: pairs meet through several images (brute-force path).
  McOptions o = no_growth();
  MonteCarloPacking mc({sphere_axes(1.0), sphere_axes(1.0)}, {Vec3{0.2, 0.2, 0.2}, Vec3{1.0, 1.1, 0.9}},
                       {Quat{}, Quat{}}, {0, 0, 0}, {2.6, 2.6, 2.6}, o);
  EXPECT_TRUE(mc.run(500));
  double closest = 1e300;  // over all images of body 1
  for (int sx = -1; sx <= 1; ++sx)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sz = -1; sz <= 1; ++sz)
        closest = std::fmin(closest, norm(mc.centroids()[0] - mc.centroids()[1] -
                                          Vec3{2.6 * sx, 2.6 * sy, 2.6 * sz}));
  EXPECT_GT(closest, 2.0 * (1.0 - 1e-3));
}

TEST(McSnapshot, RestoredRelaxationContinuesBitwise) {
  const Axes carrot{1.0, 0.4, 0.4, 0.4, 0.4, 0.4};
  std::vector<Axes> axes;
  for (int k = 0; k < 400; ++k) axes.push_back(scaled(carrot, 0.5 + 0.002 * k));
  for (int variant = 0; variant < 5; ++variant) {
    McOptions o;
    o.boundary = variant == 1 ? McBoundary::Walls : McBoundary::Periodic;
    if (variant >= 2) o.finish_overlap = 0.5;  // the finish from the first step: Fire, then
    if (variant == 3) o.finish = McFinish::LeastSquares;  // least squares
    o.threads = 2;
    MonteCarloPacking a(axes, 3, o);
    a.step(25);
    if (variant == 4) {  // Fire after a rescaling; every state on the way loads (the time
                         // step at its cap among them)
      while (a.jamming_cycles() < 1 && !a.converged() && a.steps() < 20000) {
        a.step(10);
        MonteCarloPacking c(axes, 4, o);
        ASSERT_NO_THROW(c.load_state(a.save_state())) << a.steps();
      }
      ASSERT_EQ(a.jamming_cycles(), 1);
    }
    const long at = a.steps();
    const std::string saved = a.save_state();
    a.step(60);
    // A different seed: every pose, pair and history must come from the snapshot.
    MonteCarloPacking b(axes, 4, o);
    b.load_state(saved);
    EXPECT_EQ(b.steps(), at);
    b.step(60);
    ASSERT_EQ(a.steps(), b.steps());
    EXPECT_EQ(std::memcmp(a.centroids().data(), b.centroids().data(), sizeof(Vec3) * axes.size()), 0);
    EXPECT_EQ(std::memcmp(a.orientations().data(), b.orientations().data(), sizeof(Quat) * axes.size()),
              0);
    EXPECT_EQ(a.overlap_history(), b.overlap_history());
    EXPECT_EQ(a.rebuilds(), b.rebuilds());
    EXPECT_EQ(a.save_state(), b.save_state());
  }
}

TEST(McSnapshot, DamagedOrForeignSnapshotIsRefusedAndChangesNothing) {
  std::vector<Axes> axes(60, sphere_axes(0.5));
  McOptions o;
  MonteCarloPacking a(axes, 1, o);
  a.step(5);
  const std::string saved = a.save_state();
  MonteCarloPacking b(axes, 2, o);
  const std::string before = b.save_state();
  auto refused = [](MonteCarloPacking& e, const std::string& bytes, const char* words) {
    try {
      e.load_state(bytes);
      ADD_FAILURE() << "accepted: " << words;
    } catch (const std::invalid_argument& err) {
      EXPECT_NE(std::string(err.what()).find(words), std::string::npos) << err.what();
    }
  };
  refused(b, saved.substr(0, saved.size() / 2), "checksum");
  std::string flipped = saved;
  flipped[saved.size() / 3] ^= 0x10;
  refused(b, flipped, "checksum");
  refused(b, "junk", "not a polyell state snapshot");
  EXPECT_EQ(b.save_state(), before);
  McOptions other = o;
  other.tolerance = 2e-4;
  MonteCarloPacking stricter(axes, 1, other);
  refused(stricter, saved, "option tolerance is 0.0001");
  std::vector<Axes> bigger = axes;
  bigger[7] = sphere_axes(0.6);
  MonteCarloPacking larger(bigger, 1, o);
  refused(larger, saved, "particle 7 semi-axis 0");
  // Forged (checksum recomputed): the last stored pair's image shift set to 2, which the pair
  // loop's 27-image table cannot index. Layout from the end: checksum 8; the finish section
  // (name "finish" 8 + 6, finishing 1, velocities and spins 8 + 24 n each, five numbers 8
  // each, the rescaling count 8); converged 1, overlap count 8, phi and eps histories (8 + 8
  // per step each), reference overlap 8 and step 8, the section name "progress" (8 + 8);
  // before them the pairs, 65 bytes each (i, j and the three shifts as 8-byte integers, the
  // cached normal 24, valid 1).
  const std::size_t steps = static_cast<std::size_t>(a.steps());
  const std::size_t finish = 14 + 1 + 2 * (8 + 24 * axes.size()) + 6 * 8;
  const std::size_t pairs_end = saved.size() - 8 - finish - 1 - 8 - 2 * (8 + 8 * steps) - 16 - 16;
  std::string forged = saved;
  const std::size_t shift_x = pairs_end - 65 + 16;
  ASSERT_EQ(forged.substr(shift_x, 8).find_first_not_of(std::string("\0\1\xff", 3)),
            std::string::npos);  // a shift in {-1, 0, 1}: the layout above holds
  for (int k = 0; k < 8; ++k) forged[shift_x + k] = k == 0 ? '\2' : '\0';
  const std::uint64_t sum = SnapshotWriter::fnv1a(forged.data(), forged.size() - 8);
  for (int k = 0; k < 8; ++k)
    forged[forged.size() - 8 + k] = static_cast<char>((sum >> (8 * k)) & 0xffu);
  refused(b, forged, "periodic image shift 2 outside [-1, 1]");
  EXPECT_EQ(b.save_state(), before);
}

TEST(McPacking, StorageOrderIsHiddenFromTheCaller) {
  // Overlapping spheres of several radii, given in a scrambled order: the engine stores them in
  // Morton order but every accessor answers in the caller's ids and order.
  const std::size_t n = 80;
  const double side = 12.0;
  Xoshiro256 rng(11);
  std::vector<Axes> axes;
  std::vector<Vec3> pos;
  std::vector<Quat> ori;
  for (std::size_t k = 0; k < n; ++k) {
    axes.push_back(sphere_axes(0.8 + 0.4 * rng.uniform()));
    pos.push_back(Vec3{rng.uniform() * side, rng.uniform() * side, rng.uniform() * side});
    ori.push_back(rng.rotation());
  }
  std::vector<std::size_t> perm(n);  // input k of b is body perm[k] of a
  for (std::size_t k = 0; k < n; ++k) perm[k] = (k * 37 + 5) % n;
  std::vector<Axes> axes_b;
  std::vector<Vec3> pos_b;
  std::vector<Quat> ori_b;
  for (std::size_t k = 0; k < n; ++k) {
    axes_b.push_back(axes[perm[k]]);
    pos_b.push_back(pos[perm[k]]);
    ori_b.push_back(ori[perm[k]]);
  }
  McOptions o = no_growth();
  o.boundary = McBoundary::Walls;
  MonteCarloPacking a(axes, pos, ori, {0, 0, 0}, {side, side, side}, o);
  MonteCarloPacking b(axes_b, pos_b, ori_b, {0, 0, 0}, {side, side, side}, o);
  bool scrambled = false;
  for (std::size_t k = 0; k < n; ++k) scrambled |= b.user_of()[k] != k;
  EXPECT_TRUE(scrambled);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(std::memcmp(&b.positions()[k], &pos_b[k], sizeof(Vec3)), 0) << k;
    EXPECT_EQ(std::memcmp(&b.centroids()[k], &pos_b[k], sizeof(Vec3)), 0) << k;
    // Orientations are normalised on input: bitwise those of the same body in a.
    EXPECT_EQ(std::memcmp(&b.orientations()[k], &a.orientations()[perm[k]], sizeof(Quat)), 0) << k;
    EXPECT_NEAR(b.orientations()[k].w, ori_b[k].w, 1e-12) << k;
    EXPECT_NEAR(b.orientations()[k].x, ori_b[k].x, 1e-12) << k;
    EXPECT_EQ(b.shapes()[k].semi_axes(), axes_b[k]) << k;
  }
  // Contacts name the right bodies: i < j, sorted, depth = r_i + r_j - distance.
  const auto check_contacts = [](MonteCarloPacking& mc, const std::vector<Axes>& ax) {
    const std::vector<McContact> c = mc.contacts(0.05);
    const std::vector<Vec3> x = mc.positions();
    EXPECT_GT(c.size(), 10u);
    for (std::size_t e = 0; e < c.size(); ++e) {
      EXPECT_LT(c[e].i, c[e].j);
      if (e > 0) {
        EXPECT_TRUE(c[e - 1].i < c[e].i || (c[e - 1].i == c[e].i && c[e - 1].j < c[e].j));
      }
      const Vec3 d = x[c[e].j] - x[c[e].i];
      EXPECT_NEAR(c[e].depth, ax[c[e].i][0] + ax[c[e].j][0] - norm(d), 1e-9);
      EXPECT_GT(dot(c[e].normal, d), 0.99 * norm(d));  // i -> j
    }
    return c;
  };
  const std::vector<McContact> ca = check_contacts(a, axes), cb = check_contacts(b, axes_b);
  ASSERT_EQ(ca.size(), cb.size());
  // The same physics per user id.
  a.step(30);
  b.step(30);
  ASSERT_EQ(a.steps(), b.steps());
  EXPECT_NEAR(a.mean_relative_overlap(), b.mean_relative_overlap(), 1e-12);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 d = b.positions()[k] - a.positions()[perm[k]];
    EXPECT_LT(norm(d), 1e-9) << k;
    const Quat qa = a.orientations()[perm[k]], qb = b.orientations()[k];
    EXPECT_NEAR(std::fabs(qa.w * qb.w + qa.x * qb.x + qa.y * qb.y + qa.z * qb.z), 1.0, 1e-12) << k;
  }
  const std::vector<McContact> ca2 = check_contacts(a, axes), cb2 = check_contacts(b, axes_b);
  ASSERT_EQ(ca2.size(), cb2.size());
  std::vector<std::pair<std::size_t, std::size_t>> pa, pb;
  for (const McContact& c : ca2) pa.emplace_back(c.i, c.j);
  for (const McContact& c : cb2)
    pb.emplace_back(std::min(perm[c.i], perm[c.j]), std::max(perm[c.i], perm[c.j]));
  std::sort(pb.begin(), pb.end());
  EXPECT_EQ(pa, pb);
  // A snapshot of b resumes in an engine built in a's order (the saved order is adopted).
  const std::string saved = b.save_state();
  MonteCarloPacking c(axes_b, 9, o);
  c.load_state(saved);
  b.step(10);
  c.step(10);
  EXPECT_EQ(b.save_state(), c.save_state());
  EXPECT_EQ(std::memcmp(b.positions().data(), c.positions().data(), sizeof(Vec3) * n), 0);
}

}  // namespace
}  // namespace polyell
