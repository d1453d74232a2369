# SPDX-License-Identifier: MIT
"""Plots of the packing metrics (matplotlib, Agg canvas; no pyplot, no global state).

Every function draws into a new Figure (or into ``ax`` when given), optionally saves it as
PNG to ``path``, and returns the Figure. Inputs are the result objects of polyell.metrics
or plain arrays.
"""
from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from polyell.assembly import size_pdf

__all__ = [
    "plot_chain_lengths",
    "plot_coordination_histogram",
    "plot_fabric_rose",
    "plot_force_network",
    "plot_packing_profile",
    "plot_rdf",
    "plot_size_distribution",
    "save_figure",
]

_PLANES = {"xz": (0, 2), "yz": (1, 2), "xy": (0, 1)}


def _figure(ax, figsize=(5.0, 4.0), polar=False):
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=figsize, dpi=100)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1, projection="polar" if polar else None)


def save_figure(fig, path) -> None:
    """Write ``fig`` as PNG (150 dpi, tight bounding box)."""
    if fig.canvas is None or not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fig.savefig(path, dpi=150, bbox_inches="tight", format="png")


def _finish(fig, path):
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_size_distribution(size_distribution, *, bins=30, ax=None, path=None, label="sample"):
    """Histogram (density) of a ``metrics.SizeDistribution`` sample with the analytic
    truncated log-normal pdf and the KS statistic in the legend."""
    sd = size_distribution
    fig, ax = _figure(ax)
    ax.hist(sd.radii, bins=bins, range=(sd.r_min, sd.r_max), density=True, alpha=0.5,
            label=f"{label} (n = {len(sd.radii)})")
    r = np.linspace(sd.r_min, sd.r_max, 400)
    ax.plot(r, size_pdf(r, r0=sd.r0, sigma=sd.sigma, r_min=sd.r_min, r_max=sd.r_max), "k-",
            label=f"truncated log-normal\nKS D = {sd.ks_statistic:.3f}, p = {sd.p_value:.2g}")
    ax.set_xlabel("size r (major semi-length), m")
    ax.set_ylabel("probability density, 1/m")
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_rdf(curves, *, ax=None, path=None, r_max=None):
    """g(r) overlays. ``curves``: dict label -> ``metrics.Rdf`` (or (r, g) pair)."""
    fig, ax = _figure(ax, figsize=(6.0, 4.0))
    for label, c in curves.items():
        r, g = (c.r, c.g) if hasattr(c, "g") else c
        ax.plot(r, g, lw=1.0, label=label)
    ax.axhline(1.0, color="0.6", lw=0.5)
    ax.set_xlabel("r / <d>")
    ax.set_ylabel("g(r)")
    if r_max is not None:
        ax.set_xlim(0.0, r_max)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_packing_profile(profiles, *, ax=None, path=None, interior=None):
    """Packing fraction vs height with one-sigma error bars. ``profiles``: dict label ->
    ``metrics.FractionProfile``; ``interior``: optional (lo, hi) heights to shade."""
    fig, ax = _figure(ax, figsize=(4.0, 5.0))
    for label, p in profiles.items():
        ax.errorbar(p.value, p.centres, xerr=p.standard_error, fmt="-o", ms=2, lw=1, label=label)
    if interior is not None:
        ax.axhspan(interior[0], interior[1], color="0.9", zorder=0, label="interior")
    ax.set_xlabel("packing fraction")
    ax.set_ylabel("height, m")
    ax.set_xlim(0.0, 1.0)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_coordination_histogram(coordinations, *, without_rattlers=False, ax=None, path=None):
    """Bars of the fraction of particles with Z contacts. ``coordinations``: dict label ->
    ``metrics.Coordination``."""
    fig, ax = _figure(ax)
    k = len(coordinations)
    width = 0.8 / max(k, 1)
    for s, (label, c) in enumerate(coordinations.items()):
        h = c.histogram_without_rattlers if without_rattlers else c.histogram
        mean = c.mean_without_rattlers if without_rattlers else c.mean
        z = np.arange(len(h))
        note = "no rigid backbone" if mean is None else f"<Z> = {mean:.2f}"
        ax.bar(z - 0.4 + width * (s + 0.5), h, width=width, label=f"{label} ({note})")
    ax.set_xlabel("contacts Z" + (" (rattlers removed)" if without_rattlers else ""))
    ax.set_ylabel("fraction of particles")
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_fabric_rose(directions, *, plane="xz", bins=36, weights=None, ax=None, path=None,
                     label=None):
    """Rose diagram of directions (m, 3) projected on ``plane`` ("xz", "yz" or "xy"):
    a polar histogram of the in-plane angle, sign-free (each direction counted at theta and
    theta + pi), normalised to a mean of 1."""
    if plane not in _PLANES:
        raise ValueError(f"plane must be one of {sorted(_PLANES)}, got {plane!r}")
    d = np.asarray(directions, dtype=float).reshape(-1, 3)
    u, v = _PLANES[plane]
    keep = np.hypot(d[:, u], d[:, v]) > 1e-12
    theta = np.arctan2(d[keep, v], d[keep, u])
    w = None if weights is None else np.asarray(weights, dtype=float)[keep]
    half = math.pi / bins  # bins centred on multiples of the bin width (0 deg included)
    theta = (np.concatenate([theta, theta + math.pi]) + half) % (2 * math.pi) - half
    w = None if w is None else np.concatenate([w, w])
    h, edges = np.histogram(theta, bins=bins, range=(-half, 2 * math.pi - half), weights=w)
    h = h / h.mean() if h.mean() > 0 else h
    fig, ax = _figure(ax, figsize=(4.0, 4.0), polar=True)
    ax.bar(edges[:-1], h, width=edges[1] - edges[0], align="edge", alpha=0.6, edgecolor="k", lw=0.3)
    ax.set_title(label or f"rose, {plane} plane ({plane[0]} = 0 deg)", fontsize=9)
    return _finish(fig, path)


def plot_chain_lengths(chains, *, ax=None, path=None):
    """Length distribution (particles per chain) of force chains. ``chains``: dict label ->
    ``metrics.ForceChains``; bars give the number of chains of each length."""
    fig, ax = _figure(ax)
    k = len(chains)
    width = 0.8 / max(k, 1)
    for s, (label, fc) in enumerate(chains.items()):
        lengths = np.asarray(fc.lengths, dtype=int)
        counts = np.bincount(lengths) if len(lengths) else np.zeros(1)
        x = np.arange(len(counts))
        ax.bar(x - 0.4 + width * (s + 0.5), counts, width=width,
               label=f"{label} ({fc.count} chains, {fc.chain_particles} particles)")
    ax.set_xlabel("chain length (particles)")
    ax.set_ylabel("chains")
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_force_network(positions, *, i, j, force, strong_only=True, chains=None, plane="xz",
                       box_lo=None, box_size=None, periodic=False, max_width=4.0, ax=None,
                       path=None, title=None):
    """The force network: a segment between the centroids of each particle contact, width
    proportional to |f| (max_width points for the largest). ``strong_only`` keeps the contacts
    above the mean force. ``chains`` (a ``metrics.ForceChains``) colours chain links red.
    Periodic: segments are drawn from i to the nearest image of j."""
    if plane not in _PLANES:
        raise ValueError(f"plane must be one of {sorted(_PLANES)}, got {plane!r}")
    x = np.asarray(positions, dtype=float)
    i = np.asarray(i)
    j = np.asarray(j)
    f = np.linalg.norm(np.asarray(force, dtype=float).reshape(-1, 3), axis=1)
    particle = j >= 0
    mean = f[particle].mean() if particle.any() else 0.0
    keep = particle & ((f > mean) if strong_only else True)
    a = x[i[keep]]
    d = x[j[keep]] - a
    if periodic and box_size is not None:
        size = np.asarray(box_size, dtype=float)
        d -= size * np.round(d / size)
    u, v = _PLANES[plane]
    segs = np.stack([a[:, [u, v]], (a + d)[:, [u, v]]], axis=1)
    fk = f[keep]
    widths = max_width * fk / fk.max() if len(fk) and fk.max() > 0 else np.ones(len(fk))
    colors = np.full(len(fk), "0.2", dtype=object)
    if chains is not None:
        colors[np.asarray(chains.link)[keep]] = "tab:red"
    fig, ax = _figure(ax, figsize=(6.0, 6.0))
    ax.add_collection(LineCollection(segs, linewidths=widths, colors=list(colors), capstyle="round"))
    if box_lo is not None and box_size is not None:
        lo = np.asarray(box_lo, dtype=float)
        size = np.asarray(box_size, dtype=float)
        ax.set_xlim(lo[u], lo[u] + size[u])
        ax.set_ylim(lo[v], lo[v] + size[v])
    elif len(segs):
        pts = segs.reshape(-1, 2)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.05 * max(float((hi - lo).max()), 1e-12)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{plane[0]}, m")
    ax.set_ylabel(f"{plane[1]}, m")
    n_chain = 0 if chains is None else chains.count
    ax.set_title(title or f"{'strong ' if strong_only else ''}force network: {keep.sum()} contacts"
                 + (f", {n_chain} chains" if chains is not None else ""), fontsize=9)
    return _finish(fig, path)
