# SPDX-License-Identifier: MIT
"""A script's parameters as one table: name, default, unit, help (and how to parse it). The
table builds the argparse parser, fills summary.json's "parameters", and --resume takes the
checkpointed run's values from it. Physical defaults are read from the C++ structs'
value classes (``polyell.Material()``, ``McOptions()``, ``SceneOptions()``, ``RestCriterion()``),
so a default is written once, in pkg/.

    PARAMETERS = (
        Parameter("n", 500, "", "number of particles", positive(int)),
        Parameter("tolerance", McOptions().tolerance, "-", "mean relative overlap at convergence",
                  positive(float)),
    )
    args = parse(parser("mc_relax.py", __doc__, PARAMETERS), argv)
"""
from __future__ import annotations

import argparse
import math
import os
from dataclasses import dataclass

__all__ = ["Parameter", "checked", "in_range", "non_negative", "outputs", "parse", "parser",
           "positive", "recorded"]


@dataclass(frozen=True)
class Parameter:
    """One option --<name with dashes>. unit: SI unit ("-" dimensionless, "" none: a name, a
    count, a path); kind: argparse type (default str); choices; flag: a store_true switch;
    dest: the attribute name when not ``name``; resumable: --resume takes it from the
    checkpoint (False for what names a run: --out, --resume)."""

    name: str
    default: object
    unit: str
    help: str
    kind: object = None
    choices: tuple | None = None
    flag: bool = False
    dest: str | None = None
    metavar: str | None = None
    resumable: bool = True

    @property
    def option(self) -> str:
        return "--" + self.name.replace("_", "-")

    @property
    def attribute(self) -> str:
        return self.dest or self.name


def checked(kind, test, what):
    """argparse type: parse with ``kind``, then require ``test``; the message names the value."""
    def parse_value(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a valid {kind.__name__}") from None
        if isinstance(v, float) and not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{text!r} is not finite")
        if not test(v):
            raise argparse.ArgumentTypeError(f"{text!r} must be {what}")
        return v
    parse_value.__name__ = kind.__name__
    return parse_value


def positive(kind):
    return checked(kind, lambda v: v > 0, "> 0")


def non_negative(kind):
    return checked(kind, lambda v: v >= 0, ">= 0")


def in_range(lo, hi, *, lo_open=True, hi_open=True):
    """float in the interval (lo, hi), brackets as asked."""
    def test(v):
        return (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    text = f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    return checked(float, test, text)


def parser(prog: str, doc: str, table) -> argparse.ArgumentParser:
    """The argparse parser of a table; each help ends with the unit and the default."""
    p = argparse.ArgumentParser(prog=prog, description=(doc or "").split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    for par in table:
        text = par.help + (f" ({par.unit})" if par.unit else "")
        kw = {"dest": par.attribute, "help": text}
        if par.flag:
            p.add_argument(par.option, action="store_true", **kw)
            continue
        if par.kind is not None:
            kw["type"] = par.kind
        if par.choices is not None:
            kw["choices"] = par.choices
        if par.metavar is not None:
            kw["metavar"] = par.metavar
        p.add_argument(par.option, default=par.default, **kw)
    return p


def parse(p: argparse.ArgumentParser, argv, table):
    """p.parse_args(argv); with --resume DIR (a table entry named "resume"), the options not
    given on the command line take the values of DIR/checkpoint/state.json's "parameters" (the
    resumable ones), so ``--resume DIR`` alone continues the same run, and --out defaults to
    DIR. ValueError naming the file when the checkpoint cannot be read."""
    from polyell import io  # noqa: PLC0415

    args = p.parse_args(argv)
    if not getattr(args, "resume", None):
        return args
    path = os.path.join(args.resume, "checkpoint", "state.json")
    params = io.read_summary(path, required=("parameters",))["parameters"]
    if not isinstance(params, dict):
        raise ValueError(f"{path}: 'parameters' is not an object")
    resumable = {par.attribute for par in table if par.resumable}
    p.set_defaults(**{k: v for k, v in params.items() if k in resumable})
    p.set_defaults(out=None)
    args = p.parse_args(argv)
    if args.out is None:
        args.out = args.resume
    return args


def recorded(args, table) -> dict:
    """{attribute: value} of every table entry: summary.json's "parameters" (and what --resume
    reads back)."""
    return {par.attribute: getattr(args, par.attribute) for par in table}


def outputs(steps: str, note: str = "") -> tuple:
    """The entries every script shares: checkpoints, --resume, VTK snapshots, quiet. steps:
    what a step is ("MC", "DEM"); note: added to the checkpoint and snapshot help."""
    extra = f"; {note}" if note else ""
    return (
        Parameter("checkpoint_every", 0, "steps", f"{steps} steps between checkpoints in "
                  f"DIR/checkpoint (0: none{extra})", non_negative(int)),
        Parameter("resume", None, "", "continue from DIR/checkpoint (written by "
                  "--checkpoint-every) exactly where it was; options not given take the "
                  "checkpointed run's values, --out is DIR", metavar="DIR", resumable=False),
        Parameter("vtk_every", 0, "steps", f"{steps} steps between VTK snapshots in DIR/vtk (0: "
                  f"final state only{extra})", non_negative(int)),
        Parameter("no_vtk", False, "", "skip the final VTK files", flag=True),
        Parameter("vtk_resolution", 8, "", "latitude bands of each particle's VTK surface mesh "
                  "(2 r^2 - 2 r + 2 points, 4 r (r - 1) triangles a particle)",
                  checked(int, lambda v: 2 <= v <= 256, "in [2, 256]")),
        Parameter("vtk_compressor", "zlib", "", "compression of the VTK XML files: zlib (every "
                  "ParaView), lzma (ParaView >= 5.6, smaller, slower) or none",
                  choices=("zlib", "lzma", "none")),
        Parameter("quiet", False, "", "no progress lines", flag=True),
    )
