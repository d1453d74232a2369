// SPDX-License-Identifier: MIT
// Elastic-frictional material of a DEM scene and the effective contact constants it implies.
// References: Johnson, "Contact Mechanics" (1985), ch. 4 and 7 (Hertz, Mindlin);
// Li, Xu & Thornton, Powder Technol. 160 (2005) 219 (Rayleigh time step).
//
// Both bodies of a contact (and the walls) are of the same material, so
//   E* = E / (2 (1 - nu^2)),   G = E / (2 (1 + nu)),   G* = G / (2 (2 - nu))
//   Rayleigh time of a particle of radius r:  t_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766)
#pragma once

#include <string>

namespace polyell {

struct Material {
  double density = 2650.0;  // kg/m^3
  /// Young's modulus, Pa. 5 GPa keeps the mean overlap of a 20 m bed of 1 m quartz-density
  /// grains at rest near 0.3 % of the radius (1e8 Pa gives about 5 %); the time step scales
  /// as 1/sqrt(young): stiffness is the speed-accuracy knob.
  double young = 5e9;
  double poisson = 0.25;       // -
  double friction = 0.5;       // Coulomb coefficient mu = tan(phi), -
  double restitution = 0.5;    // normal coefficient of restitution of a binary collision, (0, 1]
  double local_damping = 0.0;  // Cundall non-viscous damping fraction, [0, 1)
  /// Normal viscous damping as a fraction of critical, zeta = c / (2 sqrt(m* k_n)). Negative
  /// (the default): derived from `restitution` exactly (see contact_law.hpp).
  double damping_ratio = -1.0;
  /// Rolling resistance coefficient mu_r (dimensionless, >= 0; 0, the default: off): the
  /// rolling torque is capped at mu_r R_r F_e (see RollingResistance in contact_law.hpp).
  double rolling_friction = 0.0;
  /// Viscous damping of the elastic rolling spring as a fraction of critical, >= 0 (Ai et al.
  /// 2011 use 0.3); only active while rolling_friction > 0.
  double rolling_damping = 0.3;

  /// Throws std::invalid_argument naming the first parameter out of range.
  void validate() const;

  double shear_modulus() const { return young / (2.0 * (1.0 + poisson)); }
  double effective_young() const { return young / (2.0 * (1.0 - poisson * poisson)); }
  double effective_shear() const { return shear_modulus() / (2.0 * (2.0 - poisson)); }
  /// Rayleigh wave time of a sphere of radius r (s).
  double rayleigh_time(double radius) const;
  /// zeta used by the damping sub-model: damping_ratio if set, else from restitution.
  double resolved_damping_ratio() const;

  std::string repr() const;
};

}  // namespace polyell
