// SPDX-License-Identifier: MIT
#include "PolyEllipsoidMC.hpp"

#include <core/Omega.hpp>
#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>

#include <limits>
#include <stdexcept>

#include "PolyEllipsoid.hpp"
#include "checkpoint.hpp"
#include "yade/convert.hpp"

namespace yade {

using polyell::yade_bridge::toEigen;
using polyell::yade_bridge::toPolyell;

CREATE_LOGGER(PolyEllipsoidMC);

PolyEllipsoidMC::~PolyEllipsoidMC() { }

polyell::McOptions PolyEllipsoidMC::options() const
{
	const std::string name = "PolyEllipsoidMC: ";
	try {
		if (stepsPerIteration < 1) throw std::invalid_argument("stepsPerIteration must be >= 1, got " + std::to_string(stepsPerIteration));
		polyell::McOptions o;
		o.boundary          = scene->isPeriodic ? polyell::McBoundary::Periodic : polyell::McBoundary::Walls;
		o.weight            = polyell::parse_weight(weight);
		o.combine           = polyell::parse_combine(combine);
		o.update            = polyell::parse_update(update);
		o.rotation          = rotation;
		o.growth.kind       = polyell::parse_growth(growth);
		o.growth.rate       = growthRate;
		o.growth.window     = growthWindow;
		o.growth.progress   = growthProgress;
		o.tolerance         = tolerance;
		o.finish_overlap    = finishOverlap;
		o.finish            = polyell::parse_finish(finish);
		o.force_tolerance   = forceTolerance;
		o.relaxation        = relaxation;
		o.max_rotation      = maxRotation;
		o.skin              = skin;
		o.max_skin          = maxSkin;
		o.contact.tolerance = kernelTolerance;
		o.threads           = threads;
		polyell::validate(o);
		return o;
	} catch (const std::invalid_argument& e) {
		throw std::invalid_argument(name + e.what());
	}
}

void PolyEllipsoidMC::start()
{
	const polyell::McOptions               o = options();
	std::vector<std::array<double, 6>>     semi;
	std::vector<polyell::Vec3>             centroids;
	std::vector<polyell::Quat>             orientations;
	const bool                             resuming = !snapshot.empty();
	std::array<double, 6>                  a;
	polyell::Vec3                          c;
	polyell::Quat                          q;
	if (resuming && !bodyIds.empty()) { // a loaded scene: the saved bodies, in their order
		for (Body::id_t id : bodyIds) {
			const shared_ptr<Body>& b = Body::byId(id, scene);
			if (!b || !polyellParticle(*b, a, c, q))
				throw std::runtime_error("PolyEllipsoidMC: body " + std::to_string(id) + " of the saved relaxation is gone or no longer a dynamic PolyEllipsoid or Sphere; call reset() to start anew");
			semi.push_back(a);
			centroids.push_back(c);
			orientations.push_back(q);
		}
	} else {
		bodyIds.clear();
		for (const auto& b : *scene->bodies) {
			if (!b || !polyellParticle(*b, a, c, q)) continue;
			bodyIds.push_back(b->id);
			semi.push_back(a);
			centroids.push_back(c);
			orientations.push_back(q);
		}
	}
	if (semi.empty()) throw std::runtime_error("PolyEllipsoidMC: O.bodies has no dynamic PolyEllipsoid or Sphere body to relax");
	polyell::Vec3 lo, size;
	if (scene->isPeriodic) {
		if (scene->cell->hasShear()) throw std::runtime_error("PolyEllipsoidMC: the periodic cell must be a box (no shear); use O.cell.setBox()");
		size = toPolyell(scene->cell->getSize());
	} else if (boxMin.allFinite() && boxMax.allFinite()) {
		lo   = toPolyell(boxMin);
		size = toPolyell(Vector3r(boxMax - boxMin));
	} else {
		// The particles' exact bounding box.
		polyell::Vec3 hi;
		for (int k = 0; k < 3; ++k) {
			lo[k] = std::numeric_limits<double>::infinity();
			hi[k] = -lo[k];
		}
		for (size_t i = 0; i < semi.size(); ++i) {
			const polyell::PolyEllipsoid s(semi[i]);
			const polyell::Mat3          r   = orientations[i].to_matrix();
			const polyell::Aabb          box = s.aabb(centroids[i] - r * s.centroid(), r);
			for (int k = 0; k < 3; ++k) {
				lo[k] = std::min(lo[k], box.lo[k]);
				hi[k] = std::max(hi[k], box.hi[k]);
			}
		}
		size = hi - lo;
	}
	try {
		mc = std::make_shared<polyell::MonteCarloPacking>(semi, centroids, orientations, lo, size, o);
		if (resuming) mc->load_state(polyell::yade_bridge::fromBase64(snapshot, "PolyEllipsoidMC.snapshot"));
	} catch (const std::invalid_argument& e) {
		mc.reset();
		throw std::invalid_argument(std::string("PolyEllipsoidMC: ") + e.what());
	}
	snapshot.clear();
}

void PolyEllipsoidMC::writeBack()
{
	const std::vector<polyell::Vec3> pos = mc->positions();
	const std::vector<polyell::Quat> ori = mc->orientations();
	for (size_t k = 0; k < bodyIds.size(); ++k) {
		Body& b = polyellBody(bodyIds[k], scene, "PolyEllipsoidMC");
		setPolyellPose(b, pos[k], ori[k]);
		b.state->vel = b.state->angVel = b.state->angMom = Vector3r::Zero();
	}
	lastPos.resize(bodyIds.size());
	lastOri.resize(bodyIds.size());
	for (size_t k = 0; k < bodyIds.size(); ++k) {
		const State& st = *Body::byId(bodyIds[k], scene)->state;
		lastPos[k]      = st.pos;
		lastOri[k]      = st.ori;
	}
	const polyell::Vec3 lo = mc->box_lo(), size = mc->box_size();
	if (scene->isPeriodic) scene->cell->setBox(toEigen(size));
	steps           = stepsBefore + mc->steps();
	converged       = mc->converged();
	meanOverlap     = mc->mean_relative_overlap();
	packingFraction = mc->packing_fraction();
	domainMin       = toEigen(lo);
	domainMax       = toEigen(lo + size);
}

bool PolyEllipsoidMC::edited() const
{
	for (size_t k = 0; k < lastPos.size(); ++k) {
		const State& st = *polyellBody(bodyIds[k], scene, "PolyEllipsoidMC").state;
		if (st.pos != lastPos[k] || st.ori.coeffs() != lastOri[k].coeffs()) return true;
	}
	return false;
}

void PolyEllipsoidMC::action()
{
	for (Body::id_t id : bodyIds)
		polyellBody(id, scene, "PolyEllipsoidMC"); // none erased
	if (mc && lastPos.size() == bodyIds.size() && edited()) {
		// The user moved a body: start again from the bodies' poses, in the current box.
		const polyell::Vec3 lo = mc->box_lo(), size = mc->box_size();
		stepsBefore += mc->steps();
		++restarts;
		mc.reset();
		lastPos.clear();
		const Vector3r min0 = boxMin, max0 = boxMax;
		boxMin              = toEigen(lo);
		boxMax              = toEigen(lo + size);
		start();
		boxMin = min0;
		boxMax = max0;
	}
	if (!mc) start();
	if (!mc->converged()) mc->step(stepsPerIteration);
	writeBack();
	if (converged && stopWhenConverged) scene->stopAtIter = scene->iter + 1;
}

void PolyEllipsoidMC::preSave(PolyEllipsoidMC&) { EngineCheckpoint::keep(mc, snapshot); }

void PolyEllipsoidMC::postLoad(PolyEllipsoidMC&)
{
	// Loaded (or built with keyword arguments): the relaxation is rebuilt from the bodies and the
	// snapshot, if any, at the next step.
	mc.reset();
}

boost::python::object PolyEllipsoidMC::saveState_py()
{
	return EngineCheckpoint::save(mc, "PolyEllipsoidMC.saveState: the relaxation has not started (run a step first)");
}

void PolyEllipsoidMC::loadState_py(const boost::python::object& bytes) { EngineCheckpoint::load(*this, bytes); }

void PolyEllipsoidMC::reset()
{
	mc.reset();
	lastPos.clear();
	stepsBefore = 0;
	restarts    = 0;
	snapshot.clear();
	bodyIds.clear();
	steps       = 0;
	converged   = false;
	meanOverlap = packingFraction = NaN;
}

} // namespace yade

namespace yade {
YADE_PLUGIN((PolyEllipsoidMC));
} // namespace yade
