"""The next mesh level made ready in a background process while the current level runs.

A level's run keeps about 1.2 of the machine's 2 cores busy (the seed's cached level 1: 58.6 s
of CPU in 48.8 s): its contact iteration is mostly single-threaded Python between PARDISO's
two-thread solves. What the next level needs before its contact starts, and what does not
depend on this level's results, is made meanwhile by one worker process (``python -m
verify.prefetch JOB``, with the run's thread settings, pytetwild on one thread). It starts with
the circular-spline stage of a level that makes its own half-solve factor (`verify.run.
run_verification`'s ``on_squeeze``; started with such a level, the worker slowed its
wave-generator stage, whose factorization and first compliance columns compete for the same
memory, by up to 10 s), and with a level that was itself made ready ahead, whose start is short
(the seed's level 3 then waited 4.2 / 5.6 s for its worker instead of 6.4 / 7.4 s, and level 2's
wave-generator stage took 0.3 s longer; alternating runs on the same meshes). It makes its
mesh (pytetwild, written to the mesh cache, where the level's own meshing then finds it), its
stiffness, and
the METIS ordering of its reduced stiffness with the CHOLMOD factor of its sparse half solves
(`fe.prepare_factor`; single-threaded, 4-12 s a seed level). The level's run then skips the
four and makes only its PARDISO factor itself (a PARDISO handle does not cross processes). The
worker has the run's thread counts because a stiffness assembled on one thread differs from a
two-thread one in the last bits; with the same counts its stiffness and ordering are those the
run would have made, to every bit, and its factor the same to round-off (CHOLMOD's BLAS rounds
by the alignment of its blocks; tests/verify/test_prefetch.py). The run's results agree with
those of a run without the worker to round-off (the seed: governing 5318.900006 against
5318.900003 MPa, its error 69.344 against 69.349 MPa).

The worker's result is a pickle in a private temporary folder, its arrays' data in files beside
it that the run maps into memory instead of reading (`_read_result`). A run takes it only for the
mesh options the worker was given and for the mesh it has itself (the same nodes and elements
to every bit), and `fe.LinearSystem` only if the factor was made from the run's reduced
stiffness (its fingerprint); otherwise (a worker that failed, a level meshed again at other
sizes) the level makes its own, with a warning. Without a mesh cache there is
nothing to hand over (the run would mesh again), so no worker is started.
"""
from __future__ import annotations

import hashlib
import mmap
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import scipy.sparse as sp

import fe
from common.progress import Progress
from gear.gap import MeshingPair
from mesh import MeshOptions

from .case import Case


def _lowest_priority() -> None:
    """Run this process only on a core the run leaves idle: the SCHED_IDLE policy (Linux), else
    the largest niceness. At the normal priority the run's two-thread steps waited for the core the
    worker held (their many short parallel calls meet at a barrier): the seed's level 1 took 47
    instead of 35 s, its geometry 4.0 instead of 0.3 s; at niceness 19 still 56 s (a nice process
    keeps its time slice when a thread of the run wakes; an idle-policy one is preempted at once)."""
    try:
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    except (AttributeError, OSError):
        os.nice(19)


def mesh_fingerprint(mesh: fe.TetMesh) -> str:
    """A hash of the mesh's node coordinates (mm) and elements, bit for bit."""
    return hashlib.blake2b(mesh.points.tobytes() + mesh.cells.tobytes(), digest_size=16).hexdigest()


#: The file a worker makes in its job folder once its mesh is in the cache.
MESH_READY = "mesh.ready"


@dataclass(frozen=True)
class PreparedLevel:
    """A level made ready ahead: its mesh options (as given to `verify.run.run_verification`),
    its flexspline mesh's `mesh_fingerprint`, the stiffness (N/mm) of its first angle's model
    with the ordering and half-solve factor of its system, and the worker's timings (s: mesh_s,
    assembly_s, reduce, ordering, half_factor, total_s)."""

    mesh_options: MeshOptions
    mesh: str
    stiffness: sp.csr_matrix
    factor: fe.PreparedFactor
    timings_s: dict[str, float]


def prepare_level(case: Case, mesh_options: MeshOptions, cache_dir: Path, wg_angles: int,
                  on_mesh: Callable[[], None] | None = None) -> PreparedLevel:
    """The mesh (into the cache), stiffness, ordering and half-solve factor that
    ``run_verification(case, mesh_options, cache_dir, wg_angles)`` starts with; `on_mesh` is
    called once the mesh is in the cache."""
    from .run import first_model, level_mesh, wave_generator_angles_rad

    t0 = time.perf_counter()
    mesh, report = level_mesh(case, mesh_options, cache_dir, wg_angles)
    timings = {"mesh_s": time.perf_counter() - t0}
    if on_mesh is not None:
        on_mesh()
    model = first_model(case, MeshingPair.from_design(case.design), mesh, report,
                        wave_generator_angles_rad(case.design.teeth_flexspline, wg_angles))
    t = time.perf_counter()
    stiffness = model.stiffness()
    timings["assembly_s"] = time.perf_counter() - t
    factor = fe.prepare_factor(stiffness, model.constraints)
    timings |= factor.timings
    timings["total_s"] = time.perf_counter() - t0
    return PreparedLevel(mesh_options, mesh_fingerprint(mesh), sp.csr_matrix(stiffness), factor, timings)


class LevelPrefetch:
    """One worker at a time making the next level ready (module docstring); a no-op when
    `enabled` is false or there is no mesh cache. Use as a context manager: leaving it stops
    a running worker and removes its folder."""

    def __init__(self, case: Case, cache_dir: Path | None, wg_angles: int, enabled: bool = True) -> None:
        self.case, self.cache_dir, self.wg_angles = case, cache_dir, wg_angles
        self.enabled = enabled and cache_dir is not None
        self._folder: Path | None = None
        self._job: tuple[MeshOptions, subprocess.Popen, Path] | None = None
        self._log = Progress("verify")

    def __enter__(self) -> LevelPrefetch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self, mesh_options: MeshOptions) -> None:
        """Start making the level with `mesh_options` ready (after any earlier job was taken;
        nothing to do when its job runs already)."""
        if not self.enabled or (self._job is not None and self._job[0] == mesh_options):
            return
        self._stop()
        if self._folder is None:
            memory = Path("/dev/shm")                        # in memory where there is one: 1 GB a seed level
            self._folder = Path(tempfile.mkdtemp(prefix="swg-prefetch-", dir=memory if memory.is_dir() else None))
        job = Path(tempfile.mkdtemp(dir=self._folder))
        with open(job / "job.pkl", "wb") as f:
            pickle.dump((self.case, mesh_options, self.cache_dir, self.wg_angles), f)
        root = str(Path(__file__).resolve().parents[1])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])
        with open(job / "worker.log", "wb") as log:
            process = subprocess.Popen([sys.executable, "-m", "verify.prefetch", str(job)], env=env,
                                       stdout=subprocess.DEVNULL, stderr=log)
        self._job = (mesh_options, process, job)

    def handover(self, mesh_options: MeshOptions, following: MeshOptions | None) -> Handover:
        """The level with `mesh_options` as its run receives it (`Handover`); once taken, the
        worker for `following` (the next level, if any) starts."""
        return Handover(self, mesh_options, following)

    def wait_for_mesh(self, mesh_options: MeshOptions) -> None:
        """Wait until the worker for `mesh_options` has put its mesh into the cache (or ended);
        at once when no worker was started for them."""
        if self._job is None or self._job[0] != mesh_options:
            return
        _, process, job = self._job
        while not (job / MESH_READY).exists() and process.poll() is None:
            time.sleep(0.02)

    def finished(self, mesh_options: MeshOptions) -> bool:
        """Whether the worker for `mesh_options` has ended (and not been taken yet)."""
        return self._job is not None and self._job[0] == mesh_options and self._job[1].poll() is not None

    def take(self, mesh_options: MeshOptions) -> PreparedLevel | None:
        """The level made ready for `mesh_options` (waiting for the worker), or None when no
        job was started for them or the worker failed (warned)."""
        if self._job is None or self._job[0] != mesh_options:
            return None
        _, process, job = self._job
        self._job = None
        t = time.perf_counter()
        code = process.wait()
        waited = time.perf_counter() - t
        try:
            if code != 0:
                tail = (job / "worker.log").read_text(errors="replace").strip().splitlines()[-1:]
                raise RuntimeError(f"exit code {code}{': ' + tail[0] if tail else ''}")
            t = time.perf_counter()
            prepared: PreparedLevel = _read_result(job)
            loaded = time.perf_counter() - t
        except (OSError, RuntimeError, ValueError, pickle.UnpicklingError, EOFError) as err:
            self._log.warn(f"the level made ready in the background is not usable ({err}); the level makes "
                           "its own mesh, ordering and half-solve factor")
            return None
        finally:
            shutil.rmtree(job, ignore_errors=True)
        prepared.timings_s.update(wait_s=waited, load_s=loaded)
        self._log.say(f"level made ready in the background in {prepared.timings_s['total_s']:.1f} s (mesh "
                      f"{prepared.timings_s['mesh_s']:.1f} s, ordering {prepared.timings_s['ordering']:.1f} s, "
                      f"half-solve factor {prepared.timings_s['half_factor']:.1f} s); waited {waited:.1f} s, "
                      f"loaded in {loaded:.1f} s")
        return prepared

    def _stop(self) -> None:
        if self._job is not None:
            _, process, job = self._job
            process.kill()
            process.wait()
            shutil.rmtree(job, ignore_errors=True)
            self._job = None

    def close(self) -> None:
        """Stop a running worker and remove the folder."""
        self._stop()
        if self._folder is not None:
            shutil.rmtree(self._folder, ignore_errors=True)
            self._folder = None


class Handover:
    """A level for `verify.run.run_verification` that a worker may be making ready: the run waits
    for the worker's mesh (`wait_for_mesh`, before it meshes the level itself, which then reads
    the cache), makes what needs only the mesh, then takes the rest (`take`, waiting for the
    worker), so that a level whose worker is still busy (the seed's level 3: 2-4 s) sets up its
    model and stress recovery (1-2 s) meanwhile. Once a level made ready ahead is taken, the next
    level's worker starts (its start is short: module docstring); a worker that has finished by
    `wait_for_mesh` is taken then, so that the next one starts at once."""

    def __init__(self, prefetch: LevelPrefetch, mesh_options: MeshOptions, following: MeshOptions | None) -> None:
        self.prefetch, self.mesh_options, self.following = prefetch, mesh_options, following
        self._taken: tuple[PreparedLevel | None] | None = None

    def wait_for_mesh(self) -> None:
        """Return once the level's mesh is in the cache (at once without a worker for it)."""
        self.prefetch.wait_for_mesh(self.mesh_options)
        if self.prefetch.finished(self.mesh_options):
            self.take()

    def take(self) -> PreparedLevel | None:
        """The level made ready (`LevelPrefetch.take`, once), or None."""
        if self._taken is None:
            made = self.prefetch.take(self.mesh_options)
            if made is not None and self.following is not None:
                self.prefetch.start(self.following)
            self._taken = (made,)
        return self._taken[0]


def _work(job: Path) -> None:
    """The worker: job.pkl -> result.pkl (written under another name, then renamed); pytetwild
    on one thread (`mesh.tetwild.set_tetwild_threads`), at the lowest priority (`_lowest_priority`)."""
    from mesh.tetwild import set_tetwild_threads

    _lowest_priority()
    set_tetwild_threads(1)
    with open(job / "job.pkl", "rb") as f:
        case, mesh_options, cache_dir, wg_angles = pickle.load(f)
    _write_result(job, prepare_level(case, mesh_options, cache_dir, wg_angles,
                                     on_mesh=lambda: (job / MESH_READY).touch()))


def _write_result(job: Path, prepared: PreparedLevel) -> None:
    """result.pkl with the arrays' data out of band (pickle protocol 5), each in a file
    buffer-<k>.bin beside it, so that `_read_result` maps them instead of copying (written under
    other names, then renamed: result.pkl last)."""
    buffers: list[pickle.PickleBuffer] = []
    head = pickle.dumps(prepared, protocol=5, buffer_callback=buffers.append)
    for k, buffer in enumerate(buffers):
        part = job / f"buffer-{k}.bin.part"
        part.write_bytes(buffer.raw())
        part.rename(job / f"buffer-{k}.bin")
    (job / "result.pkl.part").write_bytes(head)
    (job / "result.pkl.part").rename(job / "result.pkl")


def _read_result(job: Path) -> PreparedLevel:
    """The worker's `PreparedLevel`, its arrays on private copy-on-write maps of the buffer files
    (no copy of the 1 GB of a seed level; unpickling copies took 0.6-1.8 s a level; the maps
    outlive the files, which the caller removes)."""
    buffers = []
    for path in sorted(job.glob("buffer-*.bin"), key=lambda p: int(p.stem.split("-")[1])):
        with open(path, "rb") as f:
            size = os.fstat(f.fileno()).st_size
            buffers.append(mmap.mmap(f.fileno(), size, access=mmap.ACCESS_COPY) if size else b"")
    return pickle.loads((job / "result.pkl").read_bytes(), buffers=buffers)


if __name__ == "__main__":
    from verify.prefetch import _work as work     # this module's classes by their importable name, for pickle

    work(Path(sys.argv[1]))
