"""Bad inputs a new user tries (issue 27, items 3-6; docs/bad-input.md): each case gets one
line on stderr that says what happened and what to do, and nothing on disk is overwritten
or left half-written.

Most cases run in-process (``contactsim.cli.main([...])``) with the failure monkeypatched
in (a full disk is an ``OSError(ENOSPC)`` raised by the writer: no real disk is filled);
only the signal cases start a subprocess, and they wait for what the command prints at a
fixed point (an environment-variable hook), never for a time.
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from contactsim.cli import main

SRC = str(Path(__file__).resolve().parents[1] / "src")
#: the loaded ring, built once per module into a file (building it takes seconds)
RING: dict[str, str] = {}


@pytest.fixture(scope="module", autouse=True)
def ring_file(tmp_path_factory):
    from contactsim import resolve_model

    path = tmp_path_factory.mktemp("tyre") / "ring-loaded.h5"
    resolve_model("builtin:ring-loaded").save(path)
    RING["path"] = str(path)
    return path


def tiny() -> list[str]:
    """A tiny run: the loaded ring on a flat road, 20 steps."""
    return ["--tyre", RING["path"], "--road", "flat", "--duration", "0.002", "--dt", "1e-4",
            "--no-progress"]  # fmt: skip


def _err_line(capsys) -> str:
    """The one line the command printed on stderr (asserted to be one; the set-up's
    warnings about the inputs aside)."""
    err = capsys.readouterr().err.strip().splitlines()
    err = [ln for ln in err if ": warning: " not in ln]
    assert len(err) == 1, err
    return err[0]


def _simulate(tmp_path, *extra):
    return main(["simulate", *tiny(), "--out", str(tmp_path / "run.h5"), *extra])


# ----------------------------------------------------------------------------- item 1: outputs
def _road_file(tmp_path) -> Path:
    import numpy as np

    from contactsim.roads import Road, save_road

    x = np.arange(2001) * 5e-4
    return save_road(Road(5e-4 * np.sin(2 * np.pi * x / 0.01), 5e-4), tmp_path / "road.csv")


def case_out_is_the_road(tmp_path, monkeypatch):
    road = _road_file(tmp_path)
    before = road.read_bytes()
    rc = main(["simulate", "--tyre", RING["path"], "--road", str(road),
               "--out", str(road), "--no-rrd", "--no-progress"])  # fmt: skip
    assert road.read_bytes() == before
    return rc, ["--out", "--road", "overwrite the input"]


def case_rrd_is_the_tyre_through_a_link(tmp_path, monkeypatch):
    import shutil

    tyre = Path(shutil.copy(RING["path"], tmp_path / "tyre.h5"))
    link = tmp_path / "view.rrd"
    link.symlink_to(tyre)
    before = tyre.read_bytes()
    rc = main(["simulate", "--tyre", str(tyre), "--road", "flat", "--out",
               str(tmp_path / "run.h5"), "--rrd", str(link), "--no-progress"])  # fmt: skip
    assert tyre.read_bytes() == before
    return rc, ["--rrd", "--tyre", "overwrite the input"]


def case_road_make_onto_its_spec(tmp_path, monkeypatch):
    road = _road_file(tmp_path)
    before = road.read_bytes()
    rc = main(["road", "make", str(road), "--out", str(road)])
    assert road.read_bytes() == before
    return rc, ["--out", "SPEC", "overwrite the input"]


def _no_space(*args, **kw):
    raise OSError(errno.ENOSPC, "No space left on device")


def case_disk_full_writing_the_result(tmp_path, monkeypatch):
    from contactsim import SimulationResult

    out = tmp_path / "run.h5"
    out.write_bytes(b"the previous result")
    monkeypatch.setattr(SimulationResult, "save", _no_space)
    rc = _simulate(tmp_path, "--no-rrd")
    assert out.read_bytes() == b"the previous result", "the previous file is left as it was"
    assert [p.name for p in tmp_path.iterdir()] == ["run.h5"], "no temporary file left"
    return rc, ["no space left on the device for", "run.h5", "MB free", "--out on another disk"]


def case_disk_full_writing_the_recording(tmp_path, monkeypatch):
    """Rerun's file sink does not raise on a full disk: it leaves a truncated file, which
    the read-back finds (here the writer's output is cut to half, and the device reported
    as full)."""
    from contactsim import SimulationResult
    from contactsim.cli import _common

    log = SimulationResult.log_rerun

    def truncated(self, path, **kw):
        stats = log(self, path, **kw)
        data = Path(path).read_bytes()
        Path(path).write_bytes(data[: len(data) // 2])
        return stats

    monkeypatch.setattr(SimulationResult, "log_rerun", truncated)
    # the device fills up during the run: the check before the loop saw room
    monkeypatch.setattr(_common, "check_free_space", lambda items: None)
    monkeypatch.setattr(_common, "free_bytes", lambda path: 1000)
    rc = _simulate(tmp_path)
    assert not (tmp_path / "run.rrd").exists(), "no truncated recording under the real name"
    assert (tmp_path / "run.h5").is_file(), "the result before it is whole"
    return rc, ["no space left on the device for", "run.rrd", "--rrd on another disk"]


def case_disk_full_before_the_run(tmp_path, monkeypatch):
    from contactsim.cli import _common

    monkeypatch.setattr(_common, "free_bytes", lambda path: 10_000)
    rc = _simulate(tmp_path)
    assert not list(tmp_path.iterdir()), "refused before the loop: nothing written"
    return rc, ["no space left on the device for", "run.h5 and", "run.rrd", "0.01 MB free"]


def case_disk_quota_full(tmp_path, monkeypatch):
    from contactsim import SimulationResult

    def over_quota(*args, **kw):
        raise OSError(errno.EDQUOT, "Disk quota exceeded")

    monkeypatch.setattr(SimulationResult, "save", over_quota)
    rc = _simulate(tmp_path, "--no-rrd")
    assert not list(tmp_path.iterdir())
    return rc, ["no space left on the device for", "the disk quota is full", "--out on another"]


def case_unreadable_write_keeps_the_previous_file(tmp_path, monkeypatch):
    from contactsim import SimulationResult

    out = tmp_path / "run.h5"
    out.write_bytes(b"the previous result")
    monkeypatch.setattr(SimulationResult, "save", lambda self, p: Path(p).write_bytes(b"x"))
    rc = _simulate(tmp_path, "--no-rrd")
    assert out.read_bytes() == b"the previous result"
    return rc, ["writing", "does not read back", "previous file is left as it was"]


def case_green_disk_full(tmp_path, monkeypatch):
    import h5py

    monkeypatch.setattr(h5py.File, "create_dataset", _no_space)
    rc = main(["green", RING["path"], "--duration", "0.001", "--out", str(tmp_path / "g.h5")])
    assert not list(tmp_path.iterdir())
    return rc, ["no space left on the device for", "g.h5", "--out on another disk"]


# ----------------------------------------------------------------------------- item 3: report
def _fake_study(calls, fail=False):
    """A stand-in for run_paper_study (the study takes minutes): records its config and
    writes its files into the folder it is given (or fails half-way)."""

    def run(out, cfg, progress=True):
        calls.append(cfg)
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.md").write_text("# new study\n")
        if fail:
            raise OSError(errno.ENOSPC, "No space left on device")
        (out / "metrics.json").write_text("{}")
        return {"files": [str(out / "summary.md")], "seconds": 1.0, "verdicts": [], "notes": []}

    return run


def case_report_into_the_checkout_docs(tmp_path, monkeypatch):
    import contactsim.study

    calls = []
    monkeypatch.setattr(contactsim.study, "run_paper_study", _fake_study(calls))
    checkout = tmp_path / "checkout"
    (checkout / "docs" / "paper-study").mkdir(parents=True)
    (checkout / "pyproject.toml").write_text('[project]\nname = "contactsim"\n')
    monkeypatch.chdir(checkout)
    rc = main(["report", "--quick", "--out", "docs/paper-study"])
    assert not calls, "refused before the study"
    return rc, ["--out docs/paper-study is inside the docs of the contactsim checkout", "--force"]


def case_report_into_the_installed_package(tmp_path, monkeypatch):
    import contactsim
    import contactsim.study

    calls = []
    monkeypatch.setattr(contactsim.study, "run_paper_study", _fake_study(calls))
    inside = Path(contactsim.__file__).parent / "data" / "study"
    rc = main(["report", "--quick", "--out", str(inside)])
    assert not calls and not inside.exists()
    return rc, ["is inside the installed package", "--force"]


def case_report_disk_full_keeps_the_earlier_study(tmp_path, monkeypatch):
    import contactsim.study

    out = tmp_path / "paper-study"
    out.mkdir()
    (out / "summary.md").write_text("# earlier study\n")
    monkeypatch.setattr(contactsim.study, "run_paper_study", _fake_study([], fail=True))
    rc = main(["report", "--quick", "--out", str(out)])
    assert (out / "summary.md").read_text() == "# earlier study\n"
    assert [p.name for p in tmp_path.iterdir()] == ["paper-study"], "no temporary folder left"
    return rc, ["no space left on the device for", "paper-study", "--out on another disk"]


def test_report_quick_runs_and_defaults_outside_the_docs(tmp_path, monkeypatch, capsys):
    """--quick used to end in an IndexError: its 0.05 s contact runs minus the study's
    0.05 s start left one sample. It now leaves out 0.01 s; the default --out is
    ./paper-study, written through a temporary folder and moved into place."""
    import numpy as np

    import contactsim.study
    from contactsim.study._contact import ContactRecord
    from contactsim.study._extension import run_metrics

    calls = []
    monkeypatch.setattr(contactsim.study, "run_paper_study", _fake_study(calls))
    monkeypatch.chdir(tmp_path)
    assert main(["report", "--quick"]) == 0, capsys.readouterr().err
    (cfg,) = calls
    assert cfg.contact_duration == 0.05 and cfg.contact_skip_s == 0.01
    assert sorted(p.name for p in (tmp_path / "paper-study").iterdir()) == [
        "metrics.json",
        "summary.md",
    ]
    assert [p.name for p in tmp_path.iterdir()] == ["paper-study"]
    # the metrics of a --quick contact run (what raised the IndexError)
    dt = 4e-5
    t = np.arange(int(round(cfg.contact_duration / dt)) + 1) * dt
    rec = ContactRecord(t, 2750 + np.sin(2 * np.pi * 400 * t), np.zeros_like(t), {"dt": dt})
    m = run_metrics(rec, 800.0, cfg.contact_skip_s)
    assert np.isfinite(m["rms_fluct_N"]) and m["band_hz"]


# ----------------------------------------------------------------------------- item 4: caches
@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    """The caches (FE tyre builds, eigen solutions) in a fresh folder of this test."""
    d = tmp_path / "cache"
    monkeypatch.setenv("CONTACTSIM_CACHE_DIR", str(d))
    return d


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _fake_fe_builder(calls):
    """A stand-in for the FE build (minutes with FElupe): the spring ring, instantly."""
    from _fixtures import spring_ring

    def build(**params):
        calls.append(params)
        basis = spring_ring(24, n_modes=12, loaded=True)
        freqs = [float(f) for f in basis.frequencies_hz]
        info = {"load_N": 2750.0, "static_contact_force_N": 2750.0, "n_modes": 12,
                "n_dof": 72, "frequencies_hz": freqs, "build_seconds": 0.1}  # fmt: skip
        return basis, info

    return build


@pytest.mark.parametrize("damage", ["truncate-basis", "flip-a-byte", "truncate-json"])
def test_damaged_fe_tyre_cache_entry_is_rebuilt(cache_dir, monkeypatch, capsys, damage):
    """build-tyre fe3d through the cache: a damaged entry is one line on stderr and a
    rebuild, and the rerun after it is a hit again (no --rebuild needed)."""
    from contactsim.tyres.fe3d import _cache

    calls = []
    monkeypatch.setattr(_cache, "build_fe3d", _fake_fe_builder(calls))
    argv = ["build-tyre", "fe3d", "--quiet"]
    assert main(argv) == 0 and len(calls) == 1
    (h5,) = cache_dir.glob("*.h5")
    js = h5.with_suffix(".json")
    assert "cache_sha256" in js.read_text()
    if damage == "truncate-basis":
        _truncate(h5)
    elif damage == "flip-a-byte":
        data = bytearray(h5.read_bytes())
        data[len(data) // 2] ^= 0xFF
        h5.write_bytes(bytes(data))
    else:
        _truncate(js)
    capsys.readouterr()
    assert main(argv) == 0 and len(calls) == 2, "rebuilt"
    cap = capsys.readouterr()
    why = "checksum mismatch"
    if damage == "truncate-json":
        why = "unreadable measurements: JSONDecodeError"
    assert cap.err.strip() == (
        f"contactsim build-tyre: RuntimeWarning: FE tyre cache entry {h5} was damaged "
        f"({why}); rebuilding it"
    )
    assert "(cached)" not in cap.out
    assert main(argv) == 0 and len(calls) == 2, "the rebuilt entry is a hit"
    assert "(cached)" in capsys.readouterr().out


def test_damaged_static_checkpoint_is_solved_again(tmp_path):
    from types import SimpleNamespace

    import numpy as np

    from contactsim.tyres.fe3d._checkpoint import restore_static, save_static

    build = SimpleNamespace(
        static_force=np.ones((3, 3)), u_inflated=np.zeros(9), road_z=-0.29, deflection=0.02,
        load_curve=np.ones((4, 2)), contact_nodes=np.arange(3), mesh=SimpleNamespace(n_points=3),
        seconds={"static": 1.0},
    )  # fmt: skip
    path = tmp_path / "k.static.npz"
    save_static(path, build, SimpleNamespace(u=np.arange(9.0)), "sig")
    other_mesh = SimpleNamespace(n_points=4)  # intact, but another mesh: None, no warning
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert restore_static(path, other_mesh, None, 2e5, "sig") is None
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["u_full"] = arrays["u_full"] + 1.0  # a payload that is not what was stored
    np.savez(path, **arrays)
    with pytest.warns(RuntimeWarning, match=r"was damaged \(checksum mismatch\); rebuilding it"):
        assert restore_static(path, other_mesh, None, 2e5, "sig") is None
    assert not path.exists()


@pytest.mark.usefixtures("contact_kernels")
def test_truncated_eigen_cache_entry_is_rebuilt(cache_dir, tmp_path, capsys):
    """simulate through the eigen cache: the entry truncated, the rerun says so in one
    line and solves again; a payload changed under the same key is caught by its SHA-256."""
    import json

    import numpy as np

    out = tmp_path / "run.h5"
    argv = ["simulate", *tiny(), "--out", str(out), "--no-rrd"]
    assert main(argv) == 0
    entries = sorted((cache_dir / "eigen").glob("*.npz"))
    assert entries
    for e in entries:
        _truncate(e)
    capsys.readouterr()
    assert main(argv) == 0
    err = [ln for ln in capsys.readouterr().err.splitlines() if "cache entry" in ln]
    assert err and all("was damaged (unreadable: BadZipFile" in ln for ln in err), err
    assert all(ln.endswith("; rebuilding it") for ln in err)
    # a payload rewritten with its old metadata: the checksum differs
    (e, *_) = sorted((cache_dir / "eigen").glob("*.npz"))
    with np.load(e) as z:
        arrays = {k: z[k] for k in z.files}
    assert json.loads(str(arrays["meta"][()]))["sha256"]
    name = next(k for k in arrays if k != "meta")
    arrays[name] = arrays[name] * 2
    with open(e, "wb") as f:
        np.savez(f, **arrays)
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert f"eigen cache entry {e} was damaged (checksum mismatch); rebuilding it" in err, err


# ----------------------------------------------------------------------------- item 5: viewer
def _small_rrd(tmp_path) -> Path:
    """A small recording of a synthetic result (tests/_viz_fixtures.py)."""
    from _viz_fixtures import make_result
    from contactsim.viz import log_result

    path = tmp_path / "run.rrd"
    log_result(make_result(nt=50), path, blueprint=False)
    return path


def case_view_check_on_a_truncated_recording(tmp_path, monkeypatch):
    rrd = _small_rrd(tmp_path)
    _truncate(rrd)
    return main(["view", "--check", str(rrd)]), ["run.rrd is truncated or damaged", "--rrd"]


def _listening_socket():
    import socket

    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("127.0.0.1", 0))
    s.listen()
    return s


def _case_view_port_taken(which):
    def case(tmp_path, monkeypatch):
        import contactsim.viz

        rrd = _small_rrd(tmp_path)
        started = []
        monkeypatch.setattr(contactsim.viz, "run_viewer", lambda cmd: started.append(cmd) or 0)
        with _listening_socket() as busy:
            port = str(busy.getsockname()[1])
            ports = ["--port", port, "--grpc-port", "0"] if which == "web" else ["--port", "0"]
            if which == "grpc":
                ports += ["--grpc-port", port]
            rc = main(["view", "--web", *ports, str(rrd)])
        assert not started, "refused before the viewer starts"
        option = "--port" if which == "web" else "--grpc-port"
        return rc, [f"port {port} on 127.0.0.1", "is in use", f"give {option} "]

    return case


def _free_ports(n: int) -> list[int]:
    import socket

    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


@pytest.mark.parametrize(
    "sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["SIGINT", "SIGTERM", "SIGKILL"]
)
def test_view_web_child_ends_with_its_parent(tmp_path, sig):
    """view --web serves through rerun's binary; a signal to contactsim (even SIGKILL)
    ends the viewer too, so neither port is left listening. Waits on conditions (the ports
    listening, the ports free), never for a time."""
    import time

    from contactsim.viz import listen_problem

    rrd = _small_rrd(tmp_path)
    web, grpc = _free_ports(2)
    proc = subprocess.Popen(
        [sys.executable, "-m", "contactsim", "view", "--web", "--port", str(web),
         "--grpc-port", str(grpc), str(rrd)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        env=_env(BROWSER="true"),  # the page's URL goes to `true`: no browser
    )  # fmt: skip
    deadline = time.monotonic() + 120
    try:
        while any(listen_problem("127.0.0.1", p) is None for p in (web, grpc)):
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline, "the viewer never listened"
            time.sleep(0.05)
        proc.send_signal(sig)
        err = proc.communicate(timeout=60)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == (-9 if sig == signal.SIGKILL else 128 + sig), err
    if sig != signal.SIGKILL:
        assert "Traceback" not in err and f"interrupted ({sig.name})" in err, err
    # contactsim waits for its viewer before it exits; after SIGKILL the viewer gets
    # SIGTERM from the kernel (PR_SET_PDEATHSIG) and ends on its own
    while any(listen_problem("127.0.0.1", p) is not None for p in (web, grpc)):
        assert time.monotonic() < deadline, "a port is still listening"
        time.sleep(0.05)


# ----------------------------------------------------------------------------- item 6: sweeps
SWEEP_TOML = """\
[sweep]
tyre = ["builtin:ring-loaded"]
speed_kmh = [40]
road = ["flat"]
duration = 0.002
dt = 1e-4
"""


def _dead_pid() -> int:
    """The pid of a process that has ended (reaped): not alive on this host."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _write_lock(store: Path, pid: int, host: str | None = None) -> Path:
    import json
    import socket

    from contactsim.sweep._store import LOCK_NAME

    store.mkdir(parents=True, exist_ok=True)
    lock = store / LOCK_NAME
    owner = {"pid": pid, "host": host or socket.gethostname(), "since": "2026-01-01 00:00:00"}
    lock.write_text(json.dumps(owner))
    return lock


def case_second_sweep_on_a_store(tmp_path, monkeypatch):
    """A sweep running (a live process of this host holds the lock): refused before any
    case, naming its pid and host."""
    import socket

    pytest.importorskip("distributed")
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP_TOML)
    store = tmp_path / "s.zarr"
    owner = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"],
                             stdin=subprocess.PIPE)  # fmt: skip
    try:
        lock = _write_lock(store, owner.pid)
        before = lock.read_text()
        rc = main(["sweep", str(spec), "--out", str(store), "--no-progress"])
        assert lock.read_text() == before, "the owner's lock is left alone"
    finally:
        owner.stdin.close()
        owner.wait()
    host = socket.gethostname()
    return rc, [f"is being written by another sweep (pid {owner.pid} on {host}", "--out"]


def case_sweep_table_typo(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP_TOML.replace("[sweep]", "[sweeep]"))
    rc = main(["sweep", str(spec), "--out", str(tmp_path / "s.zarr")])
    return rc, ["unknown table [sweeep] (did you mean [sweep]?)"]


def _store_args(tmp_path):
    pytest.importorskip("zarr")
    from contactsim.sweep import load_spec
    from contactsim.sweep._case import band_centres

    spec = load_spec({"sweep": {"tyre": "builtin:ring", "speed_kmh": 40, "road": "flat",
                                "duration": 0.002, "dt": 1e-4}})  # fmt: skip
    return spec, band_centres(0.002, 1e-4)


def test_stale_sweep_lock_is_taken_over_in_one_line(tmp_path):
    """A lock whose pid is gone on this host: taken over (one warning), released when the
    store is closed; the store is created in the folder that held only the lock."""
    from contactsim.sweep._store import LOCK_NAME, SweepStore

    spec, bands = _store_args(tmp_path)
    store = tmp_path / "s.zarr"
    pid = _dead_pid()
    _write_lock(store, pid)
    with pytest.warns(RuntimeWarning, match=rf"took over the lock .*\(pid {pid} on ") as rec:
        s = SweepStore(store, spec, bands)
    assert len(rec) == 1
    assert json_pid(store / LOCK_NAME) == os.getpid()
    assert not s.done().any()
    s.close()
    assert not (store / LOCK_NAME).exists()
    with SweepStore(store, spec, bands) as again:  # reopened (resume), no warning
        assert json_pid(store / LOCK_NAME) == os.getpid()
        assert again.done().shape == spec.shape


def json_pid(lock: Path) -> int:
    import json

    return json.loads(lock.read_text())["pid"]


def test_sweep_lock_one_writer_and_a_safe_take_over(tmp_path):
    """O_EXCL: a second lock on the store is refused while the first is held (the same
    live process), and a take-over judged on a stale lock never removes the lock that
    replaced it."""
    from contactsim.sweep import StoreLockedError
    from contactsim.sweep._store import StoreLock

    store = tmp_path / "s.zarr"
    lock = _write_lock(store, _dead_pid())
    stale = lock.read_text()
    a, b = StoreLock(store), StoreLock(store)
    assert a.acquire()["pid"] != os.getpid(), "took over the dead owner"
    with pytest.raises(StoreLockedError, match=rf"pid {os.getpid()} on "):
        b.acquire()
    assert b._take_over(stale) and lock.exists(), "a late take-over leaves a's lock"
    with pytest.raises(StoreLockedError):
        b.acquire()
    a.release()
    assert not lock.exists()
    assert b.acquire() is None
    b.release()
    # a lock from another host cannot be checked from here: refused, never taken over
    _write_lock(store, _dead_pid(), host="some-other-host")
    with pytest.raises(StoreLockedError, match="on some-other-host"):
        StoreLock(store).acquire()


# ----------------------------------------------------------------------------- item 2: options
#: issue 27 item 2: an option the command's other options would not use is refused in one
#: line naming it, before any work (tests/test_cli_options_effect.py walks every option).
#: name -> (arguments, words of the line); ``@road`` is a sampled road file, ``@spectrum`` a
#: texture spectrum, ``@rrd`` a recording, ``@tyre`` the loaded ring's basis file, ``@tmp/X``
#: a file of the case's folder
IGNORED_OPTIONS = {
    "road-make-spec-with-a-synthesis-option": (
        ["road", "make", "sine:amp=0.5mm,wl=10mm", "--length-m", "0.1", "--seed", "3", "--out",
         "@tmp/r.npz"], ["--seed shapes a road synthesised from --spectrum FILE", "seed="]),
    "road-make-sampled-road-with-dx": (
        ["road", "make", "@road", "--dx-mm", "1", "--out", "@tmp/r.npz"],
        ["--dx-mm samples an analytic SPEC or a --spectrum road", "already sampled", "dx="]),
    "road-make-sampled-road-length-alone": (
        ["road", "make", "@road", "--length-m", "5", "--out", "@tmp/r.npz"],
        ["--length-m 5 with the sampled road", "needs --repeat or --mirror"]),
    "road-make-analytic-road-repeated": (
        ["road", "make", "sine:amp=0.5mm,wl=10mm", "--length-m", "0.1", "--repeat", "--out",
         "@tmp/r.npz"], ["--repeat extends a sampled road", "analytic"]),
    "road-make-spectrum-repeated": (
        ["road", "make", "--spectrum", "@spectrum", "--mirror", "--out", "@tmp/r.npz"],
        ["--mirror extends a sampled SPEC road", "--length-m"]),
    "road-make-lateral-options-without-width": (
        ["road", "make", "--spectrum", "@spectrum", "--lc-mm", "3", "--out", "@tmp/r.npz"],
        ["--lc-mm shapes a 2D map", "add --width-mm"]),
    "road-make-library-with-road-options": (
        ["road", "make", "--library", "@tmp/lib", "--seed", "2", "--out", "@tmp/r.npz"],
        ["--out/--seed: --library DIR (re)builds the curated surfaces", "not used"]),
    "road-make-captif-without-library": (
        ["road", "make", "flat", "--captif", "@tmp/c", "--out", "@tmp/r.npz"],
        ["--captif DIR is the CAPTIF folder of --library DIR"]),
    "road-reader-option-on-a-spec": (
        ["road", "make", "flat", "--length-m", "0.1", "--units", "m", "--out", "@tmp/r.npz"],
        ["--units applies to a road read from a file", "FILE:units=m"]),
    "road-reader-option-its-file-does-not-take": (
        ["road", "info", "@road-npz", "--max-gap-mm", "20"],
        ["--max-gap-mm applies to other road files", "the reader of road.npz takes units"]),
    "road-info-mpd-options-on-an-analytic-road": (
        ["road", "info", "sine:amp=0.5mm,wl=10mm", "--spike-alpha", "6"],
        ["--spike-alpha sets the MPD of a sampled road", "analytic", "road make"]),
    "simulate-rrd-and-no-rrd": (
        ["simulate", "--no-rrd", "--rrd", "@tmp/x.rrd"], ["--rrd FILE", "--no-rrd", "drop one"]),
    "simulate-history-of-the-recursive-engine": (
        ["simulate", "--grid", "nodes", "--history", "500"], ["--history is the convolution length",
                                           "add --engine direct"]),
    "simulate-precision-of-a-convolution-engine": (
        ["simulate", "--grid", "nodes", "--engine", "table", "--precision", "single"],
        ["--precision is the storage of the recursive engine", "--engine table stores none"]),
    "simulate-suspension-with-a-fixed-axle": (
        ["simulate", "--axle", "fixed", "--suspension-stiffness-n-m", "5e4"],
        ["--suspension-stiffness-n-m sets the suspension", "--axle fixed"]),
    "simulate-tread-modulus-without-an-elastic-tread": (
        ["simulate", "--grid", "nodes", "--tread", "none", "--tread-modulus-mpa", "10"],
        ["--tread-modulus-mpa is the modulus of an elastic tread", "--tread none has no layer"]),
    "simulate-tread-thickness-without-a-layer": (
        ["simulate", "--grid-mm", "2", "--tread-thickness-mm", "4"],
        ["--tread-thickness-mm is the layer of", "regular grid"]),
    "simulate-lcp-on-a-regular-grid": (
        ["simulate", "--grid-mm", "2", "--lcp", "pgs"], [
            "--lcp pgs runs on the FE contact nodes only", "projected CG", "add --grid nodes"]),
    "simulate-node-only-option-on-the-default-grid": (
        ["simulate", "--engine", "direct"], [
            "--engine direct runs on the FE contact nodes only", "add --grid nodes"]),
    "simulate-grid-nodes-with-a-grid-spacing": (
        ["simulate", "--grid", "nodes", "--grid-mm", "2"], [
            "--grid-mm sets a regular grid", "--grid nodes runs the FE contact nodes"]),
    "view-port-without-web": (
        ["view", "--port", "9091", "@rrd"], ["--port is the web viewer's page", "add --web"]),
    "check-basis-n-plot-without-plot": (
        ["check-basis", "@tyre", "--n-plot", "2"], ["--n-plot", "add --plot FILE"]),
    "build-tyre-ring-with-fe3d-options": (
        ["build-tyre", "ring", "--spacing", "6", "--no-cache"],
        ["--spacing/--no-cache are for build-tyre fe3d", "--load, --pressure and --modes"]),
    "build-tyre-rebuild-and-no-cache": (
        ["build-tyre", "fe3d", "--no-cache", "--rebuild"], ["--rebuild", "--no-cache", "drop one"]),
    "build-tyre-max-freq-with-a-mode-count": (
        ["build-tyre", "fe3d", "--max-freq", "500"], ["--max-freq is the cut-off of --modes all",
                                                      "(600)"]),
    "report-quick-with-tyres": (
        ["report", "--quick", "--loaded", "builtin:fe3d"],
        ["--loaded: --quick runs the ring tyres", "drop --quick"]),
    "report-heavy-load-with-heavy": (
        ["report", "--heavy", "builtin:ring-loaded", "--heavy-load", "5000"],
        ["--heavy-load builds the second tyre", "--heavy TYRE", "drop one"]),
    "report-contact-options-without-speeds": (
        ["report", "--contact-speeds-kmh", "--seeds", "1", "2"],
        ["--seeds sets the textured contact runs", "empty --contact-speeds-kmh"]),
    "sweep-threads-with-a-scheduler": (
        ["sweep", "@tmp/s.toml", "--out", "@tmp/s.zarr", "--scheduler", "tcp://127.0.0.1:1",
         "--threads"], ["--threads", "--scheduler", "drop one"]),
    "import-option-of-another-format": (
        ["import", "calculix", "@tyre", "--rim-nset", "RIM", "--out", "@tmp/b.h5"],
        ["--rim-nset is for abaqus", "calculix"]),
    "import-n-modes-of-files-with-modes": (
        ["import", "uff", "@tyre", "--n-modes", "20", "--out", "@tmp/b.h5"],
        ["--n-modes is the number of modes solved from K and M", "uff files hold their modes"]),
}  # fmt: skip


def _ignored_option_case(argv: list[str], words: list[str]):
    def case(tmp_path, monkeypatch):
        from contactsim.roads import Road, save_road

        monkeypatch.chdir(tmp_path)
        files = {
            "road": lambda: _road_file(tmp_path),
            "road-npz": lambda: save_road(Road(np.zeros(201), 5e-4), tmp_path / "road.npz"),
            "spectrum": lambda: _write(tmp_path / "s.csv", "wavelength_mm,level_db\n10,46\n5,41\n"),
            "rrd": lambda: _small_rrd(tmp_path),
            "tyre": lambda: RING["path"],
        }
        args = []
        for a in argv:
            if a.startswith("@tmp/"):
                args.append(str(tmp_path / a[5:]))
            elif a.startswith("@"):
                args.append(str(files[a[1:]]()))
            else:
                args.append(a)
        before = sorted(tmp_path.iterdir())
        rc = main(args)
        assert sorted(tmp_path.iterdir()) == before, "refused before writing anything"
        return rc, words

    return case


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


CASES = {
    "out-is-the-road": case_out_is_the_road,
    "rrd-is-the-tyre-via-a-link": case_rrd_is_the_tyre_through_a_link,
    "road-make-onto-its-spec": case_road_make_onto_its_spec,
    "disk-full-before-the-run": case_disk_full_before_the_run,
    "disk-full-writing-the-result": case_disk_full_writing_the_result,
    "disk-full-writing-the-rrd": case_disk_full_writing_the_recording,
    "disk-quota-full": case_disk_quota_full,
    "unreadable-write": case_unreadable_write_keeps_the_previous_file,
    "green-disk-full": case_green_disk_full,
    "report-into-the-checkout-docs": case_report_into_the_checkout_docs,
    "report-into-the-installed-package": case_report_into_the_installed_package,
    "report-disk-full": case_report_disk_full_keeps_the_earlier_study,
    "view-check-truncated-rrd": case_view_check_on_a_truncated_recording,
    "view-web-port-taken": _case_view_port_taken("web"),
    "view-grpc-port-taken": _case_view_port_taken("grpc"),
    "second-sweep-on-a-store": case_second_sweep_on_a_store,
    "sweep-table-typo": case_sweep_table_typo,
    **{name: _ignored_option_case(*case) for name, case in IGNORED_OPTIONS.items()},
}


def test_the_doc_lists_every_case():
    """docs/bad-input.md names each case of this file in its "test" column, and names
    none that is not here."""
    import re

    doc = (Path(__file__).resolve().parents[1] / "docs" / "bad-input.md").read_text()
    named = set()
    for row in doc.splitlines():
        cells = [c.strip() for c in row.split("|")]
        if len(cells) > 2 and cells[-2].startswith("`"):
            named |= set(re.findall(r"`([^`]+)`", cells[-2]))
    tests = {n for n in globals() if n.startswith("test_")}
    for name in named:
        base = name.split("[")[0]
        ok = name in CASES or base in tests or base.startswith("...") or "/" in name
        assert ok, f"docs/bad-input.md names {name!r}, which is no case here"
    assert set(CASES) <= named, f"cases missing from docs/bad-input.md: {set(CASES) - named}"


@pytest.mark.usefixtures("contact_kernels")
@pytest.mark.parametrize("name", list(CASES))
def test_bad_input(name, tmp_path, monkeypatch, capsys):
    """Each case: exit 2, one line on stderr with the words of docs/bad-input.md, no
    traceback."""
    work = tmp_path / "work"
    work.mkdir()
    capsys.readouterr()
    rc, words = CASES[name](work, monkeypatch)
    line = _err_line(capsys)
    assert rc == 2, line
    for w in words:
        assert w in line, (w, line)


# ----------------------------------------------------------------------------- item 2: late signals
def _env(**extra) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("NUMBA_CACHE_DIR", str(Path(SRC).parent / ".numba_cache"))
    env.setdefault("MPLBACKEND", "Agg")
    env.update(extra)
    return env


@pytest.mark.parametrize("point", ["returned", "exit", "teardown"])
def test_sigterm_after_the_summary_says_the_files_are_complete(tmp_path, point):
    """SIGTERM once both files are written and checked: after the summary (the command
    has returned), at the end of ``main`` and in the interpreter's last shut-down stage
    (where Python runs no handler: the signal is ignored). The ``CONTACTSIM_PAUSE_AT``
    hook holds the command at that point and says so; the signal is sent only then, and
    stdin closed after it lets a command that ignored it go on."""
    from contactsim import SimulationResult
    from contactsim.viz import verify_rrd

    out = tmp_path / "run.h5"
    proc = subprocess.Popen(
        [sys.executable, "-m", "contactsim", "simulate", *tiny(), "--out", str(out)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(CONTACTSIM_PAUSE_AT=point),
    )
    try:
        lines = []
        for line in proc.stderr:
            lines.append(line)
            if f"paused at {point}" in line:
                break
        else:
            pytest.fail(f"no pause at {point}: {''.join(lines)}")
        proc.send_signal(signal.SIGTERM)
        stdout, rest = proc.communicate(timeout=120)  # closes stdin
    finally:
        if proc.poll() is None:
            proc.kill()
    err = "".join(lines) + rest
    assert proc.returncode == 0, err
    assert "wrote" in stdout and "Traceback" not in err, err
    assert "nothing" not in err and "interrupted" not in err, err
    late = [ln for ln in err.splitlines() if "SIGTERM came after" in ln]
    if point == "teardown":
        assert not late, err  # ignored: the summary's "wrote" stays the last word
    else:
        assert len(late) == 1, err
        assert str(out) in late[0] and "run.rrd" in late[0] and "complete (exit 0)" in late[0]
    assert SimulationResult.load(out).n_steps == 20
    assert "/forces/total" in verify_rrd(tmp_path / "run.rrd")
