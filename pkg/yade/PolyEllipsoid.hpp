// SPDX-License-Identifier: MIT
// polyell's poly-ellipsoid (Peters et al., Eng. Computations 26 (2009) 645) as a YADE Shape, with
// its bound and geometry functors. Thin adaptors: the geometry is polyell's (pkg/shape,
// pkg/contact: the common-normal contact by Newton on the unit sphere over closed-form supports,
// warm-started from the normal kept in the interaction's geometry).
//
// Frames. YADE's body frame is the principal frame: State.pos = centroid, State.ori = principal
// frame -> world, State.inertia = principal moments. The shape frame (where the octants meet,
// semi-axes (x+, x-, y+, y-, z+, z-) along its axes) is fixed in it:
//   shape -> world rotation   q_s = State.ori * conj(principalOri)
//   octant-frame origin       o   = State.pos - q_s * centroid
// (principalOri: principal frame -> shape frame; centroid: in the shape frame).
#pragma once

#include <array>
#include <atomic>
#include <cmath>
#include <mutex>
#include <unordered_map>

#include <core/Aabb.hpp>
#include <core/Dispatching.hpp>
#include <core/Shape.hpp>
#include <pkg/common/Facet.hpp>
#include <pkg/common/Sphere.hpp>
#include <pkg/common/Wall.hpp>
#include <pkg/dem/ScGeom.hpp>

#include "contact/contact.hpp"
#include "shape/poly_ellipsoid.hpp"

namespace yade {

/// A PolyEllipsoid body's pose in the kernel's terms, for the State (pos, ori) it was made from.
struct PolyEllipsoidPose {
	Vector3r      pos;
	Quaternionr   ori;
	polyell::Mat3 rot;    // shape -> world
	polyell::Vec3 origin; // octant-frame origin, world
};

class PolyEllipsoid : public Shape {
public:
	/// The polyell shape of semiAxes (kernel input), rebuilt by postLoad.
	polyell::PolyEllipsoid core = polyell::PolyEllipsoid::sphere(1.0);
	/// Shape -> world rotation of a body with this shape and State.ori `ori` (file comment).
	polyell::Mat3 shapeRotation(const Quaternionr& ori) const;
	/// Octant-frame origin (world) of a body at State.pos `pos` with shape rotation `rot`.
	polyell::Vec3 octantOrigin(const Vector3r& pos, const polyell::Mat3& rot) const;
	/// Both, for a body in state `st`.
	void pose(const State& st, PolyEllipsoidPose& out) const;
	/// Validates semiAxes (std::invalid_argument, i.e. ValueError, naming the bad one) and derives
	/// the read-only attributes.
	void postLoad(PolyEllipsoid&);
	virtual ~PolyEllipsoid();

	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(PolyEllipsoid,Shape,"Poly-ellipsoid particle (Peters et al. 2009): eight ellipsoid octants meeting on the principal planes of the *shape frame*, whose origin is where they meet, with the six :yref:`semi-axes<PolyEllipsoid.semiAxes>` $(x_+, x_-, y_+, y_-, z_+, z_-)$. Spheres, prolate and oblate ellipsoids, 'carrots' and 'half-domes' are special cases.\n\nThe body frame is YADE's usual one: :yref:`State.pos` is the centroid, :yref:`State.ori` rotates the principal frame to world and :yref:`State.inertia` holds the principal moments (density times :yref:`principalInertia<PolyEllipsoid.principalInertia>`); the shape frame is fixed in it by :yref:`centroid<PolyEllipsoid.centroid>` and :yref:`principalOri<PolyEllipsoid.principalOri>`. ``polyell.yade.body()`` builds such a body from a centroid and a shape-frame orientation (as in polyell's ``packing.csv``) and ``polyell.yade.shape_pose()`` gives them back.",
		((Vector6r,semiAxes,Vector6r::Ones(),Attr::triggerPostLoad,"Semi-axes $(x_+, x_-, y_+, y_-, z_+, z_-)$ along the shape frame's axes [m]; each finite and > 0."))
		((Real,volume,NaN,(Attr::readonly|Attr::noSave),"Volume [m³], $\\pi/6\\,S_x S_y S_z$ with $S_k = a_{k+} + a_{k-}$ (derived)."))
		((Vector3r,centroid,Vector3r::Zero(),(Attr::readonly|Attr::noSave),"Centroid in the shape frame [m]: the offset from where the octants meet to :yref:`State.pos` (zero when opposite semi-axes are equal; derived)."))
		((Quaternionr,principalOri,Quaternionr::Identity(),(Attr::readonly|Attr::noSave),"Rotation principal frame → shape frame (derived). The shape frame's orientation in world is ``State.ori * principalOri.conjugate()``."))
		((Vector3r,principalInertia,Vector3r::Zero(),(Attr::readonly|Attr::noSave),"Principal moments of inertia about the centroid per unit density, ascending [m⁵] (derived): :yref:`State.inertia` = density × this."))
		((Real,boundingRadius,NaN,(Attr::readonly|Attr::noSave),"Radius of a sphere about the centroid that holds the particle, $|c| + \\max a$ [m] (derived)."))
		((Real,equivalentRadius,NaN,(Attr::readonly|Attr::noSave),"Radius of the sphere of equal volume [m] (derived)."))
		,
		/*ctor*/ createIndex(); postLoad(*this);,
		/*py*/
	);
	// clang-format on
	REGISTER_CLASS_INDEX(PolyEllipsoid, Shape);
};
REGISTER_SERIALIZABLE(PolyEllipsoid);

/// A dynamic PolyEllipsoid or Sphere body in polyell's terms: semi-axes, centroid, orientation
/// shape -> world (what polyell's engines take); false for any other body.
bool polyellParticle(const Body& b, std::array<double, 6>& semi, polyell::Vec3& centroid, polyell::Quat& q);
/// The inverse: body b's State.pos = centroid, State.ori = q (x) principalOri (q for a Sphere).
void setPolyellPose(Body& b, const polyell::Vec3& centroid, const polyell::Quat& q);
/// Python bytes of a snapshot, and the bytes of a Python bytes object (TypeError otherwise):
/// the GlobalEngines' saveState() / loadState().
boost::python::object toPyBytes(const std::string& bytes);
std::string           fromPyBytes(const boost::python::object& bytes);
/// Body `id` of a GlobalEngine's particles; std::runtime_error naming it and the engine when it
/// was erased from O.bodies.
Body& polyellBody(Body::id_t id, Scene* scene, const char* engine);

/*! Aabb of a PolyEllipsoid, remembering the orientation it was computed for. */
class PolyEllipsoidAabb : public Aabb {
public:
	virtual ~PolyEllipsoidAabb();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(PolyEllipsoidAabb,Aabb,"The :yref:`Aabb` of a :yref:`PolyEllipsoid`, with the orientation it was computed for: the box is the exact oriented box enlarged for a rotation of up to :yref:`Bo1_PolyEllipsoid_Aabb.rotationAllowance`, and the geometry functors ask the collider for a new one (:yref:`Scene.doSort`) once the body has turned further (checked for every PolyEllipsoid body once per step).",
		((Quaternionr,refOri,Quaternionr::Identity(),Attr::readonly,"State.ori when the box was computed."))
		((Real,cosHalfAllowance,-1,Attr::readonly,"cos(allowance / 2): the body has turned further than the allowance once $|q \\cdot q_{ref}| <$ this (-1: never)."))
		,
		/*ctor*/ createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(PolyEllipsoidAabb, Aabb);
};
REGISTER_SERIALIZABLE(PolyEllipsoidAabb);

class Bo1_PolyEllipsoid_Aabb : public BoundFunctor {
public:
	void go(const shared_ptr<Shape>& cm, shared_ptr<Bound>& bv, const Se3r& se3, const Body*) override;
	FUNCTOR1D(PolyEllipsoid);
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Bo1_PolyEllipsoid_Aabb,BoundFunctor,"Creates/updates the :yref:`PolyEllipsoidAabb` of a :yref:`PolyEllipsoid`: the exact axis-aligned box of the oriented particle, enlarged by :yref:`boundingRadius<PolyEllipsoid.boundingRadius>` × :yref:`rotationAllowance<Bo1_PolyEllipsoid_Aabb.rotationAllowance>` so that it holds the particle turned by up to that angle about its centroid. :yref:`InsertionSortCollider` re-sorts on centroid displacement only (:yref:`InsertionSortCollider.verletDist`); a particle turning further makes the PolyEllipsoid geometry functors request a new sort (they check every PolyEllipsoid body once per step, when they compute the step's poses). A turning body without interactions (which no functor checks: a scene without interactions runs none) gets the box of its bounding sphere, good for any orientation, as does every body in a sheared periodic cell (there as :yref:`Bo1_Sphere_Aabb`).",
		((Real,rotationAllowance,0.05,,"Rotation about the centroid [rad] the box is enlarged for; the collider re-sorts when a particle has turned further. 0: exact box, re-sorted whenever a particle turns (for colliders run every step)."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(Bo1_PolyEllipsoid_Aabb);

/*! ScGeom of a contact with a PolyEllipsoid: adds the kernel's warm start and the separation
    certificate, kept on virtual (near, not touching) interactions too. */
class PolyEllipsoidGeom : public ScGeom {
public:
	polyell::ContactCache cache() const { return { polyell::Vec3 { kernelNormal[0], kernelNormal[1], kernelNormal[2] }, kernelNormalValid }; }
	void                  setCache(const polyell::ContactCache& c)
	{
		kernelNormal      = Vector3r(c.normal.x, c.normal.y, c.normal.z);
		kernelNormalValid = c.valid;
	}
	/// ScGeom does not save penetrationDepth (noSave): keep it in savedDepth, so a contact read
	/// back (O.load, yade.mpy moving it between ranks) has its depth before the next step.
	void preSave(PolyEllipsoidGeom&) { savedDepth = penetrationDepth; }
	void postLoad(PolyEllipsoidGeom&)
	{
		if (!std::isnan(savedDepth)) penetrationDepth = savedDepth;
	}
	virtual ~PolyEllipsoidGeom();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(PolyEllipsoidGeom,ScGeom,"Geometry of a contact of a :yref:`PolyEllipsoid` with a PolyEllipsoid, :yref:`Sphere`, :yref:`Wall` or :yref:`Facet`. As :yref:`ScGeom` (normal from body 1 to body 2, :yref:`penetrationDepth<ScGeom.penetrationDepth>` the depth of the common-normal contact, :yref:`contactPoint<GenericSpheresContact.contactPoint>` midway between the two surface points), with :yref:`radius1<GenericSpheresContact.refR1>` and :yref:`radius2<GenericSpheresContact.refR2>` the Gaussian radii of curvature $\\sqrt{\\rho_1 \\rho_2}$ of the surfaces at the contact, updated every step (a wall's or facet's radius follows the functor's ``hertzian`` convention). It also keeps the contact normal of the last query (the warm start of the next) and, for bodies apart, whether that normal still separates them (a certificate: $h_1(n) + h_2(-n) < 0$ for support functions $h$) so near pairs cost two support evaluations instead of a search.",
		((Vector3r,kernelNormal,Vector3r(0,0,1),Attr::readonly,"Contact normal of the last query, body 1 → body 2 (the warm start)."))
		((bool,kernelNormalValid,false,Attr::readonly,"Whether :yref:`kernelNormal<PolyEllipsoidGeom.kernelNormal>` came from a converged query."))
		((Real,separation,0,Attr::readonly,"Distance between the surfaces at the last query when apart [m] (0 in contact)."))
		((int,kernelIterations,0,(Attr::readonly|Attr::noSave),"Newton iterations of the last query (0: answered by the certificate)."))
		((bool,converged,true,(Attr::readonly|Attr::noSave),"Whether the last query converged (else its best estimate is used)."))
		((Real,savedDepth,NaN,Attr::hidden,":yref:`penetrationDepth<ScGeom.penetrationDepth>` as saved (ScGeom does not save it), restored on load."))
		,
		/*ctor*/ createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(PolyEllipsoidGeom, ScGeom);
};
REGISTER_SERIALIZABLE(PolyEllipsoidGeom);

/*! Common code of the PolyEllipsoid geometry functors (not registered). */
class PolyEllipsoidIgBase : public IGeomFunctor {
protected:
	/// The geometry of interaction c, created (and kept on the interaction even while it stays
	/// virtual, for the warm start) if absent.
	static PolyEllipsoidGeom* geomOf(const shared_ptr<Interaction>& c);
	/// Fill `g` from a kernel result whose normal points from body 1 to body 2, then
	/// ScGeom::precompute (non-spherical relative velocity: avoidGranularRatcheting off).
	void finish(PolyEllipsoidGeom& g, const polyell::ContactResult& r, Real radius1, Real radius2, const State& st1, const State& st2,
	            const Vector3r& shift2, const shared_ptr<Interaction>& c) const;
	/// The pose of PolyEllipsoid body `id` in state `st`: from the step's table of poses (each
	/// body takes part in about a dozen interactions, its pose is computed once per step), or
	/// computed into `scratch` when the table has none for that state.
	const PolyEllipsoidPose& pose(Body::id_t id, const State& st, const PolyEllipsoid& s, PolyEllipsoidPose& scratch) const;
	polyell::ContactOptions  kernelOptions() const;

public:
	virtual ~PolyEllipsoidIgBase();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(PolyEllipsoidIgBase,IGeomFunctor,"Common attributes of the :yref:`PolyEllipsoid` geometry functors.",
		((Real,kernelTolerance,1e-9,,"Stationarity tolerance of the contact kernel, relative to the larger bounding radius (-). The depth error is about its square."))
		((int,coldStarts,polyell::ContactOptions().cold_starts,,"Newton runs from the best distinct seeds on a cold (first) query of an overlapping pair."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(PolyEllipsoidIgBase);

class Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom : public PolyEllipsoidIgBase {
public:
	bool go(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force,
	        const shared_ptr<Interaction>& c) override;
	bool goReverse(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force,
	               const shared_ptr<Interaction>& c) override;
	virtual ~Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom();
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom,PolyEllipsoidIgBase,"Creates/updates the :yref:`PolyEllipsoidGeom` of two :yref:`PolyEllipsoids<PolyEllipsoid>`: the common-normal contact (the depth is the shortest translation that separates them), found by Newton's method on the unit sphere over the closed-form support functions, warm-started from the last normal; a cold query keeps the global minimum of several starts. Near pairs (boxes overlapping, bodies apart) are answered by the separation certificate while it holds.");
	// clang-format on
	FUNCTOR2D(PolyEllipsoid, PolyEllipsoid);
	DEFINE_FUNCTOR_ORDER_2D(PolyEllipsoid, PolyEllipsoid);
};
REGISTER_SERIALIZABLE(Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom);

class Ig2_Sphere_PolyEllipsoid_ScGeom : public PolyEllipsoidIgBase {
public:
	bool go(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force,
	        const shared_ptr<Interaction>& c) override;
	bool goReverse(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force,
	               const shared_ptr<Interaction>& c) override;
	virtual ~Ig2_Sphere_PolyEllipsoid_ScGeom();
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_Sphere_PolyEllipsoid_ScGeom,PolyEllipsoidIgBase,"Creates/updates the :yref:`PolyEllipsoidGeom` of a :yref:`Sphere` (body 1) and a :yref:`PolyEllipsoid` (body 2), for mixed scenes: the kernel of :yref:`Ig2_PolyEllipsoid_PolyEllipsoid_ScGeom` with the sphere's exact support.");
	// clang-format on
	FUNCTOR2D(Sphere, PolyEllipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Sphere, PolyEllipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Sphere_PolyEllipsoid_ScGeom);

class Ig2_Wall_PolyEllipsoid_ScGeom : public PolyEllipsoidIgBase {
public:
	bool go(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force,
	        const shared_ptr<Interaction>& c) override;
	virtual ~Ig2_Wall_PolyEllipsoid_ScGeom();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Ig2_Wall_PolyEllipsoid_ScGeom,PolyEllipsoidIgBase,"Creates/updates the :yref:`PolyEllipsoidGeom` of a :yref:`Wall` (body 1) and a :yref:`PolyEllipsoid` (body 2): the depth of the particle's lowest point (its support point along the wall's normal) below the wall's plane, exact; the normal is the wall's, towards the particle's side (or :yref:`Wall.sense`).",
		((bool,hertzian,true,,"The wall's radius (:yref:`radius1<GenericSpheresContact.refR1>`) is 1e8 × the particle's, so that YADE's :yref:`Ip2_FrictMat_FrictMat_MindlinPhys` gives Hertz's plane contact (as :yref:`Ig2_Wall_Sphere_ScGeom.hertzian`, whose default is false: radius1 = the particle's radius, a sphere-like wall)."))
	);
	// clang-format on
	FUNCTOR2D(Wall, PolyEllipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Wall, PolyEllipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Wall_PolyEllipsoid_ScGeom);

class Ig2_Facet_PolyEllipsoid_ScGeom : public PolyEllipsoidIgBase {
	// Which edges of each facet are shared with a coplanar facet, found from the facets' world
	// vertices (YADE's Debian build has no Facet.edgeAdjIds); rebuilt when the body count changes.
	std::unordered_map<Body::id_t, std::array<bool, 3>> coplanarEdges;
	std::atomic<size_t>                                 topologyBodies { 0 };
	std::mutex                                          topologyMutex;
	const std::array<bool, 3>&                          sharedCoplanar(Body::id_t facet);

public:
	bool go(const shared_ptr<Shape>& s1, const shared_ptr<Shape>& s2, const State& st1, const State& st2, const Vector3r& shift2, const bool& force,
	        const shared_ptr<Interaction>& c) override;
	virtual ~Ig2_Facet_PolyEllipsoid_ScGeom();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Ig2_Facet_PolyEllipsoid_ScGeom,PolyEllipsoidIgBase,"Creates/updates the :yref:`PolyEllipsoidGeom` of a :yref:`Facet` (body 1) and a :yref:`PolyEllipsoid` (body 2); facets are two-sided, the particle's centroid chooses the side. *Face*: when the particle's lowest point below the facet's plane projects into the triangle, the contact is the plane contact of :yref:`Ig2_Wall_PolyEllipsoid_ScGeom` (exact). *Edge/vertex*: otherwise the deepest point of the triangle's boundary inside the particle (the minimum of the particle's signed distance along the edges, a convex function, by safeguarded secant steps on warm-started point queries); its depth is the signed distance there and the normal the particle's surface normal. An edge shared with a coplanar facet (same end points and plane, found once from the facets' positions and again when bodies are added) gives no edge contact: the neighbour's face has it, so a particle across the diagonal of a flat :yref:`facetBox<yade.geom.facetBox>` side touches it once.",
		((bool,hertzian,true,,"The facet's radius (:yref:`radius1<GenericSpheresContact.refR1>`) is 1e8 × the particle's (Hertz's plane contact; see :yref:`Ig2_Wall_PolyEllipsoid_ScGeom.hertzian`)."))
	);
	// clang-format on
	FUNCTOR2D(Facet, PolyEllipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Facet, PolyEllipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Facet_PolyEllipsoid_ScGeom);

} // namespace yade
