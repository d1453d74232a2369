# SPDX-License-Identifier: MIT
"""One interface over polyell's two engines, as the YADE driver needs it.

    advance(k)        up to k engine steps; returns the number taken
    finished()        None while running, else the stop reason ("rest", "converged", ...)
    state()           (centroids, q_shape, velocities or None, angular velocities or None)
    set_state(...)    push edited centroids / orientations (user moved bodies in O.bodies)
    remove(particles) drop particles (user deleted their bodies)
    time_per_call(k)  the O.dt that makes O.time the engine's time (DEM: s, MC: steps)
    plot_data()       scalars for yade.plot
    progress()        a one-line status
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["DemAdapter", "adapter_for"]


class DemAdapter:
    kind = "dem"

    def __init__(self, scene, semi_axes=None, max_speed=None, unbalanced_force=1e-2,
                 max_steps=1_000_000, check_every=50):
        self.scene = scene
        if semi_axes is None:
            semi_axes = getattr(scene, "semi_axes", None)
        if semi_axes is None:
            raise ValueError("semi_axes are needed for a DemScene without a semi_axes property")
        self._semi_axes = np.asarray(semi_axes, float).reshape(-1, 6)
        self.max_speed = max_speed
        self.unbalanced_force = unbalanced_force
        self.max_steps = int(max_steps)
        self.check_every = max(1, int(check_every))
        self.steps0 = int(scene.iteration)
        self.reason = None

    @property
    def semi_axes(self):
        return self._semi_axes

    @property
    def steps(self) -> int:
        return int(self.scene.iteration)

    def advance(self, k: int) -> int:
        """Up to k steps with the engine's own rest test (DemScene.run_to_rest, every
        check_every steps); a blow-up raises RuntimeError naming the particle."""
        k = min(int(k), self.steps0 + self.max_steps - self.steps)
        if k <= 0:
            self.reason = "step_cap"
            return 0
        before = self.steps
        run_to_rest = getattr(self.scene, "run_to_rest", None)
        if run_to_rest is None:
            self.scene.step(k)
            at_rest = self._at_rest()
        else:
            message = str(run_to_rest(max_speed=self.max_speed,
                                      unbalanced_force=self.unbalanced_force, max_steps=k,
                                      check_every=min(self.check_every, k)))
            if message.startswith("blow_up"):
                raise RuntimeError(f"DEM run stopped: {message}")
            at_rest = message == "rest"
        if at_rest:
            self.reason = "rest"
        elif self.steps >= self.steps0 + self.max_steps:
            self.reason = "step_cap"
        return self.steps - before

    def _at_rest(self) -> bool:
        vmax = self.max_speed
        if vmax is None or vmax < 0:
            d = 2.0 * float(np.mean(np.max(self.semi_axes, axis=1)))
            vmax = 1e-2 * math.sqrt(9.81 * d)
        return (float(self.scene.max_speed()) < vmax
                and float(self.scene.unbalanced_force()) < self.unbalanced_force)

    def finished(self):
        return self.reason

    def state(self):
        s = self.scene
        return (np.asarray(s.positions, float), np.asarray(s.orientations, float),
                np.asarray(s.velocities, float), np.asarray(s.angular_velocities, float))

    def set_state(self, positions=None, orientations=None, velocities=None, angular_velocities=None):
        for name, value in (("positions", positions), ("orientations", orientations),
                            ("velocities", velocities), ("angular_velocities", angular_velocities)):
            if value is None:
                continue
            _assign(self.scene, name, np.ascontiguousarray(value, dtype=float))
        self.reason = None

    def time_per_call(self, k: int) -> float:
        return float(self.scene.dt) * k

    def plot_data(self) -> dict:
        e = self.scene.energy()
        out = {k: float(v) for k, v in dict(e).items() if np.isscalar(v)}
        out["unbalanced"] = float(self.scene.unbalanced_force())
        out["max_speed"] = float(self.scene.max_speed())
        return out

    def progress(self) -> str:
        e = dict(self.scene.energy())
        ek = e.get("kinetic", float("nan"))
        return (f"DEM step {self.steps}  t={float(self.scene.time):.4g} s  Ek={ek:.4g} J  "
                f"max|v|={float(self.scene.max_speed()):.3g} m/s  "
                f"unbalanced={float(self.scene.unbalanced_force()):.3g}")

    def budget_fraction(self) -> float:
        return (self.steps - self.steps0) / max(1, self.max_steps)

    def steps_left(self):
        return None  # no honest forecast of when a deposit comes to rest


def _assign(obj, name: str, value) -> None:
    """obj.name = value, or obj.set_name(value) / the C++ spelling set_centroids."""
    aliases = {"positions": ("positions", "centroids")}.get(name, (name,))
    for a in aliases:
        setter = getattr(obj, "set_" + a, None)
        if callable(setter):
            setter(value)
            return
    try:
        setattr(obj, name, value)
    except AttributeError:
        raise RuntimeError(f"{type(obj).__name__} does not allow setting {name}") from None


def adapter_for(engine, **options):
    name = type(engine).__name__
    if name == "DemScene":
        return DemAdapter(engine, **options)
    raise TypeError(f"expected a polyell DemScene (the Monte Carlo relaxation runs in the "
                    f"PolyEllipsoidMC GlobalEngine: polyell.yade.monte_carlo), got {name}")
