"""Faults with real processes: SIGKILL, a full disk, bad inputs (issue 11).

Two SIGKILL runs here (mid-episode, and at an episode's end);
`benchmarks/bench_kill.py --runs 20` kills 20 at random moments.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from benchmarks.bench_kill import ENV, REPO, collect_cmd, kill_run


def _run(cmd: list[str], env: dict | None = None, timeout: float = 600):
    return subprocess.run(
        cmd, cwd=REPO, env=env or ENV, capture_output=True, text=True, timeout=timeout
    )


def _load(root: Path) -> LeRobotDataset:
    return LeRobotDataset("local/test", root=root, video_backend="pyav")


def _log(root: Path) -> list[dict]:
    return [json.loads(x) for x in (root / "oat_episodes.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def killed(tmp_path_factory) -> tuple[Path, object]:
    """A run SIGKILLed half-way through its second episode."""
    root = tmp_path_factory.mktemp("kill") / "ds"
    return root, kill_run(root, after_kept=1, fraction=0.5)


@pytest.mark.xdist_group("durability_killed")
def test_sigkill_keeps_every_reported_episode(killed, tmp_path):
    _, r = killed
    assert not r.exited_before_kill
    assert r.ok and r.reported_kept == 1, r
    # Just as the second episode ends: in save_episode / finalize, or reopening the dataset.
    late = kill_run(tmp_path / "late", after_kept=1, fraction=1.0)
    assert late.ok, late


@pytest.mark.xdist_group("durability_killed")
def test_resume_after_sigkill_repairs_then_appends_quietly(killed):
    root, r = killed
    before = _load(root).num_episodes
    logged = len(_log(root))
    res = _run(collect_cmd(root, 1, "--resume", "--quiet"))
    assert res.returncode == 0, res.stderr[-2000:]
    ds = _load(root)
    assert ds.num_episodes == before + 1
    assert ds.num_frames == sum(int(ds.meta.episodes[i]["length"]) for i in range(before + 1))
    log = _log(root)  # numbering continues over every attempt, a dropped one too
    assert [e["index"] for e in log] == list(range(len(log))) and len(log) > logged
    assert [e["kept"] for e in log[logged:]].count(True) == 1
    noisy = ("INFO", "Map", "W0000", "Warning")
    noise = [ln for ln in res.stderr.splitlines() if any(w in ln for w in noisy)]
    assert not noise, noise


@pytest.mark.xdist_group("durability_killed")
def test_repair_rebuilds_a_torn_info_json_and_episode_log(killed):
    root, r = killed
    ds = _load(root)
    n, frames = ds.num_episodes, ds.num_frames
    info = (root / "meta" / "info.json").read_text()
    (root / "meta" / "info.json").write_text(info[: len(info) // 2])  # killed while writing it
    with (root / "oat_episodes.jsonl").open("a") as f:
        f.write('{"index": 99, "se')
    res = _run([sys.executable, "-m", "collect", "repair", str(root)])
    assert res.returncode == 0, res.stderr
    assert f"{n} episodes, {frames} frames" in res.stdout
    ds = _load(root)
    assert (ds.num_episodes, ds.num_frames) == (n, frames)
    assert all(e["index"] != 99 for e in _log(root))


def test_disk_full_mid_episode_is_one_clear_error_and_earlier_episodes_load(tmp_path):
    """A 1.2 MB tmpfs (its own mount namespace) fills during episode 2 (~0.55 MB each)."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    root = mnt / "ds"
    check = (
        "from lerobot.datasets.lerobot_dataset import LeRobotDataset as D; import sys; "
        "d = D('local/t', root=sys.argv[1], video_backend='pyav'); "
        "print('LOADED', d.num_episodes, d.num_frames)"
    )
    collect = " ".join(collect_cmd(root, 5))
    script = (
        f"mount -t tmpfs -o size=1200k tmpfs {mnt} || exit 77; {collect}; echo RC=$?; "
        f'{sys.executable} -c "{check}" {root}'
    )
    res = _run(["unshare", "-rm", "sh", "-c", script])
    if res.returncode == 77:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr[-300:]}")
    out = res.stdout + res.stderr
    assert "RC=1" in out, out[-3000:]
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("collect: error: disk full")]
    assert len(errors) == 1, res.stderr[-3000:]
    kept = res.stderr.count(", kept")
    assert kept >= 1, res.stderr[-3000:]
    assert f"LOADED {kept} " in res.stdout, out[-3000:]


def test_a_full_disk_at_a_finalize_leaves_the_fully_written_episodes_loadable(tmp_path):
    """What the disk-full test met once: the disk filled while the last episode's
    `meta/episodes` parquet was written (torn to 8 KB, no footer). The repair `collect`
    runs before its disk-full exit gives back the dataset of the episodes before it."""
    from collect.cli import _repair_after_disk_full

    root = tmp_path / "ds"
    res = _run(collect_cmd(root, 2, "--quiet"))
    assert res.returncode == 0, res.stderr[-2000:]
    first = int(_load(root).meta.episodes[0]["length"])
    files = sorted((root / "meta" / "episodes").rglob("*.parquet"))
    assert len(files) == 2  # one per finalized episode
    torn = files[-1].read_bytes()[:8192]
    files[-1].write_bytes(torn)
    with pytest.raises(Exception):  # noqa: B017 - LeRobot's own loader refuses the torn file
        _load(root)
    said = _repair_after_disk_full(root)
    assert said.startswith(f"{root} holds 1 fully written episode and loads"), said
    ds = _load(root)
    assert (ds.num_episodes, ds.num_frames) == (1, first)


def test_bad_arguments_fail_in_one_line_before_anything_is_created(tmp_path):
    root = tmp_path / "ds"
    afile = tmp_path / "a_file"
    afile.write_text("x")
    bad_k = tmp_path / "k.json"
    bad_k.write_text(json.dumps(dict(fx=500, fy=500, cx=320, cy=240, width=640, height=480)))
    video = REPO / "tests" / "data" / "human_hand_video.mp4"
    cases = {
        "--fps must be a positive": ["--fps", "0"],
        "--episodes must be at least 1": ["--episodes", "-1"],
        "is a file": ["--root", str(afile)],
        "unknown --robot": ["--robot", "nope"],
        "too small for the AV1 video encoder": ["--cameras", "front", "--camera-size", "16x16"],
        "--encoder-threads must be >= 0": ["--encoder-threads", "-2"],
        "640x480 px images but": ["--source", f"video:{video}", "--intrinsics", str(bad_k)],
    }
    for expect, extra in cases.items():
        cmd = collect_cmd(root, 1) + extra
        res = _run(cmd, timeout=300)
        lines = [ln for ln in res.stderr.splitlines() if ln.startswith("collect: error")]
        assert res.returncode != 0 and len(lines) == 1 and expect in lines[0], (extra, res.stderr)
        assert not root.exists(), extra
        assert "Traceback" not in res.stderr


def test_images_without_intrinsics_headless_and_a_source_ending_mid_episode(tmp_path):
    """Real photos (20 frames of the hand video), no --intrinsics, no MUJOCO_GL, no display."""
    import av

    photos = tmp_path / "photos"
    photos.mkdir()
    with av.open(str(REPO / "tests" / "data" / "human_hand_video.mp4")) as c:
        for i, frame in enumerate(c.decode(video=0)):
            if i >= 20:
                break
            frame.to_image().save(photos / f"{i:03d}.png")
    env = {k: v for k, v in ENV.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    root = tmp_path / "ds"
    cmd = collect_cmd(root, 1)
    cmd[cmd.index("synthetic")] = f"images:{photos}"
    dropped = _run(cmd, env=env)
    assert dropped.returncode == 1, dropped.stderr[-3000:]
    assert "hand source ended" in dropped.stderr and "Traceback" not in dropped.stderr
    kept = _run([*cmd, "--keep-failed"], env=env)
    assert kept.returncode == 0, kept.stderr[-3000:]
    ds = _load(root)
    assert ds.num_episodes == 1 and ds.num_frames == 20


def _encodes(h: int, w: int) -> bool:
    """Whether LeRobot's AV1 encoder (PyAV libsvtav1) survives frames of h x w, in a child process:
    below its limits it dies of a signal, which would take the test process with it."""
    code = f"""
import av, numpy as np
c = av.open("/dev/null", "w", format="mp4")
s = c.add_stream("libsvtav1", rate=30)
s.width, s.height, s.pix_fmt = {w}, {h}, "yuv420p"
frame = av.VideoFrame.from_ndarray(np.zeros(({h}, {w}, 3), np.uint8), format="rgb24")
for i in range(3):
    for p in s.encode(frame):
        c.mux(p)
for p in s.encode():
    c.mux(p)
c.close()
"""
    return subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


def test_camera_size_bound_matches_the_encoder():
    """collect refuses exactly the sizes that kill the encoder: check the bound on both sides
    against libsvtav1 itself (a frame just under it crashes, frames on it encode)."""
    from collect.cli import MIN_CAMERA_HW

    h, w = MIN_CAMERA_HW
    assert all(_encodes(*hw) for hw in [(h, w), (h, 20 * w), (20 * h, w)])
    assert not _encodes(h - 8, 4 * w) and not _encodes(h // 2, w // 2)
