// SPDX-License-Identifier: MIT
// polyell's Monte Carlo overlap relaxation (He, Ekere & Cai, Phys. Rev. E 60 (1999) 7098,
// extended to poly-ellipsoids with rotations; pkg/mc/mc_packing.hpp) as a YADE GlobalEngine on the
// PolyEllipsoid and Sphere bodies of O.bodies: the engine relaxes their overlaps in C++ and
// writes the poses back to their State, growing the periodic cell (O.periodic) or its box of hard
// walls as the schedule says. A thin adaptor: the relaxation is polyell's MonteCarloPacking.
#pragma once

#include <core/Body.hpp>
#include <core/GlobalEngine.hpp>

#include <memory>
#include <string>
#include <vector>

#include "mc/mc_packing.hpp"

namespace yade {

struct EngineCheckpoint; // checkpoint.hpp: saveState / loadState

class PolyEllipsoidMC : public GlobalEngine {
	friend struct EngineCheckpoint;
	std::shared_ptr<polyell::MonteCarloPacking> mc; // built at the first step (from the bodies)
	std::vector<Vector3r>                       lastPos; // the poses last written to the bodies
	std::vector<Quaternionr>                    lastOri;
	void                                        start();
	bool                                        edited() const;
	void                                        writeBack();
	polyell::McOptions                          options() const;

public:
	void action() override;
	void preSave(PolyEllipsoidMC&);
	void postLoad(PolyEllipsoidMC&);
	/// Forget the relaxation: the next step starts a new one from the bodies' current poses
	/// (with the options as they are then).
	void reset();
	/// The relaxation's snapshot (MonteCarloPacking.save_state) as Python bytes.
	boost::python::object saveState_py();
	/// Continue from a snapshot of the same bodies and options (a checkpoint): built now, so a
	/// snapshot that does not fit is refused here (ValueError naming the mismatch).
	void loadState_py(const boost::python::object& bytes);
	virtual ~PolyEllipsoidMC();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(PolyEllipsoidMC,GlobalEngine,"polyell's Monte Carlo overlap relaxation (He, Ekere & Cai 1999, extended to poly-ellipsoids with rotations) of the dynamic :yref:`PolyEllipsoid` and :yref:`Sphere` bodies of :yref:`O.bodies<Omega.bodies>`. Each step every overlapping particle moves (and turns) by its pairs' shares of their overlaps, and the domain grows while overlaps persist, until the mean relative overlap $\\varepsilon$ (over overlapping pairs, depth / $(R_i + R_j)$) is below :yref:`finishOverlap<PolyEllipsoidMC.finishOverlap>`; then the finish (:yref:`finish<PolyEllipsoidMC.finish>`) jams the packing: by default a FIRE energy minimisation at fixed volume, the domain rescaled at each minimum, until a minimum keeps overlaps between :yref:`tolerance<PolyEllipsoidMC.tolerance>`/10 and :yref:`tolerance<PolyEllipsoidMC.tolerance>` (O'Hern et al. 2003). In a periodic scene (:yref:`O.periodic<Omega.periodic>`) the domain is :yref:`O.cell<Omega.cell>` (a box, no shear), which grows with it; otherwise it is a box of hard walls, :yref:`boxMin<PolyEllipsoidMC.boxMin>` to :yref:`boxMax<PolyEllipsoidMC.boxMax>`. Poses are written to the bodies' :yref:`State` after every iteration; nothing else is needed in :yref:`O.engines<Omega.engines>` (``O.engines = [PolyEllipsoidMC()]``). The options are read when the relaxation starts (the first step, or the first after :yref:`reset<PolyEllipsoidMC.reset>`). A body moved or turned between iterations is taken over: the relaxation restarts from the bodies' poses in its current box. The relaxation is saved with the scene (:yref:`O.save<Omega.save>`) and continues bitwise after :yref:`O.load<Omega.load>`. Defaults are those of polyell's ``MonteCarloPacking``.",
		((int,stepsPerIteration,10,,"Monte Carlo steps per YADE iteration (>= 1)."))
		((Real,tolerance,polyell::McOptions().tolerance,,"Convergence: mean relative overlap below this (-); with the Fire finish, at an energy minimum, and above a tenth of it."))
		((Real,finishOverlap,polyell::McOptions().finish_overlap,,"Once the mean relative overlap has dropped below this, the finish takes over (0: never) (-)."))
		((string,finish,polyell::to_string(polyell::McOptions().finish),,"``fire``: FIRE minimisation at fixed volume, the domain expanded or shrunk at each minimum until jammed (converged at a minimum with tolerance/10 <= eps <= tolerance); ``least-squares``: the moves combine by least squares while the growth goes on, converged when eps < tolerance."))
		((Real,forceTolerance,polyell::McOptions().force_tolerance,,"Fire finish: an energy minimum when the rms net move per particle is below this x eps x the mean equivalent radius, (0, 1) (-)."))
		((string,growth,polyell::to_string(polyell::GrowthSchedule().kind),,"Growth schedule of the domain: ``adaptive`` (x(1 + growthRate eps) when eps fell by less than growthProgress over growthWindow steps), ``stall`` (x(1 + growthRate) on the same condition), ``proportional`` (x(1 + growthRate eps) every step), ``fixed`` (x(1 + growthRate) every step) or ``none``."))
		((Real,growthRate,polyell::GrowthSchedule().rate,,"Linear growth per event or per unit overlap (-)."))
		((int,growthWindow,polyell::GrowthSchedule().window,,"Steps between the schedule's progress checks."))
		((Real,growthProgress,polyell::GrowthSchedule().progress,,"Relative decrease of eps per window below which the domain grows (-)."))
		((string,weight,polyell::to_string(polyell::McOptions().weight),,"Share of a pair's move: ``pair`` ($m_j/(m_i+m_j)$, the pair's moves add up to its overlap) or ``as-written`` (the study's formula)."))
		((string,combine,polyell::to_string(polyell::McOptions().combine),,"A particle's moves from its pairs: ``sum``, ``average`` or ``least-squares``."))
		((string,update,polyell::to_string(polyell::McOptions().update),,"``jacobi`` (all from the same configuration, parallel) or ``sequential``."))
		((bool,rotation,polyell::McOptions().rotation,,"Whether particles turn as well as move."))
		((Real,relaxation,polyell::McOptions().relaxation,,"Relaxation factor on every move, (0, 2] (-)."))
		((Real,maxRotation,polyell::McOptions().max_rotation,,"Cap on a step's rotation angle [rad]."))
		((Real,skin,polyell::McOptions().skin,,"Neighbour-list skin, x mean equivalent radius (-)."))
		((Real,maxSkin,polyell::McOptions().max_skin,,"The skin adapts between skin and this, x mean equivalent radius (-)."))
		((Real,kernelTolerance,polyell::McOptions().contact.tolerance,,"Residual of the relaxation's contact queries, relative to the larger bounding radius (-)."))
		((int,threads,polyell::McOptions().threads,,"OpenMP threads (0: the OpenMP default); results do not depend on it."))
		((Vector3r,boxMin,Vector3r::Constant(NaN),,"Lower corner of the box of hard walls at the start [m] (not periodic; NaN: the particles' bounding box)."))
		((Vector3r,boxMax,Vector3r::Constant(NaN),,"Upper corner of the box of hard walls at the start [m] (not periodic; NaN: the particles' bounding box)."))
		((bool,stopWhenConverged,true,,"Stop the simulation after the iteration in which the relaxation converges."))
		((long,steps,0,Attr::readonly,"Monte Carlo steps done (over restarts after edits too)."))
		((long,stepsBefore,0,Attr::readonly,"Steps of the relaxations before the last restart after an edit."))
		((int,restarts,0,Attr::readonly,"Restarts from the bodies' poses after an edit of them."))
		((bool,converged,false,Attr::readonly,"Whether the relaxation has converged."))
		((Real,meanOverlap,NaN,Attr::readonly,"Mean relative overlap eps of the last step (-)."))
		((Real,packingFraction,NaN,Attr::readonly,"Volume of the particles / volume of the domain (-)."))
		((Vector3r,domainMin,Vector3r::Constant(NaN),Attr::readonly,"Lower corner of the domain now [m]."))
		((Vector3r,domainMax,Vector3r::Constant(NaN),Attr::readonly,"Upper corner of the domain now [m]."))
		((vector<Body::id_t>,bodyIds,,Attr::readonly,"The bodies relaxed, in the relaxation's particle order."))
		((string,snapshot,"",Attr::hidden,"The relaxation's state at O.save (MonteCarloPacking.save_state), base64: a scene may be saved as XML."))
		,
		/*ctor*/,
		/*py*/ .def("reset",&PolyEllipsoidMC::reset,"Forget the relaxation: the next step starts a new one from the bodies' current poses, with the options as they are then.")
		.def("saveState",&PolyEllipsoidMC::saveState_py,"The relaxation's state as bytes (polyell's MonteCarloPacking.save_state): what a checkpoint keeps.")
		.def("loadState",&PolyEllipsoidMC::loadState_py,"Continue from saveState()'s bytes (same bodies, options and thread count): the relaxation goes on bitwise as the one that wrote them. ValueError naming the mismatch.")
	);
	// clang-format on
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(PolyEllipsoidMC);

} // namespace yade
