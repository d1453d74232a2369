# SPDX-License-Identifier: MIT
"""Implementation of polyell.yade (the YADE bridge): frames, bodies, plugin, relaxation,
deposition, measure, cli, native. Import polyell.yade, not these modules, from user scripts."""
