// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <cmath>

#include "metrics/coordination.hpp"
#include "metrics/geometric_contacts.hpp"
#include "metrics/lattices.hpp"

namespace polyell::metrics {
namespace {

using testing::Arrays;

ContactList pairs(const std::vector<std::pair<int, int>>& edges) {
  ContactList c;
  for (const auto& e : edges) {
    c.i.push_back(e.first);
    c.j.push_back(e.second);
    c.normal.push_back({0, 0, 1});
  }
  return c;
}

TEST(GeometricContacts, SimpleCubicLatticeHasSixNeighbours) {
  const Arrays a = testing::simple_cubic(5, 1.0);
  const Box box{{0, 0, 0}, {5, 5, 5}, true};
  GeometricContactOptions opt;
  opt.gap_tolerance = 1e-6;
  const GeometricContacts g = find_geometric_contacts(a.packing(&box), opt);
  EXPECT_EQ(g.list.size(), 3u * 125u);
  const Coordination z = coordination_number(a.n, g.list);
  EXPECT_DOUBLE_EQ(z.mean, 6.0);
  EXPECT_DOUBLE_EQ(z.mean_without_rattlers, 6.0);
  EXPECT_EQ(z.rattlers, 0u);
  for (std::size_t c = 0; c < g.list.size(); ++c) {
    EXPECT_NEAR(g.depth[c], 0.0, 1e-12);
    EXPECT_NEAR(std::fabs(g.list.normal[c].x) + std::fabs(g.list.normal[c].y) +
                    std::fabs(g.list.normal[c].z),
                1.0, 1e-12);
  }
}

TEST(GeometricContacts, PeriodicCentroidsAreWrappedIntoTheBox) {
  Arrays a = testing::simple_cubic(4, 1.0);
  for (std::size_t i = 0; i < a.n; i += 2) a.centroids[3 * i] += (i % 4 == 0 ? 4.0 : -8.0);
  const Box box{{0, 0, 0}, {4, 4, 4}, true};
  const Packing p = a.packing(&box);
  for (const Vec3& c : p.centroids) EXPECT_TRUE(c.x >= 0.0 && c.x < 4.0) << c.x;
  GeometricContactOptions opt;
  opt.gap_tolerance = 1e-6;
  EXPECT_DOUBLE_EQ(coordination_number(a.n, find_geometric_contacts(p, opt).list).mean, 6.0);
}

TEST(GeometricContacts, FaceCentredCubicLatticeHasTwelveNeighbours) {
  const Arrays a = testing::face_centred_cubic(3, 1.0);
  const double e = 3.0 * std::sqrt(2.0);
  const Box box{{0, 0, 0}, {e, e, e}, true};
  GeometricContactOptions opt;
  opt.gap_tolerance = 1e-6;
  const Coordination z =
      coordination_number(a.n, find_geometric_contacts(a.packing(&box), opt).list);
  EXPECT_DOUBLE_EQ(z.mean, 12.0);
  ASSERT_EQ(z.histogram.size(), 13u);
  EXPECT_NEAR(z.histogram[12], 1.0, 1e-12);
}

// The deliberately wrong case: shrink the spheres by 1 %; a zero tolerance then finds nothing,
// a tolerance above the 1 % gap finds the lattice again.
TEST(GeometricContacts, GapToleranceDecides) {
  Arrays a = testing::simple_cubic(4, 1.0);
  for (double& s : a.semi_axes) s *= 0.99;
  const Box box{{0, 0, 0}, {4, 4, 4}, true};
  const Packing p = a.packing(&box);
  GeometricContactOptions tight, loose;
  tight.gap_tolerance = 0.0;
  loose.gap_tolerance = 0.011;
  EXPECT_EQ(find_geometric_contacts(p, tight).list.size(), 0u);
  const GeometricContacts g = find_geometric_contacts(p, loose);
  EXPECT_DOUBLE_EQ(coordination_number(a.n, g.list).mean, 6.0);
  EXPECT_NEAR(g.depth[0], -0.01, 1e-12);
}

TEST(GeometricContacts, EllipsoidsAndWalls) {
  // Two prolates along x touching tip to tip, the first touching the x-low wall.
  Arrays a;
  const std::array<double, 6> prolate{1.0, 1.0, 0.5, 0.5, 0.5, 0.5};
  a.add(prolate, {1.0, 2.0, 2.0});
  a.add(prolate, {3.0, 2.0, 2.0});
  // A rotated carrot far away touches nothing.
  a.add({1.0, 0.4, 0.4, 0.4, 0.4, 0.4}, {6.0, 2.0, 2.0},
        Quat::from_rotation_vector({0.3, 0.2, 0.1}));
  const Box box{{0, 0, 0}, {8, 4, 4}, false};
  GeometricContactOptions opt;
  opt.gap_tolerance = 1e-6;
  const GeometricContacts g = find_geometric_contacts(a.packing(&box), opt);
  ASSERT_EQ(g.list.size(), 2u);
  EXPECT_EQ(g.list.i[0], 0);
  EXPECT_EQ(g.list.j[0], 1);
  EXPECT_NEAR(g.list.normal[0].x, 1.0, 1e-9);
  EXPECT_EQ(g.list.i[1], 0);
  EXPECT_EQ(g.list.j[1], -1);  // face 0: x low
  const Coordination z = coordination_number(a.n, g.list, {});
  EXPECT_EQ(z.contacts[0], 1);
  EXPECT_EQ(z.wall_contacts[0], 1);
  EXPECT_DOUBLE_EQ(z.mean, 2.0 / 3.0);
}

// K5 (each node 4 contacts) + node 5 on nodes 0, 1 + node 6 on node 5 only. With the rule
// "fewer than 4": 6 goes, then 5; K5 stays with 4 each.
TEST(Coordination, RattlersAreRemovedIteratively) {
  std::vector<std::pair<int, int>> e;
  for (int a = 0; a < 5; ++a)
    for (int b = a + 1; b < 5; ++b) e.push_back({a, b});
  e.push_back({0, 5});
  e.push_back({1, 5});
  e.push_back({5, 6});
  const Coordination z = coordination_number(7, pairs(e));
  EXPECT_NEAR(z.mean, (5 * 4 + 2 + 3 + 1) / 7.0, 1e-14);
  EXPECT_EQ(z.rattlers, 2u);
  EXPECT_TRUE(z.rattler[5] && z.rattler[6]);
  EXPECT_DOUBLE_EQ(z.mean_without_rattlers, 4.0);
  EXPECT_EQ(z.contacts_backbone[0], 4);
  ASSERT_EQ(z.histogram_without_rattlers.size(), 5u);
  EXPECT_DOUBLE_EQ(z.histogram_without_rattlers[4], 1.0);
}

TEST(Coordination, CascadeCanRemoveEverything) {
  // A path 0-1-2-3 under the frictional rule (>= 2): the ends go, then the middle.
  CoordinationOptions opt;
  opt.min_contacts = 2;
  const Coordination z = coordination_number(4, pairs({{0, 1}, {1, 2}, {2, 3}}), opt);
  EXPECT_EQ(z.rattlers, 4u);
  EXPECT_DOUBLE_EQ(z.mean, 1.5);
  EXPECT_TRUE(std::isnan(z.mean_without_rattlers));  // no rigid backbone, not Z = 0
  // A ring survives the same rule.
  const Coordination ring = coordination_number(4, pairs({{0, 1}, {1, 2}, {2, 3}, {3, 0}}), opt);
  EXPECT_EQ(ring.rattlers, 0u);
}

TEST(Coordination, WallsHoldButDoNotCount) {
  ContactList c = pairs({{0, 1}});
  c.i.insert(c.i.end(), {0, 0, 0, 0});
  c.j.insert(c.j.end(), {-1, -3, -5, -2});
  c.normal.insert(c.normal.end(), 4, Vec3{0, 0, 1});
  const Coordination z = coordination_number(2, c);
  EXPECT_DOUBLE_EQ(z.mean, 1.0);
  EXPECT_TRUE(z.rattler[1]);   // one contact
  EXPECT_FALSE(z.rattler[0]);  // four walls hold it once particle 1 is gone
  EXPECT_EQ(z.wall_contacts[0], 4);
  // With three walls the cascade takes particle 0 too (1 + 3 = 4, then 3 after 1 goes).
  c.i.pop_back();
  c.j.pop_back();
  c.normal.pop_back();
  EXPECT_TRUE(coordination_number(2, c).rattler[0]);
}

TEST(Coordination, ForceThresholdAndIncludeMask) {
  ContactList c = pairs({{0, 1}, {1, 2}});
  c.force = {{0, 0, 5.0}, {0, 0, 0.0}};
  CoordinationOptions opt;
  opt.force_threshold = 0.0;
  opt.include = {0, 1, 0};
  const Coordination z = coordination_number(3, c, opt);
  EXPECT_EQ(z.counted, 1u);
  EXPECT_DOUBLE_EQ(z.mean, 1.0);
}

TEST(Coordination, BadContactsNameTheValue) {
  try {
    coordination_number(3, pairs({{0, 1}, {2, 2}}));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("j[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(coordination_number(3, pairs({{0, 3}})), std::invalid_argument);
  EXPECT_THROW(coordination_number(3, pairs({{-1, 2}})), std::invalid_argument);
  CoordinationOptions opt;
  opt.min_contacts = 0;
  EXPECT_THROW(coordination_number(3, pairs({{0, 1}}), opt), std::invalid_argument);
  GeometricContactOptions g;
  g.gap_tolerance = -1.0;
  const Arrays a = testing::simple_cubic(2, 1.0);
  EXPECT_THROW(find_geometric_contacts(a.packing(nullptr), g), std::invalid_argument);
}

}  // namespace
}  // namespace polyell::metrics
