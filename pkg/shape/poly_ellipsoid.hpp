// SPDX-License-Identifier: MIT
// Poly-ellipsoid particle shape. Reference: Peters, Hopkins, Kala, Wahl, "A poly-ellipsoid
// particle for non-spherical discrete element method", Eng. Computations 26 (2009) 645-657.
//
// Eight ellipsoid octants meet on the principal planes of the shape frame, whose origin is
// where they meet. Semi-axes a = (x+, x-, y+, y-, z+, z-); in the octant of signs s the
// surface is  sum_k (p_k / a_k(s_k))^2 = 1.  Closed forms used (unit density, S_k = a_k+ + a_k-):
//   volume          V = pi/6 * Sx*Sy*Sz
//   first moment    int x dV = pi/16 * (x+^2 - x-^2) * Sy*Sz      -> centroid_x = 3/8 (x+ - x-)
//   second moment   int x^2 dV = pi/30 * (x+^3 + x-^3) * Sy*Sz
//   product         int xy dV = 1/15 * (x+^2 - x-^2)(y+^2 - y-^2) * Sz
//   support         h(d) = sqrt(sum_k a_k(sign d_k)^2 d_k^2),  s(d) = grad h = M d / h,
//                   M = diag(a_k(sign d_k)^2)  (the octant is the one whose signs match d;
//                   h is C^1 because a_k^2 d_k^2 has zero slope at d_k = 0)
//   support Hessian H(d) = M/h - (M d)(M d)^T / h^3 ; on the tangent plane of unit d its
//                   eigenvalues are the principal radii of curvature at s(d).
#pragma once

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "base/math3.hpp"

namespace polyell {

/// Which exact path a shape takes: spheres and ellipsoids have cheaper closed forms.
enum class ShapeKind { Sphere, Ellipsoid, PolyEllipsoid };

const char* to_string(ShapeKind kind);

/// Principal radii of curvature (rho_min <= rho_max) at a surface point and their directions.
struct Curvature {
  double rho_min = 0.0, rho_max = 0.0;  // m
  Vec3 dir_min, dir_max;                // unit tangents, same frame as the query
  /// Radius of the sphere with the same Gaussian curvature: sqrt(rho_min * rho_max).
  double gaussian_radius() const;
};

/// World-frame axis-aligned bounding box.
struct Aabb {
  Vec3 lo, hi;
};

class PolyEllipsoid {
 public:
  /// semi_axes = (x+, x-, y+, y-, z+, z-) in metres; each finite and > 0, else
  /// std::invalid_argument naming the offending value.
  explicit PolyEllipsoid(const std::array<double, 6>& semi_axes);

  /// A sphere of radius r.
  static PolyEllipsoid sphere(double radius);

  const std::array<double, 6>& semi_axes() const { return a_; }
  /// Semi-axis along `axis` (0..2) on its positive (true) or negative side.
  double semi_axis(int axis, bool positive) const { return a_[2 * axis + (positive ? 0 : 1)]; }
  ShapeKind kind() const { return kind_; }

  double volume() const { return volume_; }
  /// Radius of the sphere of equal volume.
  double equivalent_radius() const;
  /// Centroid in the shape frame (zero when opposite semi-axes are equal).
  const Vec3& centroid() const { return centroid_; }
  /// Inertia tensor about the centroid, shape frame, unit density (kg m^2 per kg/m^3).
  const Mat3& inertia() const { return inertia_; }
  /// Principal moments (ascending) and axes (columns, shape frame, det = +1).
  const Vec3& principal_moments() const { return principal_moments_; }
  const Mat3& principal_axes() const { return principal_axes_; }
  double max_semi_axis() const { return max_axis_; }
  double min_semi_axis() const { return min_axis_; }

  /// Implicit function sum (p_k/a_k)^2 - 1 (shape frame): < 0 inside, 0 on the surface.
  double implicit(const Vec3& p) const;
  bool contains(const Vec3& p) const { return implicit(p) <= 0.0; }

  /// Support point in direction d (shape frame, any non-zero length).
  Vec3 support(const Vec3& d) const;
  /// Support function h(d) = max_{p in shape} d . p for unit d (inline: both engines' boxes and
  /// separation certificates evaluate it per pair and step).
  double support_value(const Vec3& d) const {
    const double ax = a_[0 + !(d.x >= 0.0)], ay = a_[2 + !(d.y >= 0.0)], az = a_[4 + !(d.z >= 0.0)];
    return std::sqrt(ax * ax * d.x * d.x + ay * ay * d.y * d.y + az * az * d.z * d.z);
  }
  /// Outward unit normal at a surface point p (shape frame).
  Vec3 normal_at(const Vec3& p) const;
  /// Point on the surface where the outward normal is n (same as support(n)).
  Vec3 point_with_normal(const Vec3& n) const { return support(n); }
  /// Principal radii of curvature at the surface point whose outward normal is unit n.
  Curvature curvature_for_normal(const Vec3& n) const;
  /// Principal radii of curvature at surface point p (projected radially onto the surface
  /// first if it is not exactly on it).
  Curvature curvature_at(const Vec3& p) const;
  /// Radially project p != 0 onto the surface (same direction from the origin).
  Vec3 project_radially(const Vec3& p) const;

  /// Bounding sphere radius about the shape-frame origin (exact: max semi-axis).
  double bounding_radius() const { return max_axis_; }
  /// Exact world AABB for the pose (origin position, orientation shape -> world).
  Aabb aabb(const Vec3& origin, const Quat& orientation) const;
  /// The same box for the orientation given as a rotation matrix (shape -> world).
  Aabb aabb(const Vec3& origin, const Mat3& rotation) const;

 private:
  std::array<double, 6> a_;
  ShapeKind kind_;
  double volume_;
  Vec3 centroid_;
  Mat3 inertia_;
  Vec3 principal_moments_;
  Mat3 principal_axes_;
  double max_axis_, min_axis_;
};

/// Validate semi-axes; throws std::invalid_argument naming the first bad one.
void validate_semi_axes(const std::array<double, 6>& semi_axes);
/// Validate a quaternion (finite, non-zero norm) and return it normalised; throws otherwise.
Quat validated_orientation(const Quat& q, const char* name);
/// Validate a finite vector; throws std::invalid_argument naming it.
void validate_finite(const Vec3& v, const char* name);

}  // namespace polyell
