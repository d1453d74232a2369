// SPDX-License-Identifier: MIT
// Eigen (YADE) <-> polyell value conversions, the only place the two meet.
#pragma once

#include <lib/base/Math.hpp>

#include "shape/math3.hpp"

namespace polyell::yade_bridge {

inline Vec3 toPolyell(const ::yade::Vector3r& v) { return {v[0], v[1], v[2]}; }
inline ::yade::Vector3r toEigen(const Vec3& v) { return {v.x, v.y, v.z}; }
inline Mat3 toPolyell(const ::yade::Matrix3r& m) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  return r;
}
inline Quat toPolyell(const ::yade::Quaternionr& q) { return {q.w(), q.x(), q.y(), q.z()}; }

}  // namespace polyell::yade_bridge
