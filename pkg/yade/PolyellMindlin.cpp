// SPDX-License-Identifier: MIT
#include "PolyellMindlin.hpp"

#include <core/Scene.hpp>
#include <core/State.hpp>

#include <cmath>
#include <limits>

#include "yade/convert.hpp"

namespace yade {

using polyell::yade_bridge::toEigen;
using polyell::yade_bridge::toPolyell;

PolyellMindlinPhys::~PolyellMindlinPhys() { }

void PolyellMindlinPhys::postLoad(PolyellMindlinPhys&)
{
	if (!std::isfinite(effectiveYoung)) return; // not made by the Ip2 yet
	law.emplace(
	        polyell::HertzNormal { effectiveYoung },
	        polyell::ViscousDamping { dampingRatio },
	        polyell::MindlinTangential { effectiveShear, tangensOfFrictionAngle },
	        polyell::RollingResistance { rollingFriction, rollingDamping });
}

Vector3r PolyellMindlinPhys::shearSpring() const { return toEigen(history.xi); }

Ip2_FrictMat_FrictMat_PolyellMindlinPhys::~Ip2_FrictMat_FrictMat_PolyellMindlinPhys() { }

void Ip2_FrictMat_FrictMat_PolyellMindlinPhys::postLoad(Ip2_FrictMat_FrictMat_PolyellMindlinPhys&)
{
	const std::string name = "Ip2_FrictMat_FrictMat_PolyellMindlinPhys.";
	try {
		dampingRatio = polyell::damping_ratio_for_restitution(restitution);
	} catch (const std::invalid_argument& e) {
		throw std::invalid_argument(name + e.what());
	}
	for (const auto& [attr, v] : { std::pair<const char*, Real> { "rollingFriction", rollingFriction }, { "rollingDamping", rollingDamping } })
		if (!(std::isfinite(v) && v >= 0)) throw std::invalid_argument(name + attr + " must be finite and >= 0, got " + std::to_string(v));
}

void Ip2_FrictMat_FrictMat_PolyellMindlinPhys::go(const shared_ptr<Material>& b1, const shared_ptr<Material>& b2, const shared_ptr<Interaction>& interaction)
{
	if (interaction->phys) return;
	const auto& m1 = static_cast<const FrictMat&>(*b1);
	const auto& m2 = static_cast<const FrictMat&>(*b2);
	auto*       p  = new PolyellMindlinPhys;
	interaction->phys = shared_ptr<IPhys>(p);
	const Real g1 = m1.young / (2 * (1 + m1.poisson)), g2 = m2.young / (2 * (1 + m2.poisson));
	p->effectiveYoung         = 1 / ((1 - m1.poisson * m1.poisson) / m1.young + (1 - m2.poisson * m2.poisson) / m2.young);
	p->effectiveShear         = 1 / ((2 - m1.poisson) / g1 + (2 - m2.poisson) / g2);
	p->tangensOfFrictionAngle = std::tan(std::min(m1.frictionAngle, m2.frictionAngle));
	p->dampingRatio           = dampingRatio;
	p->rollingFriction        = rollingFriction;
	p->rollingDamping         = rollingDamping;
	try {
		p->postLoad(*p);
	} catch (const std::invalid_argument& e) {
		// An exception cannot leave YADE's parallel interaction loop (it would abort yade): the
		// run stops after this step instead, saying which materials, and the contact exerts no
		// force (Law2 sees no law).
		LOG_ERROR("materials " << b1->id << " (" << b1->label << ") and " << b2->id << " (" << b2->label << ") give no Hertz-Mindlin contact: "
		                       << e.what() << "; stopping the simulation");
		scene->stopAtIter = scene->iter + 1;
	}
}

CREATE_LOGGER(Ip2_FrictMat_FrictMat_PolyellMindlinPhys);

CREATE_LOGGER(Law2_ScGeom_PolyellMindlinPhys_Mindlin);

Law2_ScGeom_PolyellMindlinPhys_Mindlin::~Law2_ScGeom_PolyellMindlinPhys_Mindlin() { }

bool Law2_ScGeom_PolyellMindlinPhys_Mindlin::go(shared_ptr<IGeom>& ig, shared_ptr<IPhys>& ip, Interaction* I)
{
	const auto& geom = static_cast<const ScGeom&>(*ig);
	auto&       phys = static_cast<PolyellMindlinPhys&>(*ip);
	if (!(geom.penetrationDepth > 0)) {
		// The springs' energy is lost when the contact opens (it vanishes with k_t as u_N -> 0).
		if (scene->trackEnergy) scene->energy->add(phys.history.stored_energy(), "plastDissip", plastDissipIx, false);
		return false;
	}
	if (!phys.law) return false; // constants refused by the Ip2 (which stopped the run)
	const Body::id_t id1 = I->getId1(), id2 = I->getId2();
	const Body&      b1 = *Body::byId(id1, scene);
	const Body&      b2 = *Body::byId(id2, scene);
	const State&     s1 = *b1.state;
	const State&     s2 = *b2.state;
	Vector3r         shift2 = Vector3r::Zero(), shiftVel = Vector3r::Zero();
	if (scene->isPeriodic) {
		shift2   = scene->cell->hSize * I->cellDist.cast<Real>();
		shiftVel = scene->cell->intrShiftVel(I->cellDist);
	}
	const Vector3r& n    = geom.normal;
	const Vector3r& cp   = geom.contactPoint;
	const Vector3r  arm1 = cp - s1.pos, arm2 = cp - (s2.pos + shift2);
	// Leap-frog: State.vel and angVel are at t - dt/2 here.
	const Vector3r v = (s2.vel + shiftVel + s2.angVel.cross(arm2)) - (s1.vel + s1.angVel.cross(arm1));
	const Real     r1 = geom.radius1, r2 = geom.radius2;
	const bool     dyn1 = b1.isDynamic() && s1.mass > 0, dyn2 = b2.isDynamic() && s2.mass > 0;
	const Real     inf  = std::numeric_limits<Real>::infinity();

	polyell::ContactKinematics k;
	k.overlap          = geom.penetrationDepth;
	k.normal           = toPolyell(n);
	k.effective_radius = std::max(r1 * r2 / (r1 + r2), 1e-6 * std::min(r1, r2));
	k.effective_mass   = dyn1 && dyn2 ? s1.mass * s2.mass / (s1.mass + s2.mass) : (dyn1 ? s1.mass : s2.mass);
	k.velocity         = toPolyell(v);
	k.displacement     = toPolyell(Vector3r(v * scene->dt));
	k.spin             = 0.5 * n.dot(s1.angVel + s2.angVel);
	if (phys.law->rolling().enabled()) {
		const Real l1 = dyn1 ? arm1.norm() : inf, l2 = dyn2 ? arm2.norm() : inf;
		k.angular_velocity = toPolyell(Vector3r(s2.angVel - s1.angVel));
		k.rolling_radius   = std::isinf(l1) ? l2 : polyell::RollingResistance::radius(l1, l2);
		k.rolling_inertia  = std::isinf(l1) ? polyell::RollingResistance::inertia(s2.mass, l2, inf, inf)
		                                    : polyell::RollingResistance::inertia(s1.mass, l1, dyn2 ? s2.mass : inf, l2);
	}
	polyell::ContactForces f;
	phys.law->evaluate(k, scene->dt, phys.history, f);

	const Vector3r force  = toEigen(f.force); // on body 2
	const Vector3r torque = toEigen(f.torque);
	phys.normalForce      = n * n.dot(force);
	phys.shearForce       = force - phys.normalForce;
	phys.kn               = 1.5 * f.normal_elastic / k.overlap; // dF_e/du_N of Hertz
	phys.ks               = phys.history.stiffness;
	phys.rollingTorque    = torque;
	phys.effectiveRadius  = k.effective_radius;
	phys.elasticEnergy    = f.elastic_energy;
	phys.isSliding        = f.sliding;
	scene->forces.addForce(id1, -force);
	scene->forces.addTorque(id1, arm1.cross(-force) - torque);
	scene->forces.addForce(id2, force);
	scene->forces.addTorque(id2, arm2.cross(force) + torque);
	if (scene->trackEnergy) {
		scene->energy->add(f.damping_work, "viscDamp", viscDampIx, false);
		scene->energy->add(f.friction_work, "plastDissip", plastDissipIx, false);
		scene->energy->add(f.elastic_energy, "elastPotential", elastPotentialIx, true);
	}
	return true;
}

} // namespace yade

namespace yade {
YADE_PLUGIN((PolyellMindlinPhys)(Ip2_FrictMat_FrictMat_PolyellMindlinPhys)(Law2_ScGeom_PolyellMindlinPhys_Mindlin));
} // namespace yade
