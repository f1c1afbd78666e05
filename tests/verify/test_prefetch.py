"""The next level made ready in a background process (verify.prefetch)."""
from __future__ import annotations

import numpy as np

import fe
from gear.gap import MeshingPair
from verify.case import read_case
from verify.prefetch import MESH_READY, LevelPrefetch, mesh_fingerprint
from verify.run import first_model, level_mesh, verification_mesh_options, wave_generator_angles_rad
from verify.verdict import level_mesh_options

from .conftest import SMALL


def _small_prescribed(tmp_path):
    case_file = tmp_path / "small_prescribed.toml"
    case_file.write_text(SMALL.read_text() + '\n[verify]\nwave_generator = "prescribed"\n')
    return read_case(case_file)


def test_the_worker_makes_what_the_run_would_make(tmp_path, seed_cache):
    """The worker process meshes into the cache and makes the stiffness and METIS ordering that
    the run's own process makes from the mesh it then finds there, to every bit, and the same
    half-solve factor to round-off; it hands them only to the options it was started for, after
    its mesh is in the cache, and the next level's worker starts once a level is taken."""
    seed_cache(tmp_path)
    case = _small_prescribed(tmp_path)
    design = case.design
    options = level_mesh_options(verification_mesh_options(case, 1, None), design.module_mm, design.face_width_mm, 1)
    finer = level_mesh_options(verification_mesh_options(case, 1, None), design.module_mm, design.face_width_mm, 2)
    cache = tmp_path / ".cache"
    with LevelPrefetch(case, cache, 1) as ahead:
        ahead.start(options)
        worker = ahead._job[1].pid
        ahead.start(options)                      # its job runs already: not started again
        assert ahead._job[1].pid == worker
        assert ahead.take(finer) is None
        handover = ahead.handover(options, finer)
        job = ahead._job[2]
        handover.wait_for_mesh()
        # its mesh is in the cache: the worker is past it, or it ended and was taken at once
        assert (job / MESH_READY).exists() if ahead._job[0] == options else not job.exists()
        prepared = handover.take()
        assert handover.take() is prepared                           # taken once
        assert ahead._job is not None and ahead._job[0] == finer     # the next level's worker runs
    assert prepared is not None and prepared.mesh_options == options
    assert prepared.timings_s["half_factor"] > 0.0 and prepared.timings_s["wait_s"] >= 0.0
    mesh, report = level_mesh(case, options, cache, 1)
    assert prepared.mesh == mesh_fingerprint(mesh)
    model = first_model(case, MeshingPair.from_design(design), mesh, report,
                        wave_generator_angles_rad(design.teeth_flexspline, 1))
    K = model.stiffness().tocsr()
    ahead_K = prepared.stiffness
    assert np.array_equal(K.indptr, ahead_K.indptr) and np.array_equal(K.indices, ahead_K.indices)
    assert np.array_equal(K.data, ahead_K.data)
    own = fe.prepare_factor(K, model.constraints)
    assert np.array_equal(own.ordering, prepared.factor.ordering)
    mine, theirs = own.half_factor, prepared.factor.half_factor
    assert np.array_equal(mine.perm, theirs.perm) and np.array_equal(mine.colptr, theirs.colptr)
    assert np.array_equal(mine.rowind, theirs.rowind)
    # CHOLMOD's BLAS rounds by the alignment of its blocks: the same factor to round-off
    assert np.allclose(mine.values, theirs.values, rtol=0.0, atol=1e-12 * np.abs(mine.values).max())
    system = fe.LinearSystem(ahead_K, model.constraints, prepared=prepared.factor)
    assert "half_factor" not in system.timings


def test_a_failed_worker_leaves_the_level_to_the_run(tmp_path):
    """A worker that fails (its mesh cache is a file) gives no level, and no folder is left; without
    a mesh cache no worker is started."""
    case = _small_prescribed(tmp_path)
    design = case.design
    options = level_mesh_options(verification_mesh_options(case, 1, None), design.module_mm, design.face_width_mm, 1)
    blocked = tmp_path / "not_a_folder"
    blocked.write_text("")
    with LevelPrefetch(case, blocked, 1) as ahead:
        ahead.start(options)
        assert ahead.take(options) is None
        folder = ahead._folder
    assert folder is not None and not folder.exists()
    idle = LevelPrefetch(case, None, 1)
    idle.start(options)
    assert not idle.enabled and idle.take(options) is None
