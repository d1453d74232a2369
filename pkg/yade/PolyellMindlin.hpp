// SPDX-License-Identifier: MIT
// polyell's Hertz-Mindlin contact law (pkg/dem/contact_law.hpp: Hertz 1882 normal, viscous damping
// proportional to the local stiffness with the damping ratio solved exactly from the restitution,
// Mindlin 1949 no-slip tangential spring with a Coulomb cap, optional rolling resistance of Ai et
// al. 2011) as YADE classes, for non-spherical bodies:
//   - the stiffness follows the local curvature: R* = R1 R2 / (R1 + R2) from the geometry's
//     radius1/radius2 (the Gaussian radii at the contact) at every step, where YADE's
//     Ip2_FrictMat_FrictMat_MindlinPhys fixes it at first contact;
//   - forces and torques act at the contact point, periodic cells included (YADE's Mindlin puts
//     the periodic torque on the line of centres, wrong for non-spheres);
//   - the relative velocity is taken at the contact point (no sphere ratcheting correction).
// Two materials combine as (Johnson 1985): 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2,
// 1/G* = (2-nu1)/G1 + (2-nu2)/G2, G = E / (2 (1 + nu)), mu = min(tan phi1, tan phi2); for one
// material these are polyell's E/(2(1-nu^2)) and G/(2(2-nu)).
#pragma once

#include <core/Dispatching.hpp>
#include <pkg/dem/FrictPhys.hpp>
#include <pkg/dem/ScGeom.hpp>

#include <optional>

#include "dem/contact_law.hpp"

namespace boost::serialization {
template <class Archive> void serialize(Archive& ar, polyell::Vec3& v, const unsigned int)
{
	ar& make_nvp("x", v.x);
	ar& make_nvp("y", v.y);
	ar& make_nvp("z", v.z);
}
template <class Archive> void serialize(Archive& ar, polyell::ContactHistory& h, const unsigned int)
{
	ar& make_nvp("xi", h.xi);
	ar& make_nvp("stiffness", h.stiffness);
	ar& make_nvp("energy", h.energy);
	ar& make_nvp("damping_force", h.damping_force);
	ar& make_nvp("rolling_angle", h.rolling_angle);
	ar& make_nvp("rolling_stiffness", h.rolling_stiffness);
	ar& make_nvp("rolling_energy", h.rolling_energy);
	ar& make_nvp("rolling_damping_torque", h.rolling_damping_torque);
}
} // namespace boost::serialization

namespace yade {

class PolyellMindlinPhys : public FrictPhys {
public:
	/// The law of this contact's constants (built by postLoad; not saved).
	std::optional<polyell::ContactLaw> law;
	void                               postLoad(PolyellMindlinPhys&);
	Vector3r                           shearSpring() const;
	virtual ~PolyellMindlinPhys();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(PolyellMindlinPhys,FrictPhys,"Physics of polyell's Hertz–Mindlin contact (see :yref:`Law2_ScGeom_PolyellMindlinPhys_Mindlin`), made by :yref:`Ip2_FrictMat_FrictMat_PolyellMindlinPhys`. :yref:`normalForce<NormPhys.normalForce>` and :yref:`shearForce<NormShearPhys.shearForce>` are the forces on body 2 (elastic + damping, after the Coulomb cap), :yref:`kn<NormPhys.kn>` and :yref:`ks<NormShearPhys.ks>` the current tangent stiffnesses $2E^*\\sqrt{R^* u_N}$ and $8G^*\\sqrt{R^* u_N}$.",
		((Real,effectiveYoung,NaN,Attr::readonly,"Effective Young's modulus $E^*$ of the pair [Pa]."))
		((Real,effectiveShear,NaN,Attr::readonly,"Effective shear modulus $G^*$ of the pair [Pa]."))
		((Real,dampingRatio,0,Attr::readonly,"Normal viscous damping as a fraction of critical, $\\zeta$ (-)."))
		((Real,rollingFriction,0,Attr::readonly,"Rolling resistance coefficient $\\mu_r$ (-), 0: off."))
		((Real,rollingDamping,0,Attr::readonly,"Rolling dashpot as a fraction of critical (-)."))
		((Vector3r,rollingTorque,Vector3r::Zero(),(Attr::readonly|Attr::noSave),"Rolling couple on body 2 [N·m] (minus it on body 1)."))
		((Real,effectiveRadius,NaN,(Attr::readonly|Attr::noSave),"$R^* = R_1 R_2/(R_1+R_2)$ at the last step [m]."))
		((Real,elasticEnergy,0,(Attr::readonly|Attr::noSave),"Energy stored in the contact's springs [J]."))
		((bool,isSliding,false,(Attr::readonly|Attr::noSave),"Whether the Coulomb cap was reached at the last step."))
		((polyell::ContactHistory,history,polyell::ContactHistory(),Attr::hidden,"Tangential and rolling springs (saved with the scene)."))
		,
		/*ctor*/ createIndex();,
		/*py*/ .add_property("shearSpring",&PolyellMindlinPhys::shearSpring,"Tangential spring displacement of body 2 relative to body 1 [m] (the spring force is $-k_s$ times it).")
	);
	// clang-format on
	REGISTER_CLASS_INDEX(PolyellMindlinPhys, FrictPhys);
};
REGISTER_SERIALIZABLE(PolyellMindlinPhys);

class Ip2_FrictMat_FrictMat_PolyellMindlinPhys : public IPhysFunctor {
public:
	void go(const shared_ptr<Material>& b1, const shared_ptr<Material>& b2, const shared_ptr<Interaction>& interaction) override;
	void postLoad(Ip2_FrictMat_FrictMat_PolyellMindlinPhys&);
	virtual ~Ip2_FrictMat_FrictMat_PolyellMindlinPhys();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(Ip2_FrictMat_FrictMat_PolyellMindlinPhys,IPhysFunctor,"Creates the :yref:`PolyellMindlinPhys` of two :yref:`FrictMat` bodies (materials giving no valid constants, e.g. a Young's modulus <= 0, stop the run with an error naming them): $E^*$ and $G^*$ from their Young's moduli and Poisson's ratios, $\\mu$ the smaller friction, and the damping ratio that gives a binary Hertz collision the coefficient of :yref:`restitution<Ip2_FrictMat_FrictMat_PolyellMindlinPhys.restitution>` exactly (solved once from the dimensionless collision, Antypov & Elliott 2011), instead of the linear-spring formula of :yref:`Ip2_FrictMat_FrictMat_MindlinPhys.en`.",
		((Real,restitution,polyell::Material().restitution,Attr::triggerPostLoad,"Normal coefficient of restitution of a binary collision, in (0, 1] (-)."))
		((Real,dampingRatio,NaN,(Attr::readonly|Attr::noSave),"Damping ratio $\\zeta$ that gives :yref:`restitution<Ip2_FrictMat_FrictMat_PolyellMindlinPhys.restitution>` (derived)."))
		((Real,rollingFriction,polyell::Material().rolling_friction,Attr::triggerPostLoad,"Rolling resistance coefficient $\\mu_r$ (-): the rolling couple is capped at $\\mu_r R_r F_n$; 0: off."))
		((Real,rollingDamping,polyell::Material().rolling_damping,Attr::triggerPostLoad,"Rolling dashpot as a fraction of critical (-); only with rollingFriction > 0."))
		,
		/*ctor*/ postLoad(*this);
	);
	// clang-format on
	FUNCTOR2D(FrictMat, FrictMat);
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(Ip2_FrictMat_FrictMat_PolyellMindlinPhys);

class Law2_ScGeom_PolyellMindlinPhys_Mindlin : public LawFunctor {
public:
	bool go(shared_ptr<IGeom>& ig, shared_ptr<IPhys>& ip, Interaction* I) override;
	virtual ~Law2_ScGeom_PolyellMindlinPhys_Mindlin();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Law2_ScGeom_PolyellMindlinPhys_Mindlin,LawFunctor,"polyell's Hertz–Mindlin law on a :yref:`ScGeom` (any shape whose geometry functor gives the local radii, e.g. :yref:`PolyEllipsoidGeom`), evaluated in this order: (1) Hertz normal $F_e = \\frac43 E^* \\sqrt{R^*} u_N^{3/2}$ with $R^*$ from the current :yref:`radius1<GenericSpheresContact.refR1>` and :yref:`radius2<GenericSpheresContact.refR2>`; (2) viscous damping $-2\\zeta\\sqrt{m^* k_n}\\,v_n$, the normal force clipped at 0; (3) Mindlin's tangential spring $k_t = 8G^*\\sqrt{R^* u_N}$ on the incremental displacement at the contact point (carried into the new tangent plane and spun with the pair), capped at $\\mu F_e$; (4) optional rolling resistance. Forces and torques act at the contact point (in periodic cells too). Energies, with :yref:`Omega.trackEnergy`: ``viscDamp``, ``plastDissip`` (slip, and the springs' energy when a contact opens) and ``elastPotential``. The interaction is removed when the bodies separate.",
		((int,viscDampIx,-1,(Attr::hidden|Attr::noSave),"Index of the viscDamp energy"))
		((int,plastDissipIx,-1,(Attr::hidden|Attr::noSave),"Index of the plastDissip energy"))
		((int,elastPotentialIx,-1,(Attr::hidden|Attr::noSave),"Index of the elastPotential energy"))
	);
	// clang-format on
	FUNCTOR2D(ScGeom, PolyellMindlinPhys);
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(Law2_ScGeom_PolyellMindlinPhys_Mindlin);

} // namespace yade
