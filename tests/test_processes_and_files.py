"""Worker processes die with their parent (SIGKILL included); the temporaries of killed writers are removed.

Issue 15 item 5. The process tests start a parent in a subprocess, SIGKILL it, and wait (bounded) for its workers
to be gone; they read /proc, so they run on Linux only.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from underactuated_os.io import (
    STALE_AGE_S,
    atomic_path,
    atomic_write_text,
    remove_stale_temporaries,
    stale_temporaries,
)
from underactuated_os.studies.robustness import process_pool
from underactuated_os.studies.robustness.store import ResultStore

ROOT = Path(__file__).resolve().parents[1]
linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _state(pid: int) -> str | None:
    """The /proc state letter of a process (None when it does not exist)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat[stat.rfind(")") + 2:][:1]


def _running(pid: int) -> bool:
    return _state(pid) not in (None, "Z", "X")


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat[stat.rfind(")") + 2:].split()[1]) == pid:
                out.append(int(d.name))
    return out


def _wait_until(predicate, timeout_s: float, poll_s: float = 0.05) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(poll_s)
    return predicate()


def _dead_pid() -> int:
    """A PID that was a process of ours and is gone (reaped)."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    assert not _running(p.pid)
    return p.pid


def _kill(proc: subprocess.Popen, survivors=()) -> None:
    """End a test's parent process and, should the test have failed, the workers it saw (by their PIDs)."""
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=10)
    for pid in survivors:
        if _running(pid):
            os.kill(pid, signal.SIGKILL)


# ============================================================================ workers die with their parent
_POOL_PARENT = textwrap.dedent("""
    import multiprocessing, sys, time
    from underactuated_os.studies.robustness import process_pool
    pool = process_pool(2, mp_context=multiprocessing.get_context(sys.argv[1]))
    futures = [pool.submit(time.sleep, 3600) for _ in range(2)]
    print("submitted", flush=True)
    time.sleep(3600)
""")


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        kids = _children(todo.pop())
        out += kids
        todo += kids
    return out


@linux
@pytest.mark.parametrize("method", ["fork", "forkserver", "spawn"])
def test_pool_workers_die_when_the_parent_is_sigkilled(method):
    parent = subprocess.Popen([sys.executable, "-c", _POOL_PARENT, method], stdout=subprocess.PIPE, env=_env(),
                              text=True)
    workers: list[int] = []
    try:
        assert parent.stdout.readline().strip() == "submitted"
        # the two workers (under forkserver, the server's children), and the server or the tracker if any
        assert _wait_until(lambda: len(_descendants(parent.pid)) >= 2 + (method != "fork"), 60.0)
        time.sleep(0.5)
        workers = _descendants(parent.pid)
        assert all(_running(w) for w in workers)
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=10)
        assert _wait_until(lambda: not any(_running(w) for w in workers), 5.0), [_state(w) for w in workers]
    finally:
        _kill(parent, workers)


@linux
def test_the_watchdog_alone_ends_a_worker_whose_parent_dies():
    """Without the parent-death signal (other systems), the watchdog thread sees the new parent and exits."""
    code = textwrap.dedent("""
        import os, sys, time
        import underactuated_os.studies.robustness.workers as w
        w._set_parent_death_signal = lambda: False  # the watchdog only
        pid = os.fork()
        if pid == 0:
            w.die_with_parent(interval_s=0.1)
            time.sleep(3600)
            os._exit(0)
        print(pid, flush=True)
        time.sleep(3600)
    """)
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, env=_env(), text=True)
    child = None
    try:
        child = int(parent.stdout.readline())
        time.sleep(0.3)
        assert _running(child)
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=10)
        assert _wait_until(lambda: not _running(child), 5.0), _state(child)
    finally:
        _kill(parent, [child] if child else [])


def test_die_with_parent_keeps_a_live_parent():
    with process_pool(1) as pool:
        pid = pool.submit(os.getpid).result(timeout=60)
        time.sleep(0.8)  # more than the watchdog's interval
        assert pool.submit(os.getpid).result(timeout=60) == pid  # the same worker, still alive


@linux
@pytest.mark.parametrize("workers", [["--workers", "2"], []], ids=["cli-pool", "campaign-pool"])
def test_uos_robustness_sigkilled_leaves_no_worker(tmp_path, workers):
    """The issue's probe: ``uos robustness`` SIGKILLed; no worker survives and its stdout reaches end of file."""
    cmd = [sys.executable, "-m", "underactuated_os", "robustness", "--axes", "mass", "--size", "mass=0.1,0.2",
           "--n", "16", "--chunk-size", "1", "--out", str(tmp_path / "out"), *workers]
    parent = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=_env())
    kids: list[int] = []
    try:
        assert _wait_until(lambda: len(_children(parent.pid)) >= 2 or parent.poll() is not None, 120.0, 0.1)
        assert parent.poll() is None, "the campaign ended before its workers were seen"
        kids = _children(parent.pid)
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=10)
        assert _wait_until(lambda: not any(_running(k) for k in kids), 5.0), [_state(k) for k in kids]
        os.set_blocking(parent.stdout.fileno(), False)  # no process holds the pipe: it reads to its end
        assert _wait_until(lambda: parent.stdout.read() == b"", 5.0)
    finally:
        _kill(parent, kids)


# ============================================================================ temporaries of killed writers
_KILLED_WRITER = textwrap.dedent("""
    import sys, time
    from underactuated_os.io import atomic_path
    with atomic_path(sys.argv[1]) as tmp:
        tmp.write_text("half")
        print(tmp, flush=True)
        time.sleep(3600)
""")


def _killed_writer(target: Path) -> Path:
    """SIGKILL a process in the middle of an atomic write of ``target``; return the temporary it leaves."""
    p = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(target)], stdout=subprocess.PIPE, env=_env(),
                         text=True)
    try:
        tmp = Path(p.stdout.readline().strip())
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=10)
    finally:
        _kill(p)
    assert tmp.exists() and tmp.parent == target.parent
    assert tmp.name.startswith(f".{target.name}.{p.pid}.") and tmp.name.endswith(".tmp")
    return tmp


def test_the_next_write_removes_the_temporary_of_a_killed_writer(tmp_path):
    target = tmp_path / "fig6a.png"
    tmp = _killed_writer(target)
    assert not target.exists()
    atomic_write_text(target, "whole")
    assert not tmp.exists()
    assert target.read_text() == "whole"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig6a.png"]


def test_a_live_writers_temporary_is_kept(tmp_path):
    target = tmp_path / "log.npz"
    with atomic_path(target) as mine:
        mine.write_text("mine")
        assert stale_temporaries(tmp_path) == []
        atomic_write_text(target, "other")  # a second writer of the same target, same (live) process
        assert mine.exists()
    assert target.read_text() == "mine"  # the last rename wins
    # another live process's temporary
    p = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(target)], stdout=subprocess.PIPE, env=_env(),
                         text=True)
    try:
        theirs = Path(p.stdout.readline().strip())
        assert remove_stale_temporaries(tmp_path) == []
        atomic_write_text(target, "again")
        assert theirs.exists()
    finally:
        _kill(p)
    assert stale_temporaries(tmp_path) == [theirs]


def test_only_the_exact_pattern_of_a_gone_writer_is_removed(tmp_path):
    dead, live = _dead_pid(), os.getpid()
    stale = [f".x.png.{dead}.abcd_123.tmp", f".y.csv.{dead}.zzzzzzzz.tmp", ".old.png.abcdefgh.tmp"]
    kept = [f".x.png.{live}.abcdefgh.tmp",  # its writer runs
            ".young.png.abcdefgh.tmp",  # no PID, younger than a minute
            f"x.png.{dead}.abcdefgh.tmp",  # no leading dot
            f".x.png.{dead}.abcdefgh.tmp.bak", f".x.png.{dead}.ABCDEFGH.tmp",  # not tempfile's characters
            f".x.png.{dead}.abcdefg.tmp",  # 7 random characters
            ".tmp", "..tmp", "notes.txt", f".x.png.{dead}.tmp"]
    for name in stale + kept:
        (tmp_path / name).write_text("")
    old = time.time() - STALE_AGE_S - 5
    os.utime(tmp_path / ".old.png.abcdefgh.tmp", (old, old))
    outside = tmp_path.parent / f"outside-{dead}.txt"
    outside.write_text("keep me")
    (tmp_path / f".link.png.{dead}.abcdefgh.tmp").symlink_to(outside)  # a link: never followed nor removed
    (tmp_path / f".dir.png.{dead}.abcdefgh.tmp").mkdir()  # a directory: never removed
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / f".x.png.{dead}.abcdefgh.tmp").write_text("")  # another folder: not this one's

    assert [p.name for p in stale_temporaries(tmp_path, "x.png")] == [stale[0]]
    removed = remove_stale_temporaries(tmp_path)
    assert sorted(p.name for p in removed) == sorted(stale)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted(kept + [f".link.png.{dead}.abcdefgh.tmp", f".dir.png.{dead}.abcdefgh.tmp", "sub"])
    assert outside.read_text() == "keep me"
    assert (sub / f".x.png.{dead}.abcdefgh.tmp").exists()
    outside.unlink()


def test_a_write_removes_only_its_own_targets_temporaries(tmp_path):
    dead = _dead_pid()
    mine, other = tmp_path / f".a.txt.{dead}.abcdefgh.tmp", tmp_path / f".b.txt.{dead}.abcdefgh.tmp"
    similar = tmp_path / f".a.txt.x.{dead}.abcdefgh.tmp"  # the temporary of target "a.txt.x"
    for p in (mine, other, similar):
        p.write_text("")
    atomic_write_text(tmp_path / "a.txt", "a")
    assert not mine.exists() and other.exists() and similar.exists()


def test_the_campaign_store_removes_stale_chunk_temporaries(tmp_path):
    dead = _dead_pid()
    chunk = tmp_path / f".chunk-000008.json.{dead}.abcdefgh.tmp"
    chunk.write_text("")
    store = ResultStore(tmp_path, {"campaign": 1})
    assert not chunk.exists()
    store.save({"records": [{"index": 3}], "seconds": [0.1], "chunk_seconds": 0.1})
    assert json.loads((tmp_path / "chunk-000003.json").read_text())["records"] == [{"index": 3}]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chunk-000003.json", "manifest.json"]


def test_reproduce_removes_the_temporaries_of_a_killed_reproduce(tmp_path):
    from underactuated_os.studies.paper import reproduce

    stale = _killed_writer(tmp_path / "fig6a.png")  # 0 bytes or a few: what the issue saw
    notes = tmp_path / "notes.txt"
    notes.write_text("mine")
    reproduce(tmp_path, keys=["fig9"], progress=lambda _line: None)
    assert not stale.exists()
    assert notes.read_text() == "mine"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
