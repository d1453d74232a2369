# SPDX-License-Identifier: MIT
"""The YADE side of a polyell run: a PyRunner that advances polyell's engine.

Each YADE iteration (O.step(), one turn of O.run(), a frame of "play" in the GUI) calls
Driver.tick() once, which takes ``substeps`` engine steps. Calling Python costs ~40 us, more
than a DEM step, hence many steps per call; writing a body's pos+ori costs ~2 us, hence
O.bodies follows every ``sync_period`` calls and always when the run stops (rest or
convergence, the last iteration of O.run(N), O.step()).

Time: O.dt is set to the engine time one call advances (DEM: dt x substeps in s; Monte
Carlo: substeps, so O.time counts MC steps); O.iter counts calls.

User edits between runs: at the first call of a run (a new O.run / O.step, or a gap in
wall-clock time after a pause in the GUI) the bodies are compared with what was last
written; moved or turned bodies are pushed to the engine, deleted bodies stop the run with
a message naming them (polyell.yade.rebuild() then restarts the engine without them).
"""
from __future__ import annotations

import json
import time

import numpy as np

from polyell.yade_bridge.adapters import adapter_for
from polyell.yade_bridge.bodies import DeletedBodiesError, Mirror

__all__ = ["Driver", "RECIPE_TAG", "attach", "current", "rebuild", "run",
           "set_current", "sync", "tick"]

RECIPE_TAG = "polyell.recipe"
_COMMAND = "import polyell.yade_bridge.driver as _polyell_driver; _polyell_driver.tick()"
_current: "Driver | None" = None


class Driver:
    """Advances one polyell engine from YADE and keeps O.bodies as its mirror."""

    def __init__(self, adapter, mirror: Mirror, substeps: int, sync_period: int,
                 plot_period: int, progress_seconds: float, factory=None, quiet=False):
        if substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        if sync_period < 1:
            raise ValueError(f"sync_period must be >= 1, got {sync_period!r}")
        self.adapter = adapter
        self.mirror = mirror
        self.substeps = int(substeps)
        self.sync_period = int(sync_period)
        self.plot_period = int(plot_period)
        self.progress_seconds = float(progress_seconds)
        self.factory = factory  # callable(positions, orientations, vel, angvel, semi_axes) -> engine
        self.quiet = quiet
        self.calls = 0
        self.syncs = 0
        self.edits_pushed = 0
        self.error: BaseException | None = None
        self.wall_seconds = 0.0
        self._last_iter = None
        self._last_stop_at = None
        self._last_wall = 0.0
        self._mean_call = 0.0
        self._last_progress = time.perf_counter()
        self._started = None
        self._run_ended = False  # the last tick ended a run: check for user edits first

    # ---------------------------------------------------------------- the PyRunner body

    def tick(self) -> None:
        from yade import wrapper  # noqa: PLC0415

        O = wrapper.Omega()
        t0 = time.perf_counter()
        if self._started is None:
            self._started = t0
        it, stop_at = int(O.iter), int(O.stopAtIter)
        try:
            new_run = (self._run_ended or self._last_iter is None or it != self._last_iter + 1
                       or stop_at != self._last_stop_at
                       or t0 - self._last_wall > max(0.5, 20 * self._mean_call))
            if new_run:
                self._run_ended = False
                self._check_engines(O)
                self.push_edits()
            if self.adapter.finished():
                self.sync()
                self._run_ended = True
                O.pause()
                return
            taken = self.adapter.advance(self.substeps)
            if taken > 0:  # YADE adds O.dt to O.time after the engines ran: O.time stays exact
                O.dt = self.adapter.time_per_call(taken)
            self.calls += 1
            done = self.adapter.finished()
            last = stop_at < 0 or (stop_at > 0 and it + 1 >= stop_at)
            if done or last or self.calls % self.sync_period == 0:
                self.sync()
            self._run_ended = bool(done or last)
            if self.plot_period > 0 and (self.calls % self.plot_period == 0 or done):
                self._plot(O)
            now = time.perf_counter()
            if not self.quiet and (done or now - self._last_progress >= self.progress_seconds):
                self._last_progress = now
                self._print_progress(now, done)
            if done:
                O.pause()
        except BaseException as e:  # noqa: BLE001  (recorded, then YADE stops the run)
            self.error = e
            O.pause()
            raise
        finally:
            t1 = time.perf_counter()
            self.wall_seconds += t1 - t0
            self._mean_call = 0.9 * self._mean_call + 0.1 * (t1 - t0) if self.calls > 1 else t1 - t0
            self._last_iter, self._last_stop_at, self._last_wall = it, stop_at, t1

    def _print_progress(self, now: float, done) -> None:
        elapsed = now - (self._started or now)
        steps_done = max(1, self.adapter.steps - self.adapter.steps0)
        per_step = self.wall_seconds / steps_done
        left = self.adapter.steps_left()
        if done:
            tail = f"  -> {done}"
        elif left is not None:
            tail = f"  ETA ~{left * per_step:.0f} s ({left:.0f} steps)"
        else:
            budget = self.adapter.max_steps - steps_done
            tail = f"  (at most {budget * per_step:.0f} s left in the step budget)"
        print(f"[polyell] {self.adapter.progress()}  wall {elapsed:.1f} s{tail}", flush=True)

    def _plot(self, O) -> None:
        from yade import plot  # noqa: PLC0415

        data = self.adapter.plot_data()
        plot.addData(i=O.iter, t=O.time, steps=self.adapter.steps, **data)

    def _check_engines(self, O) -> None:
        for e in O.engines:
            if type(e).__name__ in ("NewtonIntegrator", "RungeKuttaCashKarp54Integrator"):
                raise RuntimeError(
                    f"O.engines contains a {type(e).__name__}: it would move polyell's bodies "
                    "behind the engine's back. Remove it (polyell's driver integrates them).")

    # ---------------------------------------------------------------- state transfer

    def sync(self) -> None:
        """Engine -> O.bodies now."""
        pos, ori, vel, ang = self.adapter.state()
        self.mirror.write(pos, ori, vel, ang)
        self.syncs += 1

    def push_edits(self) -> int:
        """Bodies the user moved/turned since the last sync -> engine. Returns how many."""
        moved, state = self.mirror.edits()
        if len(moved) == 0:
            return 0
        pos_b, ori_b = state[0], state[1]
        pos, ori, vel, ang = self.adapter.state()
        pos, ori = pos.copy(), ori.copy()
        pos[moved], ori[moved] = pos_b[moved], ori_b[moved]
        if vel is not None:
            vel, ang = vel.copy(), ang.copy()
            vel[moved], ang[moved] = state[2][moved], state[3][moved]
        self.adapter.set_state(positions=pos, orientations=ori, velocities=vel,
                               angular_velocities=ang)
        self.edits_pushed += len(moved)
        if not self.quiet:
            print(f"[polyell] pushed user edits of {len(moved)} bod{'y' if len(moved) == 1 else 'ies'} "
                  f"(particles {moved[:10].tolist()}{'...' if len(moved) > 10 else ''}) to the engine",
                  flush=True)
        self.mirror.write(pos, ori, vel, ang)
        return len(moved)

    def rebuild(self) -> list[int]:
        """Restart the engine from the bodies left in O.bodies (after deletions)."""
        try:
            self.mirror.read()
            return []
        except DeletedBodiesError as e:
            gone = e.particles
        if self.factory is None:
            raise RuntimeError("this engine cannot be rebuilt (no factory)")
        pos, ori, vel, ang = self.adapter.state()
        keep = np.setdiff1d(np.arange(self.mirror.n), gone)
        self.mirror.drop(gone)
        engine = self.factory(pos[keep], ori[keep], None if vel is None else vel[keep],
                              None if ang is None else ang[keep], self.mirror.semi_axes)
        options = {k: getattr(self.adapter, k) for k in ("max_steps",)}
        old = self.adapter
        self.adapter = adapter_for(engine, semi_axes=self.mirror.semi_axes, **options)
        for k in ("max_speed", "unbalanced_force", "check_every", "_rebuild", "tolerance"):
            if hasattr(old, k):
                setattr(self.adapter, k, getattr(old, k))
        self.mirror.save_tags(self.adapter.kind)
        self.push_edits()
        return list(gone)


# ------------------------------------------------------------------------ module-level API

def tick() -> None:
    """PyRunner entry point; after O.load() in a new session it first reattaches the engine."""
    if _current is None:
        from polyell.yade import reattach  # noqa: PLC0415

        reattach()
    _current.tick()


def set_current(drv: "Driver") -> None:
    global _current
    _current = drv


def current() -> Driver:
    if _current is None:
        raise RuntimeError("no polyell engine is attached (call polyell.yade.attach first)")
    return _current


def attach(engine, *, semi_axes=None, density=2650.0, material=None, container=None,
           substeps: int = 100, sync_period: int = 10, plot_period: int = 10,
           progress_seconds: float = 5.0, factory=None, extra_engines=(), quiet=False,
           color=(0.85, 0.6, 0.3), recipe=None, open_top: bool = True,
           **stop_options) -> Driver:
    """Mirror a polyell engine in O.bodies and drive it from O.engines.

    engine: polyell.DemScene or polyell.MonteCarloPacking. semi_axes: (n, 6), needed when the
    engine does not expose them. density (kg/m^3) and material (a YADE FrictMat; made from
    density when None) give the bodies' mass and drawing material. container: (lo, hi) of a
    box drawn as YADE Box walls (without a lid if open_top), or None. substeps: engine steps per YADE iteration;
    sync_period: iterations between O.bodies updates; plot_period: iterations between
    yade.plot points (0: none); progress_seconds: wall seconds between progress lines.
    stop_options: DEM max_speed (m/s), unbalanced_force (-), max_steps; MC max_steps.
    O.engines becomes [PyRunner(polyell), *extra_engines]. recipe: JSON-able description
    of how to rebuild the engine from the bodies' state (stored in O.tags; see reattach).
    """
    global _current
    from yade import wrapper  # noqa: PLC0415

    O = wrapper.Omega()
    adapter = adapter_for(engine, semi_axes=semi_axes, **stop_options)
    if material is None:
        from polyell.yade_bridge.bodies import make_material  # noqa: PLC0415

        material = make_material(density=density, young=1e8, poisson=0.25, friction=0.5,
                                 label="polyell")
    mirror = Mirror(adapter.semi_axes, density, material, color=color)
    pos, ori, vel, ang = adapter.state()
    mirror.build(pos, ori, vel, ang)
    if container is not None:
        mirror.add_container(container[0], container[1], open_top=open_top)
    mirror.save_tags(adapter.kind)
    drv = Driver(adapter, mirror, substeps, sync_period, plot_period, progress_seconds,
                 factory=factory, quiet=quiet)
    O.engines = [wrapper.PyRunner(command=_COMMAND, iterPeriod=1, initRun=True, label="polyell")]
    O.engines = O.engines + list(extra_engines)
    O.dt = adapter.time_per_call(substeps)
    if recipe is not None:
        recipe = dict(recipe, substeps=substeps, sync_period=sync_period, plot_period=plot_period,
                      progress_seconds=progress_seconds, stop_options=stop_options)
        O.tags[RECIPE_TAG] = json.dumps(recipe)
    _current = drv
    return drv


def run(iterations: int | None = None) -> str:
    """O.run() (or O.run(iterations)) and wait; returns the stop reason, raises on failure."""
    from yade import wrapper  # noqa: PLC0415

    O = wrapper.Omega()
    drv = current()
    drv.error = None
    # Edits and foreign engines are checked here, in the caller's thread, so that a refusal
    # is a plain exception rather than an error inside YADE's simulation thread.
    drv._check_engines(O)
    drv.push_edits()
    drv._run_ended = False
    try:
        if iterations is None:
            O.run()
        else:
            O.run(int(iterations))
        # Poll instead of O.wait(): the main thread then runs Python often enough for
        # SIGINT/SIGTERM handlers (they pause the run; see polyell.yade_bridge.cli).
        app = _qt_application()
        while O.running:
            if app is not None:
                app.processEvents()  # keep YADE's 3D view live while the script waits
            time.sleep(0.02)
        O.wait()  # re-raises an exception of the simulation thread
    except BaseException:
        if drv.error is not None:
            raise drv.error from None
        raise
    if drv.error is not None:
        raise drv.error
    drv.sync()
    drv._run_ended = True
    return drv.adapter.finished() or "paused"


def _qt_application():
    """The running QApplication when YADE has its GUI up, else None."""
    import sys  # noqa: PLC0415

    widgets = sys.modules.get("PyQt5.QtWidgets")
    return widgets.QApplication.instance() if widgets is not None else None


def sync() -> None:
    current().sync()


def rebuild() -> list[int]:
    """Restart the attached engine from the remaining bodies; returns the particles dropped."""
    return current().rebuild()

