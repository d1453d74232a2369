// SPDX-License-Identifier: MIT
// Small builders shared by the DEM tests.
#pragma once

#include <random>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/scene.hpp"

namespace polyell::test {

inline SceneOptions no_gravity(double dt_safety = 0.3) {
  SceneOptions o;
  o.gravity = {0.0, 0.0, 0.0};
  o.dt_safety = dt_safety;
  o.threads = 1;
  return o;
}

/// n seeded shapes cycling through a poly-ellipsoid, a prolate and a sphere (radius 0.48-1.4 m).
inline std::vector<PolyEllipsoid> mixed(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<PolyEllipsoid> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = 0.6 + 0.8 * (rng() / 4294967296.0);
    if (i % 3 == 0) out.push_back(PolyEllipsoid({r, 0.5 * r, 0.45 * r, 0.4 * r, 0.6 * r, 0.35 * r}));
    else if (i % 3 == 1) out.push_back(PolyEllipsoid({r, r, 0.3 * r, 0.3 * r, 0.3 * r, 0.3 * r}));
    else out.push_back(PolyEllipsoid::sphere(0.8 * r));
  }
  return out;
}

/// One contact loaded at 1 mm overlap along +z: R* = 0.5 m, m* = 100 kg, no spin.
inline ContactKinematics loaded_contact() {
  ContactKinematics k;
  k.overlap = 1e-3;
  k.normal = {0, 0, 1};
  k.effective_radius = 0.5;
  k.effective_mass = 100.0;
  k.spin = 0.0;
  return k;
}

inline Material material(double restitution = 0.5, double friction = 0.5) {
  Material m;
  m.restitution = restitution;
  m.friction = friction;
  return m;
}

/// Kinetic + elastic energy, the conserved quantity of an undamped, frictionless scene.
inline double mechanical_energy(const DemScene& s) {
  const EnergyBudget e = s.energy();
  return e.kinetic + e.potential + e.elastic;
}

inline Vec3 linear_momentum(const DemScene& s) {
  Vec3 p;
  for (std::size_t i = 0; i < s.size(); ++i) p += s.velocity(i) * s.mass(i);
  return p;
}

/// World angular momentum about the origin: sum x_i x m_i v_i + R I R^T omega_i.
inline Vec3 angular_momentum(const DemScene& s) {
  Vec3 l;
  for (std::size_t i = 0; i < s.size(); ++i) {
    l += cross(s.centroid(i), s.velocity(i) * s.mass(i));
    const Quat q = s.orientation(i);
    const Mat3 r = q.to_matrix();
    const Mat3 inertia = r * s.shape(i).inertia() * r.transposed() * s.material().density;
    l += inertia * s.angular_velocity(i);
  }
  return l;
}

}  // namespace polyell::test
