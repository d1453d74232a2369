// SPDX-License-Identifier: MIT
#include "shape/poly_ellipsoid.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace polyell {

namespace {

constexpr double kPi = 3.14159265358979323846;
const char* kAxisNames[6] = {"x+", "x-", "y+", "y-", "z+", "z-"};

// Semi-axis of the octant on the side of sign(v) along `axis` (by index, not a branch: the
// sign is unpredictable from call to call).
inline double side(const std::array<double, 6>& a, int axis, double v) {
  return a[2 * axis + !(v >= 0.0)];
}

}  // namespace

const char* to_string(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::Sphere:
      return "sphere";
    case ShapeKind::Ellipsoid:
      return "ellipsoid";
    case ShapeKind::PolyEllipsoid:
      return "poly-ellipsoid";
  }
  return "unknown";
}

double Curvature::gaussian_radius() const { return std::sqrt(rho_min * rho_max); }

void validate_semi_axes(const std::array<double, 6>& a) {
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(a[i]) || a[i] <= 0.0) {
      std::ostringstream msg;
      msg << "semi-axis " << kAxisNames[i] << " must be finite and > 0, got " << a[i];
      throw std::invalid_argument(msg.str());
    }
  }
}

void validate_finite(const Vec3& v, const char* name) {
  if (!is_finite(v)) {
    std::ostringstream msg;
    msg << name << " must be finite, got (" << v.x << ", " << v.y << ", " << v.z << ")";
    throw std::invalid_argument(msg.str());
  }
}

Quat validated_orientation(const Quat& q, const char* name) {
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-12) {
    std::ostringstream msg;
    msg << name << " must be a finite non-zero quaternion (w, x, y, z), got (" << q.w << ", "
        << q.x << ", " << q.y << ", " << q.z << ")";
    throw std::invalid_argument(msg.str());
  }
  return q.normalized();
}

PolyEllipsoid PolyEllipsoid::sphere(double radius) {
  return PolyEllipsoid({radius, radius, radius, radius, radius, radius});
}

PolyEllipsoid::PolyEllipsoid(const std::array<double, 6>& semi_axes) : a_(semi_axes) {
  validate_semi_axes(a_);
  const double xp = a_[0], xn = a_[1], yp = a_[2], yn = a_[3], zp = a_[4], zn = a_[5];
  const bool paired = xp == xn && yp == yn && zp == zn;
  kind_ = paired && xp == yp && yp == zp ? ShapeKind::Sphere
          : paired                       ? ShapeKind::Ellipsoid
                                         : ShapeKind::PolyEllipsoid;
  max_axis_ = *std::max_element(a_.begin(), a_.end());
  min_axis_ = *std::min_element(a_.begin(), a_.end());

  const double sx = xp + xn, sy = yp + yn, sz = zp + zn;
  volume_ = kPi / 6.0 * sx * sy * sz;
  // First moments about the origin -> centroid.
  const double dx2 = xp * xp - xn * xn, dy2 = yp * yp - yn * yn, dz2 = zp * zp - zn * zn;
  centroid_ = {0.375 * (xp - xn), 0.375 * (yp - yn), 0.375 * (zp - zn)};
  // Second moments about the origin.
  const double cx3 = xp * xp * xp + xn * xn * xn, cy3 = yp * yp * yp + yn * yn * yn,
               cz3 = zp * zp * zp + zn * zn * zn;
  const double mxx = kPi / 30.0 * cx3 * sy * sz;
  const double myy = kPi / 30.0 * cy3 * sx * sz;
  const double mzz = kPi / 30.0 * cz3 * sx * sy;
  const double mxy = dx2 * dy2 * sz / 15.0;
  const double mxz = dx2 * dz2 * sy / 15.0;
  const double myz = dy2 * dz2 * sx / 15.0;
  // Inertia about the origin, then shifted to the centroid (parallel-axis theorem).
  Mat3 io;
  io(0, 0) = myy + mzz;
  io(1, 1) = mxx + mzz;
  io(2, 2) = mxx + myy;
  io(0, 1) = io(1, 0) = -mxy;
  io(0, 2) = io(2, 0) = -mxz;
  io(1, 2) = io(2, 1) = -myz;
  const Vec3& c = centroid_;
  inertia_ = io - (Mat3::identity() * norm2(c) - outer(c, c)) * volume_;
  const SymEigen3 eig = sym_eigen3(inertia_);
  principal_moments_ = eig.values;
  principal_axes_ = eig.vectors;
}

double PolyEllipsoid::equivalent_radius() const { return std::cbrt(volume_ * 3.0 / (4.0 * kPi)); }

double PolyEllipsoid::implicit(const Vec3& p) const {
  const double ux = p.x / side(a_, 0, p.x), uy = p.y / side(a_, 1, p.y), uz = p.z / side(a_, 2, p.z);
  return ux * ux + uy * uy + uz * uz - 1.0;
}

Vec3 PolyEllipsoid::support(const Vec3& d) const {
  const double ax = side(a_, 0, d.x), ay = side(a_, 1, d.y), az = side(a_, 2, d.z);
  const Vec3 md{ax * ax * d.x, ay * ay * d.y, az * az * d.z};
  const double h = std::sqrt(dot(md, d));
  return md / h;
}

Vec3 PolyEllipsoid::normal_at(const Vec3& p) const {
  const double ax = side(a_, 0, p.x), ay = side(a_, 1, p.y), az = side(a_, 2, p.z);
  return normalized(Vec3{p.x / (ax * ax), p.y / (ay * ay), p.z / (az * az)});
}

Vec3 PolyEllipsoid::project_radially(const Vec3& p) const {
  const double f = implicit(p) + 1.0;  // (|p| scaled)^2
  return p / std::sqrt(f);
}

Curvature PolyEllipsoid::curvature_for_normal(const Vec3& n_in) const {
  const Vec3 n = normalized(n_in);
  const double ax = side(a_, 0, n.x), ay = side(a_, 1, n.y), az = side(a_, 2, n.z);
  const Vec3 m2{ax * ax, ay * ay, az * az};
  const Vec3 mn{m2.x * n.x, m2.y * n.y, m2.z * n.z};
  const double h = std::sqrt(dot(mn, n));
  Vec3 t1, t2;
  orthonormal_basis(n, t1, t2);
  // Tangent block of H = M/h - (Mn)(Mn)^T/h^3.
  auto hq = [&](const Vec3& u, const Vec3& v) {
    return (m2.x * u.x * v.x + m2.y * u.y * v.y + m2.z * u.z * v.z) / h -
           dot(mn, u) * dot(mn, v) / (h * h * h);
  };
  const double h11 = hq(t1, t1), h12 = hq(t1, t2), h22 = hq(t2, t2);
  const double mean = 0.5 * (h11 + h22);
  const double dev = std::sqrt(0.25 * (h11 - h22) * (h11 - h22) + h12 * h12);
  Curvature c;
  c.rho_min = mean - dev;
  c.rho_max = mean + dev;
  // Eigenvector of the 2x2 block for rho_max.
  double ex = h12, ey = c.rho_max - h11;
  if (std::fabs(ex) + std::fabs(ey) < 1e-300) {
    ex = (h11 >= h22) ? 1.0 : 0.0;
    ey = 1.0 - ex;
  }
  c.dir_max = normalized(t1 * ex + t2 * ey);
  c.dir_min = cross(n, c.dir_max);
  return c;
}

Curvature PolyEllipsoid::curvature_at(const Vec3& p) const {
  return curvature_for_normal(normal_at(project_radially(p)));
}

Aabb PolyEllipsoid::aabb(const Vec3& origin, const Quat& orientation) const {
  return aabb(origin, orientation.to_matrix());
}

Aabb PolyEllipsoid::aabb(const Vec3& origin, const Mat3& r) const {
  Aabb box;
  for (int k = 0; k < 3; ++k) {
    // World axis e_k in the shape frame is row k of R.
    const Vec3 e{r(k, 0), r(k, 1), r(k, 2)};
    box.hi[k] = origin[k] + support_value(e);
    box.lo[k] = origin[k] - support_value(-e);
  }
  return box;
}

}  // namespace polyell
