// SPDX-License-Identifier: MIT
// Contact law: restitution calibration, Hertz normal force against the analytic law (pairs
// and walls, sphere and poly-ellipsoid paths), Coulomb cap, parameter validation, the law built
// from sub-model constants.
#include <gtest/gtest.h>

#include <cmath>

#include "common/refusal.hpp"
#include "dem/contact_law.hpp"
#include "dem/scene.hpp"
#include "dem_test_util.hpp"

namespace polyell {
namespace {

TEST(DampingCalibration, RoundTripsRestitution) {
  for (double e : {0.05, 0.2, 0.5, 0.8, 0.95, 0.999}) {
    const double zeta = damping_ratio_for_restitution(e);
    EXPECT_GT(zeta, 0.0);
    EXPECT_NEAR(restitution_for_damping_ratio(zeta), e, 1e-6) << "e = " << e;
  }
  EXPECT_EQ(damping_ratio_for_restitution(1.0), 0.0);
  EXPECT_NEAR(restitution_for_damping_ratio(0.0), 1.0, 0.0);
}

TEST(DampingCalibration, CloseToTsujiForLightDamping) {
  // Tsuji's closed form is accurate for e near 1 (weak damping).
  const double e = 0.95, l = std::log(e);
  const double tsuji = std::sqrt(5.0 / 6.0) * -l / std::sqrt(l * l + M_PI * M_PI);
  EXPECT_NEAR(damping_ratio_for_restitution(e) / tsuji, 1.0, 0.1);
}

double hertz(const Material& m, double r_eff, double overlap) {
  return 4.0 / 3.0 * m.effective_young() * std::sqrt(r_eff) * std::pow(overlap, 1.5);
}

// Two bodies at rest with a prescribed overlap along x, no gravity: the contact force is pure
// Hertz (no velocity, no tangential history).
double pair_force(const PolyEllipsoid& a, const PolyEllipsoid& b, double overlap) {
  const Material m = test::material();
  const double ra = a.semi_axis(0, true), rb = b.semi_axis(0, false);
  const DemScene s({a, b}, {{0, 0, 0}, {ra + rb - overlap, 0, 0}}, {Quat{}, Quat{}}, m, Container{},
                   test::no_gravity());
  const auto c = s.contacts();
  EXPECT_EQ(c.size(), 1u);
  if (c.size() != 1) return 0.0;
  EXPECT_NEAR(c[0].depth, overlap, 1e-9 * overlap);
  EXPECT_NEAR(std::fabs(c[0].normal.x), 1.0, 1e-12);
  return norm(c[0].force);
}

TEST(HertzNormal, SphereSphereMatchesAnalytic) {
  const Material m = test::material();
  for (double overlap : {1e-4, 1e-3, 1e-2}) {
    const double f = pair_force(PolyEllipsoid::sphere(1.0), PolyEllipsoid::sphere(0.5), overlap);
    EXPECT_NEAR(f / hertz(m, 1.0 * 0.5 / 1.5, overlap), 1.0, 1e-9) << overlap;
  }
}

TEST(HertzNormal, EqualSemiAxesReproduceSpheres) {
  // A poly-ellipsoid whose semi-axes differ from a sphere's by 1e-12 takes the general
  // Newton path; it must give the sphere's force.
  const PolyEllipsoid near({1.0, 1.0, 1.0, 1.0, 1.0, 1.0 + 1e-12});
  ASSERT_EQ(near.kind(), ShapeKind::PolyEllipsoid);
  const double overlap = 1e-3;
  const double fs = pair_force(PolyEllipsoid::sphere(1.0), PolyEllipsoid::sphere(1.0), overlap);
  const double fp = pair_force(near, near, overlap);
  EXPECT_NEAR(fp / fs, 1.0, 1e-6);
}

TEST(HertzNormal, EllipsoidUsesGaussianCurvature) {
  // Tip of a prolate (a = 1 along x, b = 0.5): both radii of curvature b^2/a = 0.25.
  const Material m = test::material();
  const PolyEllipsoid prolate({1.0, 1.0, 0.5, 0.5, 0.5, 0.5});
  const double overlap = 1e-3;
  const double f = pair_force(prolate, prolate, overlap);
  EXPECT_NEAR(f / hertz(m, 0.125, overlap), 1.0, 1e-6);
}

TEST(HertzNormal, SphereWallMatchesAnalytic) {
  const Material m = test::material();
  for (double overlap : {1e-4, 1e-3, 1e-2}) {
    const Container box = Container::open_box({-5, -5, 0}, {5, 5, 5});
    const DemScene s({PolyEllipsoid::sphere(0.7)}, {{0, 0, 0.7 - overlap}}, {Quat{}}, m, box,
                     test::no_gravity());
    const auto c = s.contacts();
    ASSERT_EQ(c.size(), 1u);
    EXPECT_EQ(c[0].j, -1);  // wall 0 = floor
    EXPECT_NEAR(c[0].force.z / hertz(m, 0.7, overlap), 1.0, 1e-9);
    EXPECT_NEAR(c[0].force.x, 0.0, 1e-12 * c[0].force.z);
    // Stored energy 8/15 E* sqrt(R) d^2.5.
    EXPECT_NEAR(s.energy().elastic / (0.4 * hertz(m, 0.7, overlap) * overlap), 1.0, 1e-9);
  }
}

TEST(ContactLaw, CoulombCapAndSlipDissipation) {
  Material mat = test::material(0.5, 0.3);
  const ContactLaw law(mat);
  ContactHistory h;
  ContactKinematics k = test::loaded_contact();
  ContactForces f;
  law.evaluate(k, 1e-4, h, f);  // loaded, no slip
  EXPECT_FALSE(f.sliding);
  // Large tangential displacement: the force is capped at mu F_e and work is dissipated.
  k.displacement = {1e-2, 0, 0};
  law.evaluate(k, 1e-4, h, f);
  EXPECT_TRUE(f.sliding);
  const double ft = std::hypot(f.force.x, f.force.y);
  EXPECT_NEAR(ft / (0.3 * f.normal_elastic), 1.0, 1e-12);
  EXPECT_LT(f.force.x, 0.0);  // opposes B's motion relative to A
  EXPECT_GT(f.friction_work, 0.0);
  EXPECT_LT(f.friction_work, ft * 1e-2);
}

TEST(MaterialValidation, NamesTheBadParameter) {
  auto expect_bad = [](Material m, const char* name) {
    try {
      m.validate();
      ADD_FAILURE() << name << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  Material m;
  m.young = -1.0;
  expect_bad(m, "young");
  m = Material{};
  m.density = 0.0;
  expect_bad(m, "density");
  m = Material{};
  m.friction = -0.1;
  expect_bad(m, "friction");
  m = Material{};
  m.restitution = 1.5;
  expect_bad(m, "restitution");
  m = Material{};
  m.poisson = 0.7;
  expect_bad(m, "poisson");
  m = Material{};
  m.local_damping = 1.0;
  expect_bad(m, "local_damping");
}

}  // namespace
}  // namespace polyell

namespace polyell {
namespace {

// The constructor from sub-model constants (YADE's Ip2 combining two materials): the law of
// Material's own constants, and each constant out of range refused by name.
TEST(ContactLaw, FromSubModelsIsTheMaterialsLaw) {
  Material mat = test::material(0.5, 0.3);
  mat.rolling_friction = 0.1;
  const ContactLaw a(mat);
  const ContactLaw b(a.normal(), a.damping(), a.tangential(), a.rolling());
  ContactHistory ha, hb;
  ContactKinematics k = test::loaded_contact();
  k.angular_velocity = {0.1, -0.2, 0.3};
  k.rolling_radius = 0.5;
  k.rolling_inertia = 0.2;
  for (int step = 0; step < 3; ++step) {
    ContactForces fa, fb;
    a.evaluate(k, 1e-4, ha, fa);
    b.evaluate(k, 1e-4, hb, fb);
    EXPECT_EQ(fa.force.x, fb.force.x);
    EXPECT_EQ(fa.force.z, fb.force.z);
    EXPECT_EQ(fa.torque.y, fb.torque.y);
    EXPECT_EQ(fa.damping_work, fb.damping_work);
  }
  const HertzNormal n{1e8};
  const ViscousDamping d{0.2};
  const MindlinTangential t{4e7, 0.5};
  const RollingResistance r{0.0, 0.3};
  EXPECT_NE(test::refusal([&] { ContactLaw(HertzNormal{-1.0}, d, t, r); }).find("E*"), std::string::npos);
  EXPECT_NE(test::refusal([&] { ContactLaw(n, ViscousDamping{NAN}, t, r); }).find("damping ratio"), std::string::npos);
  EXPECT_NE(test::refusal([&] { ContactLaw(n, d, MindlinTangential{0.0, 0.5}, r); }).find("G*"), std::string::npos);
  EXPECT_NE(test::refusal([&] { ContactLaw(n, d, MindlinTangential{4e7, -1}, r); }).find("friction"), std::string::npos);
  EXPECT_NE(test::refusal([&] { ContactLaw(n, d, t, RollingResistance{-0.1, 0.3}); }).find("rolling friction"), std::string::npos);
}

}  // namespace
}  // namespace polyell
