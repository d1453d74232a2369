// SPDX-License-Identifier: MIT
// BodyStore: the bodies' constants from their shapes, and the leap-frog integrator
// (Cundall & Strack 1979; free rotation in the principal frame, rigid_rotation.hpp).
#include "dem/body_store.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "base/parallel.hpp"
#include "dem/rigid_rotation.hpp"

namespace polyell {

void BodyStore::init(std::vector<PolyEllipsoid> shapes, const Material& material,
                     const std::vector<Vec3>& centroids, const std::vector<Quat>& orientations) {
  shape = std::move(shapes);
  const std::size_t n = shape.size();
  mass.resize(n);
  inv_mass.resize(n);
  bound.resize(n);
  sweep_radius.resize(n);
  inv_inertia.resize(n);
  centroid_local.resize(n);
  principal_in_shape.resize(n);
  isotropic.resize(n);
  sphere.resize(n);
  blocked.assign(n, 0);
  pos.resize(n);
  for (std::size_t k = 0; k < n; ++k) pos[k] = centroids[user_of[k]];
  vel.assign(n, Vec3{});
  ang_mom.assign(n, Vec3{});
  q_principal.resize(n);
  q_shape.resize(n);
  origin.resize(n);
  omega_half.assign(n, Vec3{});
  sweep.assign(n, 0.0);
  travel.assign(n, 0.0);
  resultant.assign(n, Vec3{});
  force.assign(n, Vec3{});
  torque.assign(n, Vec3{});
  local_work.assign(n, 0.0);
  local_force.assign(n, Vec3{});
  local_torque.assign(n, Vec3{});
  for (std::size_t i = 0; i < n; ++i) {
    const PolyEllipsoid& s = shape[i];
    mass[i] = s.volume() * material.density;
    inv_mass[i] = 1.0 / mass[i];
    const Vec3 moments = s.principal_moments() * material.density;
    inv_inertia[i] = {1.0 / moments.x, 1.0 / moments.y, 1.0 / moments.z};
    isotropic[i] = (moments.z - moments.x) <= 1e-12 * moments.z;
    const Vec3& c = s.centroid();
    sphere[i] =
        isotropic[i] && s.kind() == ShapeKind::Sphere && c.x == 0.0 && c.y == 0.0 && c.z == 0.0;
    centroid_local[i] = s.centroid();
    principal_in_shape[i] = Quat::from_matrix(s.principal_axes());
    bound[i] = s.bounding_radius();
    // Rotation about the centroid moves the surface by at most this per radian (0: sphere).
    sweep_radius[i] =
        s.kind() == ShapeKind::Sphere ? 0.0 : s.bounding_radius() + norm(s.centroid());
    const Quat q = orientations[user_of[i]];
    q_shape[i] = q;
    q_principal[i] = (q * principal_in_shape[i]).normalized();
  }
  spheres_only = std::all_of(sphere.begin(), sphere.end(), [](unsigned char s) { return s != 0; });
}

Vec3 BodyStore::angular_velocity(std::size_t i, double dt) const {
  if (blocked[i]) return {};
  return polyell::angular_velocity(q_principal[i], angular_momentum(i, dt), inv_inertia[i]);
}

double BodyStore::integrate(double dt, int threads) {
  const long n = static_cast<long>(size());
  double max_sweep = 0.0;
#ifdef _OPENMP
// clang-format off
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1) \
    reduction(max : max_sweep)
// clang-format on
#endif
  for (long i = 0; i < n; ++i) {
    const Vec3 a = force[i] * inv_mass[i];
    vel[i] += a * dt;
    pos[i] += vel[i] * dt;
    Vec3 w_half;
    if (blocked[i]) {
      ang_mom[i] = Vec3{};
    } else {
      const Vec3& inv_i = inv_inertia[i];
      ang_mom[i] += torque[i] * dt;
      free_rotation(q_principal[i], ang_mom[i], inv_i, dt, isotropic[i]);
      w_half = isotropic[i] ? ang_mom[i] * inv_i.x
                            : polyell::angular_velocity(q_principal[i], ang_mom[i], inv_i);
    }
    omega_half[i] = w_half;
    if (spheres_only)
      origin[i] = pos[i];  // centroid at the origin; q_shape not kept
    else
      update_derived(std::size_t(i));
    double moved = norm(vel[i]);
    if (sweep_radius[i] > 0.0) moved += sweep_radius[i] * norm(w_half);
    moved *= dt;
    sweep[i] += moved;
    travel[i] += moved;
    max_sweep = std::max(max_sweep, sweep[i]);
  }
  return max_sweep;
}

}  // namespace polyell
