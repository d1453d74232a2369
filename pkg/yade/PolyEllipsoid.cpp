// SPDX-License-Identifier: MIT
#include "PolyEllipsoid.hpp"

#include <core/Scene.hpp>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <vector>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "yade/convert.hpp"

namespace yade {

using polyell::ContactResult;
using polyell::Mat3;
using polyell::Vec3;
using polyell::yade_bridge::toEigen;
using polyell::yade_bridge::toPolyell;

namespace {

	Real sq(Real x) { return x * x; }

	// A Gaussian radius is > 0 on a smooth convex surface; keep Hertz finite where rounding
	// makes it vanish (as polyell's engine does).
	Real radiusFloor(const PolyEllipsoid& s) { return 1e-6 * s.core.min_semi_axis(); }

	// The particle (body 2) against the plane through `point` with unit normal `n` towards it
	// (body 1, a wall or a facet's plane): polyell's wall_contact with the roles swapped, so the
	// normal points from the plane to the particle, point_a is on the plane and radius_b is the
	// particle's.
	ContactResult planeContact(const PolyEllipsoid& b, const Vec3& ob, const Mat3& rb, const Vec3& point, const Vec3& n)
	{
		ContactResult r = polyell::wall_contact(b.core, ob, rb, point, n);
		r.normal        = n;
		std::swap(r.point_a, r.point_b);
		std::swap(r.radius_a, r.radius_b);
		return r;
	}

} // namespace

PolyEllipsoid::~PolyEllipsoid() { }

void PolyEllipsoid::postLoad(PolyEllipsoid&)
{
	std::array<double, 6> a;
	for (int i = 0; i < 6; ++i)
		a[i] = semiAxes[i];
	try {
		core = polyell::PolyEllipsoid(a);
	} catch (const std::invalid_argument& e) {
		throw std::invalid_argument(std::string("PolyEllipsoid.semiAxes: ") + e.what());
	}
	volume   = core.volume();
	centroid = toEigen(core.centroid());
	Matrix3r p;
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			p(i, j) = core.principal_axes()(i, j);
	principalOri     = Quaternionr(p).normalized();
	principalInertia = toEigen(core.principal_moments());
	boundingRadius   = centroid.norm() + core.max_semi_axis();
	equivalentRadius = core.equivalent_radius();
}

Mat3 PolyEllipsoid::shapeRotation(const Quaternionr& ori) const { return toPolyell((ori * principalOri.conjugate()).toRotationMatrix()); }

Vec3 PolyEllipsoid::octantOrigin(const Vector3r& pos, const Mat3& rot) const { return toPolyell(pos) - rot * core.centroid(); }

void PolyEllipsoid::pose(const State& st, PolyEllipsoidPose& out) const
{
	out.pos    = st.pos;
	out.ori    = st.ori;
	out.rot    = toPolyell(Quaternionr(st.ori * principalOri.conjugate())).to_matrix();
	out.origin = octantOrigin(st.pos, out.rot);
}

namespace {

	// The poses of a scene's PolyEllipsoid bodies at one step, shared by the geometry functors
	// (one table: a step runs one interaction loop at a time). Refreshed by the first functor
	// call of a step, under the mutex, for every body; the same pass asks the collider for a new
	// sort when a body has turned beyond its box's allowance (isolated bodies included). Lookups
	// check that the entry was made from the State they are given, so a stale or missing entry
	// is never used.
	class PoseTable {
	public:
		const PolyEllipsoidPose* find(Scene* scene, Body::id_t id, const State& st)
		{
			if (iter.load(std::memory_order_acquire) != scene->iter || owner.load(std::memory_order_acquire) != scene) refresh(scene);
			if (id < 0 || size_t(id) >= poses.size() || !valid[id]) return nullptr;
			const PolyEllipsoidPose& p = poses[id];
			return p.pos == st.pos && p.ori.coeffs() == st.ori.coeffs() ? &p : nullptr;
		}

	private:
		void refresh(Scene* scene)
		{
			std::lock_guard<std::mutex> lock(mutex);
			if (iter.load(std::memory_order_relaxed) == scene->iter && owner.load(std::memory_order_relaxed) == scene) return;
			const size_t n = scene->bodies->size();
			poses.resize(n);
			valid.assign(n, 0);
			bool turned = false;
			for (const auto& b : *scene->bodies) {
				if (!b || !b->shape || b->shape->getClassIndex() != PolyEllipsoid::getClassIndexStatic()) continue;
				static_cast<const PolyEllipsoid&>(*b->shape).pose(*b->state, poses[b->id]);
				valid[b->id] = 1;
				if (b->bound && b->bound->getClassIndex() == PolyEllipsoidAabb::getClassIndexStatic()) {
					const auto& box = static_cast<const PolyEllipsoidAabb&>(*b->bound);
					turned          = turned || std::abs(b->state->ori.dot(box.refOri)) < box.cosHalfAllowance;
				}
			}
			if (turned) scene->doSort = true;
			owner.store(scene, std::memory_order_release);
			iter.store(scene->iter, std::memory_order_release);
		}

		std::vector<PolyEllipsoidPose> poses;
		std::vector<char>              valid;
		std::atomic<long>              iter { -1 };
		std::atomic<const Scene*>      owner { nullptr };
		std::mutex                     mutex;
	};

	PoseTable& poseTable()
	{
		static PoseTable table;
		return table;
	}

} // namespace

bool polyellParticle(const Body& b, std::array<double, 6>& semi, Vec3& centroid, polyell::Quat& q)
{
	if (!b.shape || !b.isDynamic()) return false;
	centroid = toPolyell(b.state->pos);
	if (b.shape->getClassIndex() == PolyEllipsoid::getClassIndexStatic()) {
		const auto& s = static_cast<const PolyEllipsoid&>(*b.shape);
		semi          = s.core.semi_axes();
		q             = toPolyell(Quaternionr(b.state->ori * s.principalOri.conjugate()));
		return true;
	}
	if (b.shape->getClassIndex() == Sphere::getClassIndexStatic()) {
		semi.fill(static_cast<const Sphere&>(*b.shape).radius);
		q = toPolyell(b.state->ori);
		return true;
	}
	return false;
}

void setPolyellPose(Body& b, const Vec3& centroid, const polyell::Quat& q)
{
	const Quaternionr qs(q.w, q.x, q.y, q.z);
	b.state->pos = toEigen(centroid);
	b.state->ori = b.shape->getClassIndex() == PolyEllipsoid::getClassIndexStatic()
	        ? Quaternionr(qs * static_cast<const PolyEllipsoid&>(*b.shape).principalOri).normalized()
	        : qs;
}

boost::python::object toPyBytes(const std::string& bytes)
{
	return boost::python::object(boost::python::handle<>(PyBytes_FromStringAndSize(bytes.data(), Py_ssize_t(bytes.size()))));
}

std::string fromPyBytes(const boost::python::object& bytes)
{
	char*      data = nullptr;
	Py_ssize_t size = 0;
	if (PyBytes_AsStringAndSize(bytes.ptr(), &data, &size) != 0) boost::python::throw_error_already_set();
	return std::string(data, size_t(size));
}

Body& polyellBody(Body::id_t id, Scene* scene, const char* engine)
{
	const shared_ptr<Body>& b = Body::byId(id, scene);
	if (!b || !b->shape || !b->state)
		throw std::runtime_error(std::string(engine) + ": body " + std::to_string(id)
		                         + " was erased from O.bodies; call reset() to go on with the bodies that remain");
	return *b;
}

PolyEllipsoidAabb::~PolyEllipsoidAabb() { }

void Bo1_PolyEllipsoid_Aabb::go(const shared_ptr<Shape>& cm, shared_ptr<Bound>& bv, const Se3r& se3, const Body* body)
{
	const auto& pe = static_cast<const PolyEllipsoid&>(*cm);
	if (!bv || bv->getClassIndex() != PolyEllipsoidAabb::getClassIndexStatic()) bv = shared_ptr<Bound>(new PolyEllipsoidAabb);
	auto&           box = static_cast<PolyEllipsoidAabb&>(*bv);
	const Vector3r& pos = se3.position;
	if (scene->isPeriodic && scene->cell->hasShear()) {
		// The box is taken in sheared coordinates: that of the bounding sphere, enlarged as
		// Bo1_Sphere_Aabb does, holds the particle for any orientation.
		const Real     r = pe.boundingRadius;
		const Vector3r cosines(scene->cell->getCos());
		Vector3r       half(r, r, r);
		for (int i = 0; i < 3; ++i) {
			const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
			half[i1] += 0.5 * r * (1 / cosines[i] - 1);
			half[i2] += 0.5 * r * (1 / cosines[i] - 1);
		}
		const Vector3r centre = scene->cell->unshearPt(pos);
		box.min               = centre - half;
		box.max               = centre + half;
		box.refOri            = se3.orientation;
		box.cosHalfAllowance  = -1;
		return;
	}
	if (body && body->intrs.empty() && body->state->angVel.squaredNorm() > 0) {
		// A turning body with no interaction is checked by no geometry functor (in a scene
		// without interactions none runs): its box is the bounding sphere's, which holds it in
		// any orientation, until an interaction appears. (A body at rest starts turning only
		// through a contact, i.e. an interaction, or a torque applied by the user.)
		const Vector3r centre = scene->isPeriodic ? Vector3r(scene->cell->unshearPt(pos)) : pos;
		box.min               = centre - Vector3r::Constant(pe.boundingRadius);
		box.max               = centre + Vector3r::Constant(pe.boundingRadius);
		box.refOri            = se3.orientation;
		box.cosHalfAllowance  = -1;
		return;
	}
	const Mat3           r  = pe.shapeRotation(se3.orientation);
	const polyell::Aabb  a  = pe.core.aabb(pe.octantOrigin(pos, r), r);
	const Real           pad = pe.boundingRadius * rotationAllowance; // chord 2 R sin(t/2) <= R t
	const Vector3r       shift = scene->isPeriodic ? Vector3r(scene->cell->unshearPt(pos) - pos) : Vector3r::Zero();
	box.min                     = toEigen(a.lo) + shift - Vector3r::Constant(pad);
	box.max                     = toEigen(a.hi) + shift + Vector3r::Constant(pad);
	box.refOri                  = se3.orientation;
	box.cosHalfAllowance        = std::cos(0.5 * rotationAllowance);
}

PolyEllipsoidGeom::~PolyEllipsoidGeom() { }

PolyEllipsoidIgBase::~PolyEllipsoidIgBase() { }

PolyEllipsoidGeom* PolyEllipsoidIgBase::geomOf(const shared_ptr<Interaction>& c)
{
	if (!c->geom) c->geom = shared_ptr<IGeom>(new PolyEllipsoidGeom);
	return static_cast<PolyEllipsoidGeom*>(c->geom.get());
}

polyell::ContactOptions PolyEllipsoidIgBase::kernelOptions() const
{
	polyell::ContactOptions o;
	o.tolerance   = kernelTolerance;
	o.cold_starts = coldStarts;
	o.curvature   = true;
	return o;
}

const PolyEllipsoidPose& PolyEllipsoidIgBase::pose(Body::id_t id, const State& st, const PolyEllipsoid& s, PolyEllipsoidPose& scratch) const
{
	if (const PolyEllipsoidPose* p = poseTable().find(scene, id, st)) return *p;
	s.pose(st, scratch);
	return scratch;
}

void PolyEllipsoidIgBase::finish(
        PolyEllipsoidGeom&             g,
        const ContactResult&           r,
        Real                           radius1,
        Real                           radius2,
        const State&                   st1,
        const State&                   st2,
        const Vector3r&                shift2,
        const shared_ptr<Interaction>& c) const
{
	g.contactPoint     = toEigen((r.point_a + r.point_b) * 0.5);
	g.penetrationDepth = r.depth;
	g.radius1          = radius1;
	g.radius2          = radius2;
	g.separation       = r.depth > 0 ? 0 : -r.depth;
	g.converged        = r.status != polyell::ContactStatus::NotConverged;
	g.kernelIterations = r.iterations;
	// Non-spherical bodies: the relative velocity at the contact point, not the sphere formula.
	g.precompute(st1, st2, scene, c, toEigen(r.normal), /*isNew*/ !c->isReal(), shift2, /*avoidGranularRatcheting*/ false);
}

// ------------------------------------------------------------------ PolyEllipsoid + PolyEllipsoid

Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom::~Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom() { }

bool Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom::go(
        const shared_ptr<Shape>&       s1,
        const shared_ptr<Shape>&       s2,
        const State&                   st1,
        const State&                   st2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	const auto& a = static_cast<const PolyEllipsoid&>(*s1);
	const auto& b = static_cast<const PolyEllipsoid&>(*s2);
	const bool probe = !c->isReal() && !force; // a potential interaction: no geometry unless touching
	if (probe && (st2.pos + shift2 - st1.pos).squaredNorm() > sq(a.boundingRadius + b.boundingRadius)) return false;
	PolyEllipsoidPose        scratch1, scratch2;
	const PolyEllipsoidPose& pa = pose(c->getId1(), st1, a, scratch1);
	const PolyEllipsoidPose& pb = pose(c->getId2(), st2, b, scratch2);
	const Mat3&              ra = pa.rot;
	const Mat3&              rb = pb.rot;
	const Vec3               oa = pa.origin, ob = pb.origin + toPolyell(shift2);
	PolyEllipsoidGeom*    g     = geomOf(c);
	polyell::ContactCache cache = g->cache();
	if (probe && cache.valid) {
		// Certificate: any n with h_a(n) + h_b(-n) < 0 separates the pair; the last normal
		// usually still does (two support evaluations instead of a Newton solve).
		const Real gap = polyell::plane_gap(a.core, ra, b.core, rb, cache.normal, ob - oa);
		if (gap < 0) {
			g->separation       = -gap; // a lower bound of the distance
			g->kernelIterations = 0;
			return false;
		}
	}
	const ContactResult r = polyell::contact(a.core, oa, ra, b.core, ob, rb, &cache, kernelOptions());
	g->setCache(cache);
	if (probe && !(r.depth > 0)) {
		g->separation       = -r.depth;
		g->kernelIterations = r.iterations;
		return false;
	}
	finish(*g, r, std::max(r.radius_a, radiusFloor(a)), std::max(r.radius_b, radiusFloor(b)), st1, st2, shift2, c);
	return true;
}

bool Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom::goReverse(
        const shared_ptr<Shape>&       s1,
        const shared_ptr<Shape>&       s2,
        const State&                   st1,
        const State&                   st2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	return go(s2, s1, st2, st1, -shift2, force, c);
}

// ------------------------------------------------------------------ Sphere + PolyEllipsoid

Ig2_Sphere_PolyEllipsoid_ScGeom::~Ig2_Sphere_PolyEllipsoid_ScGeom() { }

bool Ig2_Sphere_PolyEllipsoid_ScGeom::go(
        const shared_ptr<Shape>&       s1,
        const shared_ptr<Shape>&       s2,
        const State&                   st1,
        const State&                   st2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	const Real  radius = static_cast<const Sphere&>(*s1).radius;
	const auto& b      = static_cast<const PolyEllipsoid&>(*s2);
	const bool probe = !c->isReal() && !force;
	if (probe && (st2.pos + shift2 - st1.pos).squaredNorm() > sq(radius + b.boundingRadius)) return false;
	PolyEllipsoidPose        scratch;
	const PolyEllipsoidPose& pb     = pose(c->getId2(), st2, b, scratch);
	const Mat3&              rb     = pb.rot;
	const Vec3               ob     = pb.origin + toPolyell(shift2);
	const Vec3 centre = toPolyell(st1.pos);
	// The kernel is asked with the poly-ellipsoid first (normal body 2 -> 1); the geometry keeps
	// body 1 -> 2.
	PolyEllipsoidGeom*    g     = geomOf(c);
	polyell::ContactCache cache = g->cache();
	cache.normal                = -cache.normal;
	if (probe && cache.valid) {
		const Vec3& n   = cache.normal;
		const Real  gap = b.core.support_value(rb.transpose_times(n)) + dot(n, ob) + radius - dot(n, centre);
		if (gap < 0) {
			g->separation       = -gap;
			g->kernelIterations = 0;
			return false;
		}
	}
	ContactResult r = polyell::contact_sphere(b.core, ob, rb, radius, centre, &cache, kernelOptions());
	cache.normal    = -cache.normal;
	g->setCache(cache);
	if (probe && !(r.depth > 0)) {
		g->separation       = -r.depth;
		g->kernelIterations = r.iterations;
		return false;
	}
	std::swap(r.point_a, r.point_b);
	r.normal = -r.normal;
	finish(*g, r, radius, std::max(r.radius_a, radiusFloor(b)), st1, st2, shift2, c);
	return true;
}

bool Ig2_Sphere_PolyEllipsoid_ScGeom::goReverse(
        const shared_ptr<Shape>&       s1,
        const shared_ptr<Shape>&       s2,
        const State&                   st1,
        const State&                   st2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	c->swapOrder();
	return go(s2, s1, st2, st1, -shift2, force, c);
}

// ------------------------------------------------------------------ Wall + PolyEllipsoid

Ig2_Wall_PolyEllipsoid_ScGeom::~Ig2_Wall_PolyEllipsoid_ScGeom() { }

bool Ig2_Wall_PolyEllipsoid_ScGeom::go(
        const shared_ptr<Shape>&       s1,
        const shared_ptr<Shape>&       s2,
        const State&                   st1,
        const State&                   st2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	const auto& wall = static_cast<const Wall&>(*s1);
	const auto& b    = static_cast<const PolyEllipsoid&>(*s2);
	const int  ax     = wall.axis;
	const Real height = st2.pos[ax] + shift2[ax] - st1.pos[ax];
	const bool probe  = !c->isReal() && !force;
	if (probe && std::abs(height) > b.boundingRadius) return false;
	Vec3 normal; // out of the wall, towards the particle's side
	normal[ax] = wall.sense == 0 ? (height >= 0 ? 1.0 : -1.0) : (wall.sense > 0 ? 1.0 : -1.0);
	PolyEllipsoidPose        scratch;
	const PolyEllipsoidPose& pb = pose(c->getId2(), st2, b, scratch);
	const Mat3&              rb = pb.rot;
	const Vec3               ob = pb.origin + toPolyell(shift2);
	ContactResult r = planeContact(b, ob, rb, toPolyell(st1.pos), normal);
	if (probe && !(r.depth > 0)) return false;
	const Real radius = std::max(r.radius_b, radiusFloor(b));
	finish(*geomOf(c), r, hertzian ? 1e8 * radius : radius, radius, st1, st2, shift2, c);
	return true;
}

// ------------------------------------------------------------------ Facet + PolyEllipsoid

namespace {

	// The minimum of the particle's signed distance sd along the segment a + t e, t in [0, 1]: sd
	// is convex, its derivative e . grad sd (grad sd = the normal of the point query, body ->
	// point) increases; safeguarded false position (Illinois) on it, each query warm-started from
	// the last. Returns the query at the minimiser (depth = -sd) and the point.
	ContactResult edgeMinimum(
	        const PolyEllipsoid&         b,
	        const Vec3&                  ob,
	        const Mat3&                  rb,
	        const Vec3&                  a,
	        const Vec3&                  e,
	        polyell::ContactCache&       cache,
	        const polyell::ContactOptions& opt,
	        Vec3&                        point)
	{
		auto query = [&](Real t, ContactResult& r) {
			point = a + e * t;
			r     = polyell::contact_sphere(b.core, ob, rb, 0.0, point, &cache, opt);
			return dot(r.normal, e);
		};
		ContactResult lo_r, hi_r, r;
		Real          lo = 0, hi = 1;
		Real          glo = query(lo, lo_r);
		if (glo >= 0) return lo_r; // the vertex a (point is a)
		Real ghi = query(hi, hi_r);
		if (ghi <= 0) return hi_r;
		const Real tol  = 1e-12 * std::sqrt(polyell::norm2(e));
		int        side = 0;
		r               = lo_r;
		for (int it = 0; it < 60 && hi - lo > 1e-12; ++it) {
			const Real t = (lo * ghi - hi * glo) / (ghi - glo);
			const Real g = query(t, r);
			if (std::abs(g) <= tol) break;
			if (g < 0) {
				lo  = t;
				glo = g;
				if (side == -1) ghi *= 0.5;
				side = -1;
			} else {
				hi  = t;
				ghi = g;
				if (side == 1) glo *= 0.5;
				side = 1;
			}
		}
		return r;
	}

} // namespace

Ig2_Facet_PolyEllipsoid_ScGeom::~Ig2_Facet_PolyEllipsoid_ScGeom() { }

const std::array<bool, 3>& Ig2_Facet_PolyEllipsoid_ScGeom::sharedCoplanar(Body::id_t id)
{
	const size_t bodies = scene->bodies->size();
	if (topologyBodies.load(std::memory_order_acquire) != bodies) {
		std::lock_guard<std::mutex> lock(topologyMutex);
		if (topologyBodies.load(std::memory_order_relaxed) != bodies) {
			// Edges sorted by midpoint x, matched within a sliding window: O(E log E).
			struct Edge {
				Body::id_t facet;
				int        index;
				Vector3r   a, b, mid, normal;
				Real       tol;
			};
			std::vector<Edge> edges;
			for (const auto& body : *scene->bodies) {
				if (!body || !body->shape || body->shape->getClassIndex() != Facet::getClassIndexStatic()) continue;
				const auto& f = static_cast<const Facet&>(*body->shape);
				Vector3r    v[3];
				for (int i = 0; i < 3; ++i)
					v[i] = body->state->pos + body->state->ori * f.vertices[i];
				for (int i = 0; i < 3; ++i) {
					const Vector3r& a = v[i];
					const Vector3r& b = v[(i + 1) % 3];
					edges.push_back({ body->id, i, a, b, 0.5 * (a + b), body->state->ori * f.normal, 1e-9 * (b - a).norm() });
				}
			}
			std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.mid[0] < y.mid[0]; });
			coplanarEdges.clear();
			for (const Edge& e : edges)
				coplanarEdges[e.facet] = { false, false, false };
			for (size_t i = 0; i < edges.size(); ++i) {
				for (size_t j = i + 1; j < edges.size() && edges[j].mid[0] - edges[i].mid[0] <= edges[i].tol; ++j) {
					const Edge& x = edges[i];
					const Edge& y = edges[j];
					const Real  tol = std::max(x.tol, y.tol);
					const bool  same = ((x.a - y.a).norm() <= tol && (x.b - y.b).norm() <= tol) || ((x.a - y.b).norm() <= tol && (x.b - y.a).norm() <= tol);
					if (!same || std::abs(x.normal.dot(y.normal)) < 1 - 1e-9) continue;
					coplanarEdges[x.facet][x.index] = true;
					coplanarEdges[y.facet][y.index] = true;
				}
			}
			topologyBodies.store(bodies, std::memory_order_release);
		}
	}
	static const std::array<bool, 3> none { false, false, false };
	const auto                       it = coplanarEdges.find(id);
	return it == coplanarEdges.end() ? none : it->second;
}

bool Ig2_Facet_PolyEllipsoid_ScGeom::go(
        const shared_ptr<Shape>&       s1,
        const shared_ptr<Shape>&       s2,
        const State&                   st1,
        const State&                   st2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	const auto& facet = static_cast<const Facet&>(*s1);
	const auto& b     = static_cast<const PolyEllipsoid&>(*s2);
	const bool probe = !c->isReal() && !force;
	Vec3       v[3];
	for (int i = 0; i < 3; ++i)
		v[i] = toPolyell(Vector3r(st1.pos + st1.ori * facet.vertices[i]));
	Vec3       n     = toPolyell(Vector3r(st1.ori * facet.normal));
	const Vec3 cb    = toPolyell(Vector3r(st2.pos + shift2));
	Real       above = dot(cb - v[0], n);
	if (above < 0) { // two-sided: the particle's centroid picks the side
		n     = -n;
		above = -above;
	}
	if (probe && above > b.boundingRadius) return false;
	PolyEllipsoidPose             scratch;
	const PolyEllipsoidPose&      pb  = pose(c->getId2(), st2, b, scratch);
	const Mat3&                   rb  = pb.rot;
	const Vec3                    ob  = pb.origin + toPolyell(shift2);
	const polyell::ContactOptions opt = kernelOptions();

	// Face: the lowest point below the plane, projected into the triangle.
	const ContactResult face  = planeContact(b, ob, rb, v[0], n);
	const Real          depth = face.depth;
	const Vec3          q     = face.point_a; // on the plane
	Real          outside[3]; // distance of q outside each edge's line, in the plane
	Vec3          edgeOut[3];
	bool          inside = true;
	for (int i = 0; i < 3; ++i) {
		const Vec3& p0 = v[i];
		const Vec3& p1 = v[(i + 1) % 3];
		Vec3        o  = polyell::normalized(polyell::cross(p1 - p0, n));
		if (dot(o, v[(i + 2) % 3] - p0) > 0) o = -o;
		edgeOut[i] = o;
		outside[i] = dot(q - p0, o);
		inside     = inside && outside[i] <= 0;
	}
	PolyEllipsoidGeom* g = nullptr;
	ContactResult      r;
	Real               radius = 0;
	if (inside || !(depth > 0)) {
		if (probe && !(depth > 0)) return false;
		r      = face;
		radius = face.radius_b;
		g      = geomOf(c);
		g->setCache({ n, true });
	} else {
		// Edge or vertex: the deepest point of the boundary on the outer side of q.
		g                           = geomOf(c);
		polyell::ContactCache cache = g->cache();
		cache.normal                = -cache.normal; // point queries: normal body -> facet
		bool found                  = false;
		Real bestDepth              = -std::numeric_limits<Real>::infinity();
		for (int i = 0; i < 3; ++i) {
			if (!(outside[i] > 0)) continue;
			// An edge shared with a coplanar facet (known after FacetTopologyAnalyzer) is that
			// facet's face: touching it here too would count the contact twice.
			if (sharedCoplanar(c->getId1())[i]) continue;
			Vec3                point;
			const ContactResult e = edgeMinimum(b, ob, rb, v[i], v[(i + 1) % 3] - v[i], cache, opt, point);
			if (!(e.depth > bestDepth)) continue;
			bestDepth = e.depth;
			found     = true;
			r         = e;
			r.normal  = -e.normal; // facet -> particle
			r.point_a = point;
			r.point_b = e.point_a;
			radius    = e.radius_a;
		}
		if (!found) { // over a coplanar neighbour: apart from this facet by q's distance outside it
			r        = face;
			r.depth  = -std::max(std::max(outside[0], outside[1]), outside[2]);
			r.status = polyell::ContactStatus::Separated;
			radius   = face.radius_b;
		}
		g->setCache({ r.normal, true });
		if (probe && !(r.depth > 0)) {
			g->separation = -r.depth;
			return false;
		}
	}
	radius = std::max(radius, radiusFloor(b));
	finish(*g, r, hertzian ? 1e8 * radius : radius, radius, st1, st2, shift2, c);
	return true;
}

} // namespace yade

namespace yade {
YADE_PLUGIN((PolyEllipsoid)(PolyEllipsoidAabb)(Bo1_PolyEllipsoid_Aabb)(PolyEllipsoidGeom)(PolyEllipsoidIgBase)(Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom)(
        Ig2_Sphere_PolyEllipsoid_ScGeom)(Ig2_Wall_PolyEllipsoid_ScGeom)(Ig2_Facet_PolyEllipsoid_ScGeom));
} // namespace yade
