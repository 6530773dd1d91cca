"""`collect --workers 2` on a local Ray instance and on a running Ray cluster (`--ray-address`),
and `collect merge`, with real collect processes.

The reference for every parallel run is one ordinary `collect` process with the same seeds:
the merged dataset must hold the same episodes in seed order, equal byte for byte in every
tabular column. Tiny episodes (--max-steps, one 32x32 camera, --keep-failed) keep it short.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("ray", reason="the `distributed` extra (uv sync --extra distributed)")

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONUNBUFFERED": "1"}
TINY = ["--task", "stack", "--source", "synthetic", "--cameras", "front", "--camera-size", "32x32"]
TINY += ["--max-steps", "45", "--keep-failed", "--episodes", "6"]


def _cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "collect", "--view", "none", "--quiet", *args]


def _merge(*args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "collect", "merge", *args]
    return subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=600)


def _collect(*args: str, timeout: float = 900, env: dict | None = None):
    return subprocess.run(_cmd(*args), cwd=REPO, env=env or ENV, capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip


def _table(root: Path) -> pd.DataFrame:
    files = sorted((root / "data").rglob("*.parquet"))
    return pd.concat([pd.read_parquet(f) for f in files]).reset_index(drop=True)


def _assert_same_tabular_data(a: Path, b: Path) -> None:
    ta, tb = _table(a), _table(b)
    assert list(ta.columns) == list(tb.columns) and len(ta) == len(tb)
    for col in ta.columns:
        x, y = np.stack(ta[col].to_numpy()), np.stack(tb[col].to_numpy())
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), f"column {col} differs"


def _log(root: Path) -> list[dict]:
    path = root / "oat_episodes.jsonl"
    return [json.loads(s) for s in path.read_text().splitlines() if s.strip()]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """Seeds 0-5 recorded by one ordinary collect process (no Ray)."""
    root = tmp_path_factory.mktemp("ray") / "one_process"
    r = _collect(*TINY, "--root", str(root), "--operator", "alice")
    assert r.returncode == 0, r.stderr[-3000:]
    return root


@pytest.mark.xdist_group("distributed_reference")
def test_two_workers_give_the_episodes_of_one_process_even_when_one_is_killed(
    reference: Path, tmp_path: Path
):
    """`--workers 2` on a local Ray instance, one worker SIGKILLed mid-chunk: its finished
    episode is kept, its unfinished seeds are redone, and the merged dataset equals the one
    process's. (The same run without a kill is `test_ray_address_runs_on_a_running_cluster`'s,
    on a cluster.)"""
    root = tmp_path / "killed"
    shards = root.with_name(root.name + ".shards")
    cmd = _cmd(*TINY, "--root", str(root), "--workers", "2")
    pipe = subprocess.PIPE
    proc = subprocess.Popen(cmd, cwd=REPO, env=ENV, stdout=pipe, stderr=pipe, text=True)
    killed = None
    deadline = time.monotonic() + 600
    while killed is None and proc.poll() is None and time.monotonic() < deadline:
        # A chunk (2 seeds) with its first episode logged and the second one running.
        for log in shards.glob("seeds-*/oat_episodes.jsonl"):
            pid_file = Path(str(log.parent) + ".pid")
            if len(log.read_text().splitlines()) == 1 and pid_file.is_file():
                killed = int(pid_file.read_text())
                os.kill(killed, signal.SIGKILL)
                break
        time.sleep(0.05)
    _, err = proc.communicate(timeout=900)
    assert killed is not None, err[-3000:]
    assert proc.returncode == 0, err[-3000:]
    m = re.search(r"a worker died in chunk (\S+); its (\d+) finished episode", err)
    assert m and int(m.group(2)) == 1, err[-3000:]
    assert "with 2 workers" in err
    _assert_same_tabular_data(reference, root)
    assert [e["seed"] for e in _log(root)] == list(range(6))
    assert not shards.exists()  # merged, then removed
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/two_workers", root=root, video_backend="pyav")
    assert ds.meta.total_episodes == 6 and ds.num_frames == len(_table(reference))
    assert ds[len(ds) - 1]["observation.images.front"].shape == (3, 32, 32)


@pytest.mark.xdist_group("distributed_reference")
def test_merge_keeps_provenance_and_refuses_mismatched_datasets(reference: Path, tmp_path: Path):
    bob = tmp_path / "desk_bob"
    r = _collect(*TINY, "--root", str(bob), "--operator", "bob", "--seed", "10")
    assert r.returncode == 0, r.stderr[-3000:]
    out = tmp_path / "merged"
    r = _merge(str(out), str(reference), str(bob))
    assert r.returncode == 0, r.stderr[-3000:]
    merged, a, b = _table(out), _table(reference), _table(bob)
    assert len(merged) == len(a) + len(b)
    for col in ("action", "observation.state"):
        want = np.concatenate([np.stack(a[col].to_numpy()), np.stack(b[col].to_numpy())])
        np.testing.assert_array_equal(np.stack(merged[col].to_numpy()), want)
    log = _log(out)
    assert [e["operator"] for e in log] == ["alice"] * 6 + ["bob"] * 6
    assert [e["seed"] for e in log] == [*range(6), *range(10, 16)]
    assert {e["station"] for e in log} == {"one_process", "desk_bob"}
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    meta = LeRobotDatasetMetadata("local/merged", root=out)
    assert list(meta.episodes["oat/operator"]) == ["alice"] * 6 + ["bob"] * 6
    assert list(meta.episodes["oat/source_episode_index"]) == [*range(6), *range(6)]

    # Another camera size, and another task: one line naming the difference, nothing written.
    other = tmp_path / "small_camera"
    r = _collect(*TINY[:-2], "--episodes", "1", "--camera-size", "32x48", "--root", str(other))
    assert r.returncode == 0, r.stderr[-3000:]
    r = _merge(str(tmp_path / "bad"), str(reference), str(other))
    assert r.returncode == 2
    assert "observation.images.front" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "bad").exists()
    info = json.loads((bob / "oat_settings.json").read_text())
    info["sessions"][-1]["task"] = "pick-place"
    (bob / "oat_settings.json").write_text(json.dumps(info))
    r = _merge(str(tmp_path / "bad"), str(reference), str(bob))
    assert r.returncode == 2 and "task 'pick-place'" in r.stderr, r.stderr


def test_a_full_disk_in_a_workers_run_leaves_shards_that_merge_and_load(tmp_path: Path):
    """`--workers 2` into a 600 KB tmpfs (its own mount namespace) that fills mid-run: one
    line naming the full disk and the episodes kept, and `collect merge`, as that line says,
    gives a dataset (written outside the tmpfs) of exactly that many episodes, which loads."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    root, out = mnt / "ds", tmp_path / "merged"
    shards = root.with_name("ds.shards")
    collect = " ".join(_cmd(*TINY[:-1], "12", "--root", str(root), "--workers", "2"))
    merge = f"{sys.executable} -m collect merge {out} {shards}/seeds-*"
    script = (
        f"mount -t tmpfs -o size=600k tmpfs {mnt} || exit 77; {collect}; echo RC=$?; "
        f"ls -d {shards}/seeds-* >/dev/null 2>&1 && {merge}; echo MERGE_RC=$?"
    )
    res = subprocess.run(["unshare", "-rm", "sh", "-c", script], cwd=REPO, env=ENV,
                         capture_output=True, text=True, timeout=900)  # fmt: skip
    if res.returncode == 77:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr[-300:]}")
    out_text = res.stdout + res.stderr
    assert "RC=1" in res.stdout, out_text[-3000:]
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("collect: error:")]
    assert len(errors) == 1, out_text[-3000:]
    m = re.search(
        r"stopped \(disk full\); \S+ holds (\d+) fully written episodes?: free", errors[0]
    )
    assert m, errors[0]
    kept = int(m.group(1))
    assert kept >= 1, errors[0]  # 12 tiny episodes do not fit in 600 KB, two of them do
    assert "MERGE_RC=0" in res.stdout, out_text[-3000:]
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/merged", root=out, video_backend="pyav")
    assert ds.meta.total_episodes == kept == len([e for e in _log(out) if e["kept"]])
    assert ds[len(ds) - 1]["observation.images.front"].shape == (3, 32, 32)


def test_a_person_operated_interface_refuses_workers():
    r = _collect("--task", "stack", "--interface", "keyboard", "--workers", "2")
    assert r.returncode == 2
    assert "operated by a person" in r.stderr and "collect merge" in r.stderr
    r = _collect("--task", "stack", "--source", "webcam:0", "--workers", "2")
    assert r.returncode == 2 and "operated by a person" in r.stderr


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


RAY_START_TRIES = 3
"""`ray start` gives the raylet a fixed 30 s to register; a heavily loaded machine can miss it."""


def _stop_tree(proc: subprocess.Popen, seen: set) -> None:
    """SIGTERM to `ray start --block` (it stops what it started), then SIGKILL by pid to every
    process of its tree still alive (psutil checks each pid is still that process)."""
    import psutil

    tree = set(seen)
    with contextlib.suppress(psutil.NoSuchProcess):
        tree |= set(psutil.Process(proc.pid).children(recursive=True))
    proc.terminate()
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    for child in tree:
        with contextlib.suppress(psutil.NoSuchProcess):
            child.kill()
    psutil.wait_procs(list(tree), timeout=30)


@pytest.fixture(scope="module")
def ray_cluster():
    """A Ray cluster in its own process: `ray start --head --block` (2 CPUs, token
    authentication, all its state in a fresh temp dir), as a user starts one on a head node.

    Yields (address, env of a client holding the cluster's token, the cluster's temp dir).
    Stopped at the end by that process's id (`_stop_tree`); not by `ray stop`, which kills
    every Ray process on the machine, other people's included."""
    import psutil

    env = {**ENV, "RAY_AUTH_TOKEN": secrets.token_hex(32)}
    logs = []
    for _ in range(RAY_START_TRIES):
        tmp = Path(tempfile.mkdtemp(prefix="oat_ray_"))  # short: Ray's socket paths live here
        port = _free_port()
        cmd = [str(Path(sys.executable).with_name("ray")), "start", "--head", "--block"]
        cmd += [f"--port={port}", "--num-cpus=2", f"--temp-dir={tmp}", "--disable-usage-stats"]
        cmd += ["--include-dashboard=false", f"--dashboard-agent-listen-port={_free_port()}"]
        cmd += ["--object-store-memory=100000000"]
        log_path = tmp / "ray_start.log"
        with log_path.open("w") as log:
            proc = subprocess.Popen(cmd, cwd=tmp, env=env, stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)  # fmt: skip
        seen: set = set()
        deadline = time.monotonic() + 300
        text = ""
        while "Ray runtime started" not in text:
            failed = "timed out during startup" in text or "Traceback" in text
            if failed or proc.poll() is not None or time.monotonic() > deadline:
                break
            with contextlib.suppress(psutil.NoSuchProcess):
                seen |= set(psutil.Process(proc.pid).children(recursive=True))
            time.sleep(0.5)
            text = log_path.read_text()
        else:
            break
        logs.append(text[-1500:])
        _stop_tree(proc, seen)
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        pytest.fail(f"ray start did not come up in {RAY_START_TRIES} tries:\n" + "\n".join(logs))
    try:
        m = re.search(r"--address='([^']+)'", text)
        yield (m[1] if m else f"127.0.0.1:{port}"), env, tmp
    finally:
        _stop_tree(proc, seen)
        shutil.rmtree(tmp, ignore_errors=True)


@pytest.mark.xdist_group("distributed_reference")
def test_ray_address_runs_on_a_running_cluster(reference: Path, ray_cluster, tmp_path: Path):
    address, env, cluster_dir = ray_cluster
    root = tmp_path / "on_cluster"
    r = _collect(*TINY, "--root", str(root), "--workers", "2", "--ray-address", address, env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "with 2 workers" in r.stderr
    _assert_same_tabular_data(reference, root)
    assert [e["seed"] for e in _log(root)] == list(range(6))
    assert not root.with_name(root.name + ".shards").exists()
    # The chunks ran in the cluster's own worker processes (their logs are in its temp dir),
    # not in a local Ray instance the driver started.
    logs = [p.read_text(errors="replace") for p in cluster_dir.glob("session_*/logs/worker-*")]
    assert sum("collect_chunk" in t for t in logs) >= 2, [p.name for p in cluster_dir.rglob("*")]


def test_ray_address_that_is_wrong_is_one_line_and_writes_nothing(ray_cluster, tmp_path: Path):
    address, env, _ = ray_cluster
    root = tmp_path / "nothing"
    dead = f"127.0.0.1:{_free_port()}"  # nothing listens there
    for bad, expect in ((dead, "nothing answers"), ("127.0.0.1:port", "not an address")):
        r = _collect(*TINY, "--root", str(root), "--workers", "2", "--ray-address", bad,
                     timeout=120)  # fmt: skip
        assert r.returncode == 2, r.stderr[-3000:]
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and expect in lines[0] and bad in lines[0], r.stderr[-3000:]
    # The right cluster with the wrong token: Ray refuses it; still one line.
    wrong = {**env, "RAY_AUTH_TOKEN": secrets.token_hex(32)}
    r = _collect(*TINY, "--root", str(root), "--workers", "2", "--ray-address", address,
                 env=wrong, timeout=300)  # fmt: skip
    assert r.returncode == 2, r.stderr[-3000:]
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "refused this client's token" in lines[0], r.stderr[-3000:]
    assert not root.exists() and not root.with_name(root.name + ".shards").exists()
