"""EpisodeRecorder on the real LeRobotDataset: schema, keep/drop, resume, refusal cases."""

from pathlib import Path

import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from collect.recorder import HUMAN_KEYS, DatasetSpec, EpisodeRecorder, check_root, human_signal
from oat_teleop.types import HandFrame, WristPose

SPEC = DatasetSpec(
    fps=30,
    robot_type="test_robot",
    task="stack the red cube on the green cube",
    state_names=("q0", "q1", "q2"),
    env_state_names=("x", "y"),
    action_names=tuple(f"a{i}" for i in range(10)),
    cameras={"front": (32, 48)},
)


def _obs(i: int) -> dict:
    return {
        "agent_pos": np.full(3, i, np.float32),
        "environment_state": np.zeros(2, np.float32),
        "pixels": {"front": np.full((32, 48, 3), (i * 10) % 255, np.uint8)},
    }


def _frame() -> tuple[HandFrame, WristPose]:
    rng = np.random.default_rng(0)
    l3 = rng.normal(0, 0.03, (21, 3))
    l3[0] = 0
    f = HandFrame(0.0, rng.uniform(0, 100, (21, 2)), l3, "right", 0.9, (640, 480))
    return f, WristPose(np.array([0.01, 0.02, 0.5]), np.eye(3))


def _record(rec: EpisodeRecorder, n: int, value: float) -> None:
    frame, wrist = _frame()
    for i in range(n):
        rec.add_frame(
            _obs(i), np.full(10, value), 0.0, i == n - 1, False, human_signal(frame, wrist)
        )


def test_kept_and_dropped_episodes_and_human_signal(tmp_path: Path):
    root = tmp_path / "ds"
    with EpisodeRecorder(root, "local/t", SPEC, settings={"interface": "oat"}) as rec:
        _record(rec, 12, 1.0)
        rec.save_episode()
        _record(rec, 7, 2.0)
        rec.discard_episode()
        _record(rec, 9, 3.0)
        rec.save_episode()
        _record(rec, 5, 4.0)  # unfinished when closed: dropped
    ds = LeRobotDataset("local/t", root=root, video_backend="pyav")
    assert ds.num_episodes == 2 and len(ds) == 21
    assert set(SPEC.features()) <= set(ds.meta.features)
    actions = np.stack([ds[i]["action"].numpy() for i in range(len(ds))])
    np.testing.assert_allclose(actions[:12], 1.0)
    np.testing.assert_allclose(actions[12:], 3.0)
    item = ds[3]
    assert item["observation.images.front"].shape == (3, 32, 48)
    frame, wrist = _frame()
    np.testing.assert_allclose(
        item["human.landmarks_2d"].numpy(), frame.landmarks_2d.ravel(), rtol=1e-6
    )
    np.testing.assert_allclose(item["human.wrist_pose"].numpy()[:3], [0.01, 0.02, 0.5])
    assert bool(item["human.valid"])
    assert (root / "oat_settings.json").is_file()


def test_human_signal_without_a_hand_is_zero_and_invalid():
    sig = human_signal(None, None)
    assert set(sig) == set(HUMAN_KEYS)
    assert not sig["human.valid"][0]
    assert all(np.all(v == 0) for k, v in sig.items() if k != "human.valid")


def test_resume_appends_and_existing_root_is_refused(tmp_path: Path):
    root = tmp_path / "ds"
    with EpisodeRecorder(root, "local/t", SPEC) as rec:
        _record(rec, 6, 1.0)
        rec.save_episode()
    with pytest.raises(FileExistsError, match="--resume"):
        EpisodeRecorder(root, "local/t", SPEC)
    with EpisodeRecorder(root, "local/t", SPEC, resume=True) as rec:
        _record(rec, 4, 2.0)
        rec.save_episode()
    ds = LeRobotDataset("local/t", root=root, video_backend="pyav")
    assert ds.num_episodes == 2 and len(ds) == 10


def test_codec_is_recorded_and_a_resumed_session_keeps_the_datasets_own(tmp_path: Path, caplog):
    """An h264 dataset resumed by a session set to AV1 (info.json holds one codec per camera):
    every episode's video stays h264, and every frame decodes to the grey level recorded."""
    import av

    from collect.recorder import VideoEncoding

    root = tmp_path / "ds"
    with EpisodeRecorder(root, "local/t", SPEC, video=VideoEncoding("h264")) as rec:
        _record(rec, 6, 1.0)
        rec.save_episode()
    with EpisodeRecorder(root, "local/t", SPEC, resume=True, video=VideoEncoding()) as rec:
        _record(rec, 5, 2.0)
        rec.save_episode()
    ds = LeRobotDataset("local/t", root=root, video_backend="pyav")
    assert ds.num_episodes == 2 and len(ds) == 11
    assert ds.meta.features["observation.images.front"]["info"]["video.codec"] == "h264"
    videos = sorted((root / "videos").rglob("*.mp4"))
    assert videos
    for path in videos:
        with av.open(str(path)) as c:
            assert c.streams.video[0].codec_context.name == "h264", path
    grey = [(i * 10) % 255 for i in range(6)] + [(i * 10) % 255 for i in range(5)]
    got = [255 * float(ds[k]["observation.images.front"].mean()) for k in range(len(ds))]
    np.testing.assert_allclose(got, grey, atol=3.0)
    assert "recorded with h264" in caplog.text


def test_resume_without_dataset_and_unwritable_root_fail_early(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="no LeRobot dataset"):
        check_root(tmp_path / "nothing", resume=True)
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    with pytest.raises(PermissionError, match="cannot write"):
        check_root(a_file / "ds", resume=False)
    with pytest.raises(PermissionError, match="cannot write"):
        check_root(Path("/proc/oat_dataset"), resume=False)  # unwritable even for root


def test_nothing_saved_leaves_no_empty_dataset(tmp_path: Path):
    root = tmp_path / "ds"
    with EpisodeRecorder(root, "local/t", SPEC) as rec:
        _record(rec, 3, 1.0)
    assert not root.exists()


def test_two_arm_spec_stores_each_arms_hand_under_its_name(tmp_path: Path):
    """Several arms: `human.<arm>.*` per arm (and its clutch), no one-hand keys; each arm's
    HandSignal lands under that arm's keys, a missing hand as zeros with valid=False."""
    from collect.interfaces import HandSignal, Step
    from collect.recorder import human_keys, step_human_signal

    spec = SPEC.__class__(**{**SPEC.__dict__, "arms": ("arm0", "arm1")})
    feats = spec.features()
    assert not set(HUMAN_KEYS) & set(feats)
    assert set(human_keys(("arm0", "arm1"))) <= set(feats)
    assert feats["human.arm1.landmarks_3d"]["shape"] == (63,)
    assert feats["human.arm0.engaged"] == {"dtype": "bool", "shape": (1,), "names": None}
    frame, wrist = _frame()
    step = Step(np.zeros(10), hands=(HandSignal(None, None, False), HandSignal(frame, wrist, True)))
    sig = step_human_signal(step, ("arm0", "arm1"))
    assert set(sig) == set(human_keys(("arm0", "arm1")))
    assert not sig["human.arm0.valid"][0] and not sig["human.arm0.engaged"][0]
    assert not np.any(sig["human.arm0.landmarks_2d"])
    np.testing.assert_allclose(sig["human.arm1.landmarks_2d"], frame.landmarks_2d.ravel(), 1e-6)
    np.testing.assert_allclose(sig["human.arm1.wrist_pose"][:3], [0.01, 0.02, 0.5])
    assert sig["human.arm1.valid"][0] and sig["human.arm1.engaged"][0]
    with pytest.raises(ValueError, match="2 hands' signals for the arms"):
        step_human_signal(step, ("arm0",))
    root = tmp_path / "two"
    with EpisodeRecorder(root, "local/two", spec) as rec:
        for i in range(4):
            rec.add_frame(_obs(i), np.full(10, 1.0), 0.0, i == 3, False, sig)
        rec.save_episode()
    ds = LeRobotDataset("local/two", root=root, video_backend="pyav")
    item = ds[2]
    np.testing.assert_allclose(item["human.arm1.wrist_pose"].numpy()[:3], [0.01, 0.02, 0.5])
    assert not bool(item["human.arm0.valid"]) and bool(item["human.arm1.engaged"])


def test_reopening_after_each_episode_leaves_no_datasets_cache(tmp_path: Path, monkeypatch):
    """Each reopen loads the episode metadata through Hugging Face `datasets`, which would
    write a new Arrow copy into its cache every time (a session's cache growing with the
    square of its episodes). The recorder's loads leave the cache as they found it, and the
    dataset still holds every episode."""
    import datasets

    cache = tmp_path / "hf_cache"
    cache.mkdir()
    monkeypatch.setattr(datasets.config, "HF_DATASETS_CACHE", cache)
    root = tmp_path / "ds"
    with EpisodeRecorder(root, "local/t", SPEC) as rec:
        for k in range(3):  # three kept episodes: two reopens in this session
            _record(rec, 4, float(k))
            rec.save_episode()
    with EpisodeRecorder(root, "local/t", SPEC, resume=True) as rec:
        _record(rec, 4, 3.0)
        rec.save_episode()
    assert not any(cache.rglob("*")), sorted(cache.rglob("*"))[:5]
    assert datasets.config.HF_DATASETS_CACHE is cache  # restored
    # the control: a plain LeRobot load does write into this cache (the test can fail)
    LeRobotDataset.resume("local/t", root=root, video_backend="pyav").finalize()
    assert any(cache.rglob("*.arrow"))
    ds = LeRobotDataset("local/t", root=root, video_backend="pyav")
    assert ds.num_episodes == 4 and len(ds) == 16
    firsts = [float(ds[i]["action"][0]) for i in range(0, 16, 4)]
    assert firsts == [0.0, 1.0, 2.0, 3.0]
