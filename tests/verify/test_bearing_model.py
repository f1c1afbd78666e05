"""The bearing wave generator in the FE model: ball springs, equilibrium, the seed's stresses.

- The ball springs of every ball add up to its Hertz law: sum_i c_i x completion x B / w = K.
- Global equilibrium of the wave generator alone on the small case (quarter ring): the balls'
  forces on the race are the cam's reaction; the bore contact acts on flexspline and race with
  opposite totals; each body is in equilibrium under its contact forces at every node off its
  constrained faces (residual K u - f at round-off of the internal forces K u), so that cam force = ball forces = bore
  contact (+ the hoop forces the symmetry planes carry).
- The results are cut back to the flexspline in one place (`verify.run.flexspline_view`).
- Slow: the seed without the circular spline has its peak von Mises in the 100-200 MPa band
  of the strain-gauge anchor (143 MPa, Mathematical Problems in Engineering 2021, 5544251),
  and the verification writes the ball-load plot.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fe
from gear.gap import MeshingPair
from gear.profile import flexspline_section
from mesh import build_flexspline_mesh
from verify.case import read_case
from verify.model import BALLS_PAIR, RACE_BODY, WAVE_GENERATOR_STAGE, build_model
from verify.run import flexspline_view

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "cases" / "small_m03_z100.toml"
SEED = ROOT / "cases" / "seed_m03_z170.toml"


@pytest.fixture(scope="module")
def small(tmp_path_factory, seed_cache):
    out = tmp_path_factory.mktemp("bearing")
    seed_cache(out)
    case = read_case(SMALL)
    pair = MeshingPair.from_design(case.design)
    mesh, report = build_flexspline_mesh(flexspline_section(case.design), case.mesh, name=case.name,
                                         cache_dir=out / ".cache")
    model = build_model(pair, mesh, case.settings, report.extent.kind, 0.0, report.plane_strain)
    stiffness = model.stiffness()
    system = fe.LinearSystem(stiffness, model.constraints)
    result = model.solve_stage(system, WAVE_GENERATOR_STAGE)
    return model, stiffness, result, mesh


def test_ball_springs_add_up_to_the_hertz_law(small):
    model, *_ = small
    balls = model.balls
    per_ball = np.bincount(balls.ball_of_node, balls.coefficients) * balls.completion * balls.width_factor
    assert per_ball == pytest.approx(balls.spec.ball_coefficient(balls.bore_radius_mm), rel=1e-9)
    assert set(np.round(balls.completion, 6)) <= {1.0, 2.0}      # whole balls, and halves on the cuts
    assert balls.completion[0] == pytest.approx(2.0)             # ball 0 on the major axis, on the cut


def test_wave_generator_alone_is_in_equilibrium(small):
    model, stiffness, result, mesh = small
    bodies = model.balls.bodies
    race = bodies.nodes(RACE_BODY)
    balls, bore = result.surfaces[BALLS_PAIR], result.surfaces[WAVE_GENERATOR_STAGE]
    scale = np.abs(balls.nodal_forces).max()
    assert np.abs(balls.nodal_forces[: mesh.n_nodes]).max() == 0.0                    # balls act on the race only
    assert np.allclose(balls.nodal_forces[race].sum(axis=0), balls.force, atol=1e-10 * scale)
    on_race = bore.nodal_forces[race].sum(axis=0)
    assert np.allclose(on_race, -bore.force, atol=1e-9 * scale)                         # action = reaction
    assert np.allclose(bore.nodal_forces[: mesh.n_nodes].sum(axis=0), bore.force, atol=1e-9 * scale)
    residual = (stiffness @ result.u - result.contact_load).reshape(-1, 3)
    magnitude = abs(stiffness) @ np.abs(result.u)               # sum_j |K_ij u_j|: the round-off scale
    held = np.unique(np.concatenate([model.mesh.tag_nodes(t) for t in model.mesh.face_tags
                                     if t.split("/")[1] in ("end_z0", "end_z1", "cut_theta0", "cut_theta1",
                                                            "zmin", "zmax", "theta0", "theta1")]))
    free = np.setdiff1d(np.arange(model.mesh.n_nodes), held)
    assert np.abs(residual[free]).max() < 1e-10 * magnitude.max()
    assert result.residuals.max_penetration < 1e-6
    print(f"ball forces on the race {balls.force[:2]} N, bore contact on the flexspline {bore.force[:2]} N "
          f"(slice); largest ball load {model.balls.state(result).loads_n.max():.2f} N")


def test_results_are_cut_back_to_the_flexspline(small):
    model, _, result, mesh = small
    view = flexspline_view(result, mesh.n_nodes)
    assert view.u.size == mesh.n_dofs and set(view.surfaces) == {WAVE_GENERATOR_STAGE}
    assert view.surfaces[WAVE_GENERATOR_STAGE].nodal_forces.shape == (mesh.n_nodes, 3)
    assert np.allclose(view.total_force, result.surfaces[WAVE_GENERATOR_STAGE].force)
    state = model.balls.state(result)
    assert state.race_u.shape == (model.balls.bodies.bodies[1].mesh.n_nodes, 3)
    assert np.all(state.loads_n >= 0.0) and state.loads_n[0] == state.loads_n.max()      # the major axis


@pytest.mark.slow
def test_trust_region_makes_the_squeeze_converge_where_plain_steps_diverge(tmp_path, seed_cache):
    """A pytetwild mesh of the small case on which the circular-spline stage with the bearing
    diverged (penetration 0.35 mm after 8 iterations, normals turning by 0.2-1 rad per step):
    with the trust region (steps halved while a loaded normal turns by more than 0.1 rad) it
    converges to the tolerance; with it switched off it still diverges, so the mesh keeps
    showing what the region is for."""
    import dataclasses

    from fe.contact import FEContactError
    from verify.model import CIRCULAR_SPLINE_STAGE

    assert seed_cache(tmp_path, variant="-trust-region"), "the shipped mesh no longer matches its cache key"
    case = read_case(SMALL)
    pair = MeshingPair.from_design(case.design)
    mesh, report = build_flexspline_mesh(flexspline_section(case.design), case.mesh, name=case.name,
                                         cache_dir=tmp_path / ".cache")
    model = build_model(pair, mesh, case.settings, report.extent.kind, 0.0, report.plane_strain)
    system = fe.LinearSystem(model.stiffness(), model.constraints)
    alone = model.solve_stage(system, WAVE_GENERATOR_STAGE)
    full = model.solve_stage(system, CIRCULAR_SPLINE_STAGE, initial=alone)
    tol = case.settings.contact_tolerance_mm
    assert full.residuals.max_penetration <= tol and full.residuals.max_active_gap <= tol
    assert np.linalg.norm(full.surfaces[CIRCULAR_SPLINE_STAGE].force) > 1.0           # N, on the slice
    plain = tuple(dataclasses.replace(s, options=dataclasses.replace(s.options, trust_angle_rad=np.inf))
                  if s.name == CIRCULAR_SPLINE_STAGE else s for s in model.stages)
    with pytest.raises(FEContactError):
        dataclasses.replace(model, stages=plain).solve_stage(system, CIRCULAR_SPLINE_STAGE, initial=alone)


@pytest.mark.slow
def test_seed_wave_generator_stress_in_the_anchor_band_and_ball_plot(tmp_path):
    """The seed on its bearing without the circular spline, on the verdict's three mesh levels:
    the peak von Mises (the root fillets at the major axis) with its Richardson / GCI band
    overlaps the anchor's 100-200 MPa (143 MPa measured with strain gauges on another
    flexspline's surface); the finest value itself is printed (measured 204.7 MPa on one mesh,
    a fillet stress next to the anchor's smooth-surface gauges). The verification writes the
    ball-load plot (one level; a level-1 mesh of this test once did not converge, so it goes
    through the verdict's second mesh)."""
    from verify.bearing_plots import plot_ball_loads
    from verify.convergence import estimate_discretization_error
    from verify.run import verification_mesh_options
    from verify.settings import WaveGeneratorModel
    from verify.stress_checks import summarize_stress
    from verify.verdict import level_mesh_options, verify_with_levels

    case = read_case(SEED)
    assert case.settings.wave_generator is WaveGeneratorModel.BEARING
    pair = MeshingPair.from_design(case.design)
    peaks, sizes = [], []
    for level in (3, 2, 1):
        options = level_mesh_options(verification_mesh_options(case, 1, None), case.design.module_mm,
                                     case.design.face_width_mm, level)
        mesh, report = build_flexspline_mesh(flexspline_section(case.design), options, name=case.name,
                                             cache_dir=tmp_path / ".cache")
        model = build_model(pair, mesh, case.settings, report.extent.kind, 0.0, report.plane_strain)
        system = fe.LinearSystem(model.stiffness(), model.constraints)
        alone = flexspline_view(model.solve_stage(system, WAVE_GENERATOR_STAGE), mesh.n_nodes)
        stress = fe.compute_stress(mesh, model.material, alone.u)
        peaks.append(summarize_stress(mesh, stress, 835.0, pair, 0.0, report.extent.kind).max_nodal_mpa)
        sizes.append(report.size_tooth_mm)
    band = estimate_discretization_error(peaks, sizes)
    print(f"seed on its bearing, wave generator alone: {band.value:.1f} +- {band.error:.1f} MPa "
          f"(levels fine to coarse {[round(p, 1) for p in peaks]})")
    assert band.value - band.error <= 200.0 and band.value + band.error >= 100.0
    v = verify_with_levels(case, 1, cache_dir=tmp_path / ".cache")      # a failed contact gets a second mesh
    plot_ball_loads(tmp_path / "bearing_loads.png", v)
    assert (tmp_path / "bearing_loads.png").stat().st_size > 10_000


@pytest.mark.slow
def test_squeeze_converges_on_a_mesh_where_old_columns_diverged(tmp_path, seed_cache):
    """A pytetwild mesh of the small case on which the circular-spline stage with the bearing
    diverged while compliance columns were kept until their normal turned by 0.05 rad (the
    flexspline nodes slide over the 0.03 mm tip rounding of the circular spline, on a ring that
    bends by about 1 mm per N): it converges with the squeeze stage's 1 mrad refresh, to the
    tolerance, and the balls carry the load."""
    from verify.run import run_verification

    assert seed_cache(tmp_path, variant="-bearing-diverged"), "the shipped mesh no longer matches its cache key"
    v = run_verification(read_case(SMALL), cache_dir=tmp_path / ".cache")
    contact = v.critical.contact
    tol = v.settings.contact_tolerance_mm
    assert contact.residuals.max_penetration <= tol and contact.residuals.max_active_gap <= tol
    assert np.linalg.norm(contact.surfaces["circular_spline"].force) > 1.0          # N, on the slice
    assert v.critical.bearing.loads_n.max() > 0.0
