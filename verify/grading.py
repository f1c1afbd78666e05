"""The fine zone of a graded verification mesh, from the rigid-geometry gap model.

The teeth that engage are fine, the others coarse (mesh.assemble.graded_zones). The fine
zone around each major axis spans the wave-generator angles phi at which the rigid gap
model's clearance (gear.gap) is below `FINE_CLEARANCE_MM`, plus `MARGIN_PITCHES` tooth
pitches on each side:

    fine_sector_deg = 2 (max{phi : H(phi) < FINE_CLEARANCE_MM} + MARGIN_PITCHES 360 / Z_f).

On the seed (Z_f 170) the rigid clearance is negative up to 12.9 deg and the FE contact has
reached tooth 5 (12.7 deg) at most (teeth 0-3 on the bearing); the rule gives
2 (21.3 + 4.2) = 51 deg. A tooth in
contact outside the fine zone is reported (`coarse_contact_findings`), so a design whose FE
contact reaches further than its rigid clearance says is not silently meshed coarse there.

A fatigue check needs a mesh periodic by tooth pitches (verify.fatigue), so with a fatigue
limit the ring is not graded. A case's own `[mesh] fine_sector_deg` is kept
(360: every tooth fine).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from common.errors import InputError
from gear.checks import Finding
from gear.gap import GapResult
from mesh import MeshOptions

FINE_CLEARANCE_MM = 0.01
"""Rigid clearance (mm) below which a tooth position is meshed fine: twice the depth of the
method's interference, -0.005 mm."""
MARGIN_PITCHES = 2
"""Tooth pitches added on each side of the fine zone."""
FULL_CIRCLE_DEG = 360.0
NEGLIGIBLE_FORCE = 1e-6
"""A tooth force below this fraction of the largest is round-off, not contact."""


def engaged_sector_deg(gap: GapResult, teeth_flexspline: int) -> float:
    """Total angle (deg) of the fine zone around a major axis (module docstring)."""
    phi = gap.phi_rad[gap.clearance_mm < FINE_CLEARANCE_MM]
    reach = float(np.max(phi)) if phi.size else 0.0
    return min(2.0 * (np.degrees(reach) + MARGIN_PITCHES * FULL_CIRCLE_DEG / teeth_flexspline), FULL_CIRCLE_DEG)


def graded_mesh_options(options: MeshOptions, gap: GapResult, teeth_flexspline: int,
                        fatigue: bool) -> MeshOptions:
    """`options` with the fine zone of the gap model, unless they set one or a fatigue check
    needs the ungraded ring (module docstring).

    Raises
    ------
    InputError
        `fine_sector_deg` below 360 deg together with a fatigue check.
    """
    if fatigue:
        if options.fine_sector_deg is not None and options.fine_sector_deg < FULL_CIRCLE_DEG:
            raise InputError("mesh.fine_sector_deg", options.fine_sector_deg,
                             "360 (or not set) with a fatigue check (material.fatigue_limit_mpa): the stress "
                             "history over a turn needs a mesh periodic by tooth pitches")
        return options
    if options.fine_sector_deg is not None:
        return options
    return dataclasses.replace(options, fine_sector_deg=engaged_sector_deg(gap, teeth_flexspline))


def coarse_contact_findings(tooth_forces_n: dict[int, float], coarse_teeth: set[int]) -> list[Finding]:
    """A warning naming the teeth meshed coarse that carry a circular-spline contact force
    (N, full face width) above `NEGLIGIBLE_FORCE` of the largest tooth force, with the largest one."""
    floor = NEGLIGIBLE_FORCE * max(tooth_forces_n.values(), default=0.0)
    loaded = {k: f for k, f in tooth_forces_n.items() if k in coarse_teeth and f > floor}
    if not loaded:
        return []
    worst = max(loaded, key=loaded.get)
    return [Finding("warning", "contact_on_coarse_teeth",
                    f"teeth {sorted(loaded)} outside the mesh's fine zone touch the circular spline (up to "
                    f"{loaded[worst]:.3g} N on tooth {worst}): their contact is not resolved like the engaged "
                    "teeth'; set a larger [mesh] fine_sector_deg (360: every tooth fine)")]
