"""PNG plots of a verification: clearance and FE gaps, contact force per tooth, and an
off-screen rendering (matplotlib, Agg) of the von Mises field on the deformed teeth near the
major axis, drawn on the end face of the slice. Units in the axis labels."""
from __future__ import annotations

from pathlib import Path

import numpy as np

import fe

# 6-node triangle (corners 0-2, midsides 01, 12, 20) split into four straight triangles
_SUBTRIANGLES = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]])


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_gap_comparison(path: Path, verification) -> None:
    """Rigid clearance curve H(phi) with the rigid and FE per-tooth values on it (um)."""
    plt = _pyplot()
    gap, rows = verification.gap, verification.teeth
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=120)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.plot(np.degrees(gap.phi_rad), gap.clearance_mm * 1e3, "k-", lw=1.4, label="rigid clearance H(phi)")
    engaged = [r for r in rows if r.rigid_clearance_mm is not None]
    ax.plot([r.phi_deg for r in engaged], [r.rigid_clearance_mm * 1e3 for r in engaged], "ko", ms=4,
            mfc="none", label="rigid, per tooth")
    shown = [r for r in rows if np.isfinite(r.fe_gap_mm) and r.phi_deg <= np.degrees(gap.exit_angle_rad) + 5]
    ax.plot([r.phi_deg for r in shown], [r.fe_gap_mm * 1e3 for r in shown], "s", color="tab:red", ms=4,
            label="FE gap after loading, per tooth")
    lo = min([gap.h_min_mm] + [r.fe_gap_mm for r in shown]) * 1e3
    hi = gap.h_max_mm * 1e3
    ax.set_ylim(lo - 0.1 * (hi - lo), hi + 0.25 * (hi - lo))
    ax.set_xlabel("flexspline tooth angle from the major axis phi [deg]")
    ax.set_ylabel("clearance / gap [um]")
    ax.set_title(f"{verification.case.name}: rigid-geometry gap model vs FE contact", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_contact_forces(path: Path, verification) -> None:
    """Contact force per tooth (N, full face width) against the tooth angle."""
    plt = _pyplot()
    rows = [r for r in verification.teeth if r.contact_force_n > 0 or r.in_contact_fe]
    fig, ax = plt.subplots(figsize=(8, 4), dpi=120)
    pitch = 360.0 / verification.case.design.teeth_flexspline
    ax.bar([r.phi_deg for r in rows], [r.contact_force_n for r in rows], width=0.7 * pitch,
           color="tab:blue")
    for r in rows:
        ax.annotate(str(r.tooth), (r.phi_deg, r.contact_force_n), ha="center", va="bottom", fontsize=7)
    ax.set_xlabel("flexspline tooth angle from the major axis phi [deg] (labels: tooth index)")
    ax.set_ylabel("contact force on the tooth [N]")
    ax.set_title("contact force per tooth against the rigid circular spline (full face width)", fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def render_von_mises(path: Path, verification, teeth_shown: int = 3) -> None:
    """Von Mises stress (MPa) on the deformed end face near the major axis, true scale."""
    plt = _pyplot()
    from matplotlib.tri import Triangulation

    mesh: fe.TetMesh = verification.mesh
    faces = mesh.face_tags["end_z0"]
    tris = faces[:, _SUBTRIANGLES].reshape(-1, 3) if faces.shape[1] == 6 else faces
    deformed = mesh.points[:, :2] + verification.contact.u.reshape(-1, 3)[:, :2]
    vm = verification.stress.nodal_von_mises
    limit = 2.0 * np.pi * (teeth_shown + 0.5) / verification.case.design.teeth_flexspline
    angle = np.arctan2(mesh.points[tris, 1], mesh.points[tris, 0]).mean(axis=1)
    tris = tris[angle <= limit]
    tri = Triangulation(deformed[:, 0], deformed[:, 1], tris)
    fig, ax = plt.subplots(figsize=(6.5, 8), dpi=130)
    shade = ax.tripcolor(tri, vm, shading="gouraud", cmap="turbo")
    cs = verification.pair.circular.outline(0.002)
    pitch = verification.pair.circular.pitch_angle_rad
    for k in range(teeth_shown + 2):
        c, s = np.cos(k * pitch), np.sin(k * pitch)
        ax.plot(c * cs[:, 0] - s * cs[:, 1], s * cs[:, 0] + c * cs[:, 1], color="0.3", lw=0.6)
    fig.colorbar(shade, ax=ax, label="von Mises stress [MPa]")
    shown = deformed[np.unique(tris)]
    pad = 0.05 * np.ptp(shown, axis=0).max()
    ax.set_xlim(shown[:, 0].min() - pad, shown[:, 0].max() + pad)
    ax.set_ylim(shown[:, 1].min() - pad, shown[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    s = verification.summary
    ax.set_title(f"von Mises on the deformed flexspline near the major axis (true scale)\n"
                 f"max {s.max_nodal_mpa:.0f} MPa ({s.location}, tooth {s.tooth}); grey: circular spline",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
