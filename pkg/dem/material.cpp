// SPDX-License-Identifier: MIT
#include "dem/material.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "dem/contact_law.hpp"

namespace polyell {

namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void reject(const char* name, double value, const char* rule) {
  std::ostringstream msg;
  msg << "Material." << name << " must be " << rule << ", got " << value;
  throw std::invalid_argument(msg.str());
}

}  // namespace

void Material::validate() const {
  if (!std::isfinite(density) || density <= 0.0) reject("density", density, "finite and > 0 (kg/m^3)");
  if (!std::isfinite(young) || young <= 0.0) reject("young", young, "finite and > 0 (Pa)");
  if (!std::isfinite(poisson) || poisson <= -1.0 || poisson > 0.5)
    reject("poisson", poisson, "in (-1, 0.5]");
  if (!std::isfinite(friction) || friction < 0.0) reject("friction", friction, "finite and >= 0");
  if (!std::isfinite(restitution) || restitution <= 0.0 || restitution > 1.0)
    reject("restitution", restitution, "in (0, 1]");
  if (!std::isfinite(local_damping) || local_damping < 0.0 || local_damping >= 1.0)
    reject("local_damping", local_damping, "in [0, 1)");
  if (!std::isfinite(rolling_friction) || rolling_friction < 0.0)
    reject("rolling_friction", rolling_friction, "finite and >= 0");
  if (!std::isfinite(rolling_damping) || rolling_damping < 0.0)
    reject("rolling_damping", rolling_damping, "finite and >= 0");
  if (std::isnan(damping_ratio) || std::isinf(damping_ratio))
    reject("damping_ratio", damping_ratio, "finite (>= 0, or < 0 to derive it from restitution)");
}

double Material::rayleigh_time(double radius) const {
  return kPi * radius * std::sqrt(density / shear_modulus()) / (0.1631 * poisson + 0.8766);
}

double Material::resolved_damping_ratio() const {
  return damping_ratio >= 0.0 ? damping_ratio : damping_ratio_for_restitution(restitution);
}

std::string Material::repr() const {
  std::ostringstream o;
  o << "Material(density=" << density << ", young=" << young << ", poisson=" << poisson
    << ", friction=" << friction << ", restitution=" << restitution
    << ", local_damping=" << local_damping;
  if (damping_ratio >= 0.0) o << ", damping_ratio=" << damping_ratio;
  if (rolling_friction > 0.0)
    o << ", rolling_friction=" << rolling_friction << ", rolling_damping=" << rolling_damping;
  o << ")";
  return o.str();
}

}  // namespace polyell
