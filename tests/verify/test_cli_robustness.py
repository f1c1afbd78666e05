"""Nothing lost, nothing mislabelled: exit codes and one-line errors at the command-line boundary,
case names that cannot escape their folder, locked and merged result folders, leftovers of
killed processes, signals, and validation before any computation (issue 13)."""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
import tomllib
from pathlib import Path

import pytest
import tomli_w

from verify.cli import main
from verify.output import ResultFolder, ResultFolderLocked

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "cases" / "small_m03_z100.toml"


def _case(tmp_path: Path, edit=None, source: Path = SMALL, name: str = "case.toml") -> Path:
    raw = tomllib.loads(source.read_text())
    if edit is not None:
        edit(raw)
    path = tmp_path / name
    path.write_text(tomli_w.dumps(raw))
    return path


def _run(capsys, *argv: str) -> tuple[int, str]:
    """Exit code and stderr of an in-process run; stderr is one line, no traceback, when it fails."""
    code = main(list(argv))
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if code != 0:
        assert len(err.strip().splitlines()) == 1, err
    return code, err


def _tree(root: Path) -> dict[str, int]:
    """Every path below root with its inode (a moved or re-linked file changes it)."""
    return {str(p.relative_to(root)): p.stat().st_ino for p in sorted(root.rglob("*"))}


@pytest.fixture(scope="session")
def small_cache(tmp_path_factory, seed_cache) -> Path:
    """A cache holding the small case's piece and quarter-ring mesh (meshed once a session)."""
    from gear.profile import flexspline_section
    from mesh import build_flexspline_mesh
    from verify.case import read_case

    out = tmp_path_factory.mktemp("small_cache")
    seed_cache(out)
    case = read_case(SMALL)
    build_flexspline_mesh(flexspline_section(case.design), case.mesh, name=case.name, cache_dir=out / ".cache")
    return out / ".cache"


def _copy_cache(source: Path, out: Path, prefixes: tuple[str, ...]) -> None:
    (out / ".cache").mkdir(parents=True)
    for item in source.iterdir():
        if item.name.startswith(prefixes):
            shutil.copy(item, out / ".cache" / item.name)


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


# --- 1. names ---------------------------------------------------------------------------------

@pytest.mark.parametrize("name", [".", "..", ".hidden", "a/b", "..\\x", "a\x00b", "tab\tname", "x" * 250,
                                  "a\x1bb", ""])
@pytest.mark.parametrize("command", ["gap", "correct", "mesh"])
def test_bad_names_exit_2_and_leave_the_output_root_alone(tmp_path, capsys, name, command):
    out = tmp_path / "results"
    (out / "other").mkdir(parents=True)
    (out / "other" / "gap.json").write_text("{}")
    (out / ".cache").mkdir()
    before = _tree(out)
    path = _case(tmp_path, lambda raw: raw.update(name=name))
    code, err = _run(capsys, command, str(path), "--out", str(out), *(["--quiet"] if command == "mesh" else []))
    assert code == 2 and "name" in err
    assert _tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["case.toml", "results"]


def test_result_folder_refuses_a_name_that_is_not_one_folder(tmp_path):
    from gear.errors import InputError
    for name in (".", "..", "a/b", ".x"):
        with pytest.raises(InputError):
            ResultFolder(tmp_path, name)


# --- 2. exit codes ------------------------------------------------------------------------------

@pytest.mark.parametrize("content, text", [
    (bytes(range(256)) * 4, "not UTF-8"),
    ("name = 'caf\u00e9'\n".encode("latin-1"), "not UTF-8"),
    (b"\x00\x01\x02 binary \x00", "TOML"),
])
def test_undecodable_case_file_exits_2(tmp_path, capsys, content, text):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    code, err = _run(capsys, "gap", str(path), "--out", str(tmp_path / "out"))
    assert code == 2 and text in err and "bad.toml" in err
    assert not (tmp_path / "out").exists()


def test_unreadable_case_file_exits_2(tmp_path, capsys, monkeypatch):
    path = _case(tmp_path)

    def denied(self, *args, **kwargs):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_text", denied)
    code, err = _run(capsys, "gap", str(path), "--out", str(tmp_path / "out"))
    assert code == 2 and "Permission denied" in err and "case.toml" in err


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads and writes everything")
def test_unreadable_file_and_read_only_out_without_root(tmp_path, capsys):
    path = _case(tmp_path)
    path.chmod(0)
    assert _run(capsys, "gap", str(path), "--out", str(tmp_path / "out"))[0] == 2
    path.chmod(0o644)
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o555)
    code, err = _run(capsys, "gap", str(path), "--out", str(ro))
    assert code == 2 and "Permission denied" in err


def test_out_that_is_a_file_or_not_writable_exits_2(tmp_path, capsys, monkeypatch):
    file = tmp_path / "file"
    file.write_text("x")
    code, err = _run(capsys, "gap", str(SMALL), "--out", str(file))
    assert code == 2 and "must be a folder" in err
    code, err = _run(capsys, "gap", str(SMALL), "--out", str(file / "below"))
    assert code == 2 and "file" in err
    assert file.read_text() == "x"

    def read_only(self, *args, **kwargs):
        raise PermissionError(30, "Read-only file system", str(self))

    monkeypatch.setattr(Path, "mkdir", read_only)
    code, err = _run(capsys, "gap", str(SMALL), "--out", str(tmp_path / "ro"))
    assert code == 2 and "Read-only file system" in err


@pytest.mark.parametrize("argv, text", [
    (["gap", "--shift-correction", "nan"], "finite"),
    (["gap", "--shift-correction", "inf"], "finite"),
    (["gap", "--shift-correction", "x"], "not a number"),
    (["correct", "--target-min-mm", "nan"], "finite"),
    (["correct", "--range", "-0.5:nan"], "finite"),
    (["correct", "--range", "0.5:-0.5"], "LOW must be smaller"),
    (["correct", "--negative-fraction", "0.5"], "LOW:HIGH"),
    (["verify", "--wg-angles", "0"], "wg_angles = 0: an integer in [1, 64]"),
    (["verify", "--wg-angles", "65"], "in [1, 64]"),
    (["verify", "--wg-angles", "2.5"], "not an integer"),
    (["verify", "--wg-angle", "2"], "unrecognized arguments: --wg-angle"),
    (["gap", "--full"], "unrecognized arguments: --full"),
    (["sweep", "--vary", "gear.module_mm=0.3:0.3:1", "--workers", "0"], "at least 1"),
    (["export", "--penalty-factor", "0"], "must be a number > 0"),
    (["crosscheck", "--penalty-factor", "nan"], "finite"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, argv, text):
    code, err = _run(capsys, argv[0], str(SMALL), *argv[1:], "--out", str(tmp_path / "out"))
    assert code == 2 and text in err
    assert not (tmp_path / "out").exists()


def test_no_abbreviations_anywhere():
    from verify.cli import build_parser
    parser = build_parser()
    subs = next(a for a in parser._actions if a.choices and isinstance(a.choices, dict)).choices
    assert not parser.allow_abbrev and all(not p.allow_abbrev for p in subs.values())


@pytest.mark.parametrize("form", [["--range", "-0.5:0.5"], ["--range=-0.5:0.5"], ["--range", "-0.3:0.4"]])
def test_range_with_a_negative_low_end(tmp_path, capsys, form):
    code, _ = _run(capsys, "correct", str(SMALL), *form, "--target-min-mm", "-5e-3", "--json",
                   "--out", str(tmp_path))
    assert code == 0


def test_help_exits_0(capsys):
    assert main(["--help"]) == 0 and "exit codes" in capsys.readouterr().out.lower()
    assert main(["verify", "--help"]) == 0
    out = capsys.readouterr().out
    assert "1 to 64" in out and ".cache" in out


def test_unexpected_errors_exit_2_with_one_line(tmp_path, capsys, monkeypatch):
    import verify.gap_command as gap_command
    for error in (MemoryError(), ZeroDivisionError("float division by zero"), KeyError("x"),
                  OSError(28, "No space left on device", "gap.png")):
        def boom(*args, error=error, **kwargs):
            raise error
        monkeypatch.setattr(gap_command, "_write_gap_files", boom)
        code, err = _run(capsys, "gap", str(SMALL), "--out", str(tmp_path))
        assert code == 2 and err.startswith("swg gap: error:")
    assert "No space left on device" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []             # no staging, no lock left


def test_cache_that_is_a_file_exits_2(tmp_path, capsys):
    (tmp_path / ".cache").write_text("not a folder")
    code, err = _run(capsys, "mesh", str(SMALL), "--quiet", "--out", str(tmp_path))
    assert code == 2 and ".cache" in err and "must be a folder" in err


# --- 3. result folders ----------------------------------------------------------------------------

def test_second_writer_fails_naming_the_holder(tmp_path):
    with ResultFolder(tmp_path, "case") as folder:
        folder.write_text("a.txt", "a")
        assert (tmp_path / ".case.lock").read_text().strip() == str(os.getpid())
        with pytest.raises(ResultFolderLocked, match=f"process {os.getpid()}"):
            with ResultFolder(tmp_path, "case", timeout_s=0.2):
                pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case"]       # lock file removed


def test_second_writer_waits_and_both_outputs_are_kept(tmp_path):
    entered = threading.Event()

    def slow_writer() -> None:
        with ResultFolder(tmp_path, "case") as folder:
            entered.set()
            folder.write_text("mesh.json", "{}")
            time.sleep(0.3)
            folder.write_text("mesh.vtu", "vtu")

    thread = threading.Thread(target=slow_writer)
    thread.start()
    entered.wait()
    t0 = time.perf_counter()
    with ResultFolder(tmp_path, "case") as folder:
        folder.write_text("gap.json", "{}")
    thread.join()
    assert time.perf_counter() - t0 > 0.1                              # it waited for the lock
    assert sorted(p.name for p in (tmp_path / "case").iterdir()) == ["gap.json", "mesh.json", "mesh.vtu"]


def test_files_added_meanwhile_are_kept_at_swap(tmp_path):
    with ResultFolder(tmp_path, "case") as folder:
        folder.write_text("gap.json", "new")
    with ResultFolder(tmp_path, "case") as folder:
        folder.write_text("mesh.json", "{}")
        (tmp_path / "case" / "late.txt").write_text("written by someone else meanwhile")
        (tmp_path / "case" / "gap.json").unlink()
    assert sorted(p.name for p in (tmp_path / "case").iterdir()) == ["late.txt", "mesh.json"]


def test_gap_and_mesh_at_once_keep_every_file(tmp_path, small_cache):
    _copy_cache(small_cache, tmp_path, ("piece-", "mesh-"))
    commands = [["gap", str(SMALL)], ["mesh", str(SMALL), "--quiet"]]
    procs = [subprocess.Popen([sys.executable, "-m", "verify.cli", *c, "--out", str(tmp_path)], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for c in commands]
    for proc in procs:
        assert proc.wait(timeout=120) == 0, proc.stderr.read()
    assert sorted(p.name for p in (tmp_path / "small_m03_z100").iterdir()) == [
        "gap.json", "gap.md", "gap.png", "mesh.json", "mesh.vtu"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".") and p.name != ".cache"]


def test_leftovers_of_dead_processes_are_removed(tmp_path, capsys):
    dead, alive = _dead_pid(), os.getppid()
    for name in (f".other.staging-{dead}", f".small_m03_z100.old-{dead}", f".x.staging-{alive}"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "f").write_text("x")
    cache = tmp_path / ".cache"
    cache.mkdir()
    (cache / f".mesh-abc.{dead}.tmp.npz").write_bytes(b"half")
    (cache / f".piece-abc.{alive}.tmp.npz").write_bytes(b"in use")
    from mesh.cache import TMP_PATTERN, remove_dead_leftovers
    assert _run(capsys, "gap", str(SMALL), "--out", str(tmp_path))[0] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [".cache", f".x.staging-{alive}", "small_m03_z100"]
    assert remove_dead_leftovers(cache, TMP_PATTERN) == [cache / f".mesh-abc.{dead}.tmp.npz"]
    assert sorted(p.name for p in cache.iterdir()) == [f".piece-abc.{alive}.tmp.npz"]


def test_a_swap_cut_short_is_put_back(tmp_path, capsys):
    old = tmp_path / f".small_m03_z100.old-{_dead_pid()}"
    old.mkdir()
    (old / "mesh.vtu").write_text("from before")
    assert _run(capsys, "gap", str(SMALL), "--out", str(tmp_path))[0] == 0
    assert sorted(p.name for p in (tmp_path / "small_m03_z100").iterdir()) == [
        "gap.json", "gap.md", "gap.png", "mesh.vtu"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small_m03_z100"]


# --- signals (subprocesses) -----------------------------------------------------------------------

_STALL = """
import sys, time
import {module} as target
real = target.{function}
def stalled(*args, **kwargs):
    result = real(*args, **kwargs)
    print("ready", flush=True)
    time.sleep(60)
    return result
target.{function} = stalled
from verify.cli import main
sys.exit(main({argv!r}))
"""


def _interrupt(tmp_path: Path, module: str, function: str, argv: list[str], signum: int) -> tuple[int, str]:
    """Run swg with `module.function` stalled after it returns; send `signum` then."""
    script = textwrap.dedent(_STALL.format(module=module, function=function, argv=argv))
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    return proc.returncode, err


@pytest.mark.parametrize("signum, text", [(signal.SIGTERM, "terminated"), (signal.SIGINT, "interrupted")])
def test_signal_while_writing_leaves_the_folder_as_it_was(tmp_path, capsys, signum, text):
    assert _run(capsys, "gap", str(SMALL), "--out", str(tmp_path))[0] == 0
    before = _tree(tmp_path)
    code, err = _interrupt(tmp_path, "verify.gap_report", "format_markdown",
                           ["gap", str(SMALL), "--shift-correction", "0.12", "--out", str(tmp_path)], signum)
    assert code == 2 and text in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert _tree(tmp_path) == before                                   # no staging, no lock, old files


def test_sigterm_while_caching_leaves_no_temporary_file(tmp_path, small_cache):
    _copy_cache(small_cache, tmp_path, ("piece-",))                    # the mesh is assembled and cached
    code, err = _interrupt(tmp_path, "numpy", "savez",
                           ["mesh", str(SMALL), "--quiet", "--out", str(tmp_path)], signal.SIGTERM)
    assert code == 2 and "terminated" in err and "Traceback" not in err
    assert sorted(p.name for p in (tmp_path / ".cache").iterdir()) == sorted(
        p.name for p in small_cache.iterdir() if p.name.startswith("piece-"))   # no temporary file
    assert sorted(p.name for p in tmp_path.iterdir()) == [".cache"]


def test_ctrl_c_after_pytetwild_is_an_interrupt(tmp_path):
    code, err = _interrupt(tmp_path, "mesh.tetwild", "tetrahedralize_piece",
                           ["mesh", str(SMALL), "--quiet", "--no-cache", "--out", str(tmp_path)], signal.SIGINT)
    assert code == 2 and "interrupted" in err and "Traceback" not in err
    assert not tmp_path.exists() or not any(tmp_path.iterdir())


# --- 4. validation up front -----------------------------------------------------------------------

@pytest.mark.parametrize("key", ["mesh.size_tooth_mm", "material.yield_strength_mpa", "verify.solver"])
def test_gap_only_sweep_of_a_key_it_cannot_change_exits_2(tmp_path, capsys, key):
    code, err = _run(capsys, "sweep", str(SMALL), "--vary", f"{key}=0.05:0.1:2", "--gap-only", "--workers", "1",
                     "--out", str(tmp_path))
    assert code == 2 and key in err and "gear sections" in err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("command", ["mesh", "verify"])
def test_too_fine_a_mesh_is_refused_with_its_estimate(tmp_path, capsys, command):
    path = _case(tmp_path, lambda raw: raw["mesh"].update(size_tooth_mm=0.005), source=SMALL)
    t0 = time.perf_counter()
    code, err = _run(capsys, command, str(path), "--quiet", "--out", str(tmp_path / "out"))
    assert code == 2 and "too large to mesh" in err and "elements" in err and "GB" in err
    assert time.perf_counter() - t0 < 5.0 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("extent, text", [({"extent": "sector"}, "sector of 30 deg"),
                                          ({"extent": "sector", "sector_deg": 12.0}, "sector of 12 deg"),
                                          ({"extent": "full"}, "full")])
def test_verify_refuses_other_extents_before_meshing(tmp_path, capsys, extent, text):
    path = _case(tmp_path, lambda raw: raw["mesh"].update(extent), source=SMALL)
    code, err = _run(capsys, "verify", str(path), "--quiet", "--out", str(tmp_path / "out"))
    assert code == 2 and "mesh.extent" in err and text in err and "quarter or half" in err
    assert not (tmp_path / "out").exists()
