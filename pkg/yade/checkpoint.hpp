// SPDX-License-Identifier: MIT
// The GlobalEngines' checkpoints (PolyEllipsoidDeposition, PolyEllipsoidMC), written once: the
// state of the polyell engine behind a YADE engine as base64 text at O.save, as Python bytes
// for saveState(), and loadState(), which resets the YADE engine, keeps the bytes as its
// snapshot and starts from them at once, so a snapshot that does not fit is refused at the
// load (ValueError naming the mismatch) rather than at the next step.
//
// An Engine has `scene`, the string attribute `snapshot`, reset() and the private start()
// (builds the polyell engine from the bodies and, if any, the snapshot) and writeBack()
// (poses to the bodies), and is a friend of EngineCheckpoint. Core is the polyell engine
// (DemScene, MonteCarloPacking): save_state() -> std::string.
#pragma once

#include <core/Omega.hpp>
#include <core/Scene.hpp>

#include <memory>
#include <stdexcept>
#include <string>

#include "PolyEllipsoid.hpp"
#include "yade/convert.hpp"

namespace yade {

struct EngineCheckpoint {
	/// preSave: the running engine's state into `snapshot` (unchanged before the first step).
	template <class Core> static void keep(const std::shared_ptr<Core>& core, std::string& snapshot)
	{
		if (core) snapshot = polyell::yade_bridge::toBase64(core->save_state());
	}
	/// saveState(): std::runtime_error `not_started` before the first step.
	template <class Core> static boost::python::object save(const std::shared_ptr<Core>& core, const char* not_started)
	{
		if (!core) throw std::runtime_error(not_started);
		return toPyBytes(core->save_state());
	}
	/// loadState(bytes).
	template <class Engine> static void load(Engine& e, const boost::python::object& bytes)
	{
		const std::string blob = fromPyBytes(bytes);
		e.scene                = Omega::instance().getScene().get();
		e.reset();
		e.snapshot = polyell::yade_bridge::toBase64(blob);
		e.start(); // refuses a snapshot that does not fit, now
		e.writeBack();
	}
};

} // namespace yade
