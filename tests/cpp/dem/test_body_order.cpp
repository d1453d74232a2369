// SPDX-License-Identifier: MIT
// DemScene stores its bodies in the Morton order of their initial centroids; the public API
// speaks the user's ids. A scene given its bodies in a spatially scrambled order returns every
// per-body value, contact and message in that order, and computes the same physics as a scene
// given the same bodies in any other order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>

#include "dem/scene.hpp"
#include "common/refusal.hpp"
#include "dem_test_util.hpp"

namespace polyell {
namespace {

// A loose, jittered 5 x 5 x 4 lattice of spheres and ellipsoids in a box, in lattice order.
struct Bodies {
  std::vector<PolyEllipsoid> shapes;
  std::vector<Vec3> centroids;
  std::vector<Quat> orientations;
};

Bodies lattice() {
  std::mt19937 rng(7);
  const auto uni = [&] { return rng() / 4294967296.0; };
  Bodies b;
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 5; ++x) {
        const std::size_t k = b.shapes.size();
        b.shapes.push_back(k % 2 ? PolyEllipsoid::sphere(0.45)
                                 : PolyEllipsoid({0.45, 0.3, 0.35, 0.25, 0.3, 0.4}));
        b.centroids.push_back({-2.0 + x + 0.05 * uni(), -2.0 + y + 0.05 * uni(), 0.6 + z + 0.05 * uni()});
        b.orientations.push_back(Quat{1.0 + uni(), uni() - 0.5, uni() - 0.5, uni() - 0.5}.normalized());
      }
  return b;
}

// The bodies of `b` in the order `perm` (entry u: which lattice body is user id u).
Bodies reorder(const Bodies& b, const std::vector<std::size_t>& perm) {
  Bodies out;
  for (std::size_t u : perm) {
    out.shapes.push_back(b.shapes[u]);
    out.centroids.push_back(b.centroids[u]);
    out.orientations.push_back(b.orientations[u]);
  }
  return out;
}

std::vector<std::size_t> shuffled(std::size_t n, unsigned seed) {
  std::vector<std::size_t> p(n);
  std::iota(p.begin(), p.end(), 0);
  std::shuffle(p.begin(), p.end(), std::mt19937(seed));
  return p;
}

DemScene make(const Bodies& b, int threads = 1) {
  SceneOptions o;
  o.threads = threads;
  return DemScene(b.shapes, b.centroids, b.orientations, test::material(0.5),
                  Container::open_box({-2.6, -2.6, 0.0}, {2.6, 2.6, 6.0}), o);
}

TEST(BodyOrder, StateComesBackInTheUsersOrder) {
  const std::vector<std::size_t> perm = shuffled(100, 3);
  const Bodies b = reorder(lattice(), perm);
  DemScene s = make(b);
  for (std::size_t u = 0; u < s.size(); ++u) {
    EXPECT_EQ(s.centroid(u).x, b.centroids[u].x) << u;
    EXPECT_EQ(s.centroid(u).y, b.centroids[u].y) << u;
    EXPECT_EQ(s.centroid(u).z, b.centroids[u].z) << u;
    const Quat q = s.orientation(u), r = b.orientations[u];
    EXPECT_NEAR(std::fabs(q.w * r.w + q.x * r.x + q.y * r.y + q.z * r.z), 1.0, 1e-14) << u;
    EXPECT_LT(norm(s.velocity(u)), 1e-12) << u;
    EXPECT_EQ(s.shape(u).semi_axes(), b.shapes[u].semi_axes()) << u;
    EXPECT_EQ(s.mass(u), b.shapes[u].volume() * s.material().density) << u;
  }
  // Edits in user order round-trip per id.
  std::vector<Vec3> x = b.centroids, v(s.size()), w(s.size());
  std::vector<Quat> q(s.size());
  for (std::size_t u = 0; u < s.size(); ++u) {
    x[u].z += 0.01 * double(u % 5);
    v[u] = {0.1 * double(u), -0.02 * double(u), 0.3};
    w[u] = {0.5, -0.01 * double(u), 0.02 * double(u)};
    q[u] = Quat{1.0, 0.01 * double(u), 0.2, -0.1}.normalized();
  }
  s.set_centroids(x);
  s.set_orientations(q);
  s.set_velocities(v);
  s.set_angular_velocities(w);
  for (std::size_t u = 0; u < s.size(); ++u) {
    EXPECT_EQ(s.centroid(u).z, x[u].z) << u;
    const Quat o = s.orientation(u);
    EXPECT_NEAR(std::fabs(o.w * q[u].w + o.x * q[u].x + o.y * q[u].y + o.z * q[u].z), 1.0, 1e-14) << u;
    EXPECT_LT(norm(s.velocity(u) - v[u]), 1e-12) << u;
    EXPECT_LT(norm(s.angular_velocity(u) - w[u]), 1e-9) << u;
  }
  s.set_rotation_blocked(17, true);
  EXPECT_EQ(norm(s.angular_velocity(17)), 0.0);
  EXPECT_GT(norm(s.angular_velocity(16)), 0.0);
  EXPECT_GT(norm(s.angular_velocity(18)), 0.0);
}

TEST(BodyOrder, ContactsNameTheTouchingBodies) {
  const Bodies b = reorder(lattice(), shuffled(100, 5));
  DemScene s = make(b);
  s.step(3000);  // the lattice falls and packs
  const auto c = s.contacts();
  ASSERT_GT(c.size(), 50u);
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (k > 0) {
      EXPECT_TRUE(c[k - 1].i < c[k].i || (c[k - 1].i == c[k].i && c[k - 1].j < c[k].j));
    }
    const std::size_t i = std::size_t(c[k].i);
    const Vec3 pi = s.centroid(i);
    if (c[k].j < 0) {  // wall: the floor (0) or a side wall; the contact point is near the body
      EXPECT_LT(norm(c[k].point - pi), s.shape(i).bounding_radius() + 1e-9);
      continue;
    }
    const std::size_t j = std::size_t(c[k].j);
    EXPECT_LT(c[k].i, c[k].j);
    const Vec3 pj = s.centroid(j);
    const double reach = s.shape(i).bounding_radius() + s.shape(j).bounding_radius();
    EXPECT_LT(norm(pj - pi), reach) << i << " " << j;
    EXPECT_GT(dot(c[k].normal, pj - pi), 0.0) << "normal from i to j";
    EXPECT_LT(dot(c[k].force, pj - pi), 0.0) << "force on i pushes it away from j";
    if (b.shapes[i].kind() == ShapeKind::Sphere && b.shapes[j].kind() == ShapeKind::Sphere) {
      EXPECT_NEAR(c[k].depth, reach - norm(pj - pi), 1e-12);
    }
  }
}

TEST(BodyOrder, MessagesNameTheUsersId) {
  // Far-apart spheres in reversed lattice order; user ids 2 and 61 overlap 5 %.
  Bodies b = lattice();
  std::reverse(b.shapes.begin(), b.shapes.end());
  std::reverse(b.centroids.begin(), b.centroids.end());
  for (auto& s : b.shapes) s = PolyEllipsoid::sphere(0.45);
  for (auto& c : b.centroids) c = c * 3.0;
  b.centroids[61] = b.centroids[2] + Vec3{0.855, 0, 0};
  SceneOptions o = test::no_gravity(1.0);
  o.on_unstable_dt = SceneOptions::UnstableDt::Stop;
  const std::string deep = test::refusal(
      [&] { DemScene s(b.shapes, b.centroids, b.orientations, test::material(0.9), Container{}, o); });
  EXPECT_NE(deep.find("particle 2 and particle 61"), std::string::npos) << deep;
  // Blow-up: user id 33 alone exceeds the runaway speed.
  b.centroids[61] = b.centroids[2] + Vec3{5.0, 5.0, 5.0};
  o.runaway_speed = 50.0;
  DemScene s(b.shapes, b.centroids, b.orientations, test::material(0.9), Container{}, o);
  std::vector<Vec3> v(s.size());
  v[33] = {80.0, 0.0, 0.0};
  s.set_velocities(v);
  s.step(5);
  ASSERT_EQ(s.stop_reason(), StopReason::BlowUp);
  EXPECT_EQ(s.stop_message().find("blow_up: particle 33 exceeds"), 0u) << s.stop_message();
  // Validation names the user id.
  b.centroids[45] = {NAN, 0.0, 0.0};
  const std::string nan = test::refusal(
      [&] { DemScene bad(b.shapes, b.centroids, b.orientations, test::material(0.9), Container{}, o); });
  EXPECT_NE(nan.find("particle 45"), std::string::npos) << nan;
}

TEST(BodyOrder, TwoInputOrdersGiveTheSamePhysics) {
  const Bodies base = lattice();
  const std::vector<std::size_t> pa = shuffled(100, 11), pb = shuffled(100, 12);
  std::vector<std::size_t> rev(100);
  std::iota(rev.rbegin(), rev.rend(), 0);
  DemScene a = make(reorder(base, pa), 1), b = make(reorder(base, pb), 2), c = make(reorder(base, rev), 1);
  a.step(1500);
  b.step(1500);
  c.step(1500);
  // Lattice body k is user id ia[k] in a, ib[k] in b, ic[k] in c.
  std::vector<std::size_t> ia(100), ib(100), ic(100);
  for (std::size_t u = 0; u < 100; ++u) ia[pa[u]] = u, ib[pb[u]] = u, ic[rev[u]] = u;
  for (std::size_t k = 0; k < 100; ++k) {
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(a.centroid(ia[k])[d], b.centroid(ib[k])[d]) << k;
      EXPECT_EQ(a.centroid(ia[k])[d], c.centroid(ic[k])[d]) << k;
      EXPECT_EQ(a.velocity(ia[k])[d], c.velocity(ic[k])[d]) << k;
    }
    EXPECT_EQ(a.orientation(ia[k]).w, c.orientation(ic[k]).w) << k;
  }
  EXPECT_EQ(a.energy().total(), c.energy().total());
  EXPECT_EQ(a.contacts().size(), c.contacts().size());
  // Snapshots: they restore into a scene built from the same inputs, and into one built from
  // the bodies as they are at the snapshot (a resume from a checkpoint's packing: the Morton
  // order of those positions differs, so the scene is rebuilt in the snapshot's order).
  DemScene a2 = make(reorder(base, pa), 2);
  a2.load_state(a.save_state());
  EXPECT_EQ(a2.centroid(5).x, a.centroid(5).x);
  Bodies now = reorder(base, pa);
  for (std::size_t u = 0; u < now.centroids.size(); ++u) {
    now.centroids[u] = a.centroid(u);
    now.orientations[u] = a.orientation(u);
  }
  DemScene a3 = make(now, 1);
  const std::string saved = a.save_state();
  a3.load_state(saved);
  a.step(400);
  a3.step(400);
  for (std::size_t u = 0; u < a.size(); ++u) {
    ASSERT_EQ(std::memcmp(&a.centroid(u), &a3.centroid(u), sizeof(Vec3)), 0) << u;
  }
  EXPECT_EQ(a.save_state(), a3.save_state());
  // Another body order names other bodies with the same ids: refused by their shapes.
  DemScene c2 = make(reorder(base, rev), 1);
  const std::string other = test::refusal([&] { c2.load_state(saved); });
  EXPECT_NE(other.find("semi-axis"), std::string::npos) << other;
}

}  // namespace
}  // namespace polyell
