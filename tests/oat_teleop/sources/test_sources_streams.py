"""open_source specs, recording/replay, and the bad-input cases of every stream."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import cv2
import numpy as np
import pytest

from oat_teleop.sources import (
    SOURCE_KINDS,
    SPEC_FORMS,
    ImageFolderSource,
    IteratorSource,
    Recorder,
    ReplaySource,
    VideoSource,
    WebcamSource,
    open_source,
    read_header,
    record,
    source_kind,
)
from oat_teleop.types import CameraIntrinsics, HandFrame

SIZE = (640, 360)


@pytest.fixture(scope="module")
def small(keyframes) -> dict[str, np.ndarray]:
    """Two 640x360 RGB images: a hand, and the same size with no hand (black)."""
    hand = cv2.resize(keyframes[200], SIZE, interpolation=cv2.INTER_AREA)
    return {"hand": hand, "blank": np.zeros_like(hand)}


@pytest.fixture(scope="module")
def short_video(tmp_path_factory, small) -> Path:
    """An 8-frame 640x360 video: hand x4, no hand x2, hand x2."""
    path = tmp_path_factory.mktemp("video") / "short.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, SIZE)
    assert writer.isOpened()
    for name in ["hand"] * 4 + ["blank"] * 2 + ["hand"] * 2:
        writer.write(small[name][:, :, ::-1].copy())
    writer.release()
    return path


def _same(a: HandFrame | None, b: HandFrame | None) -> bool:
    if a is None or b is None:
        return a is b
    return (
        a.t == b.t
        and a.handedness == b.handedness
        and a.score == b.score
        and a.image_size == b.image_size
        and np.array_equal(a.landmarks_2d, b.landmarks_2d)
        and np.array_equal(a.landmarks_3d, b.landmarks_3d)
    )


# ------------------------------------------------------------------------- video


def test_video_source_yields_none_without_a_hand(short_video) -> None:
    with open_source(f"video:{short_video}") as src:
        assert isinstance(src, VideoSource) and src.fps == 30.0
        items, images = [], []
        for f in src:
            items.append(f)
            images.append(src.last_image.shape)
        assert src.image_size == SIZE
        assert src.intrinsics == CameraIntrinsics.default_guess(*SIZE)
    assert [f is not None for f in items] == [True] * 4 + [False] * 2 + [True] * 2
    assert [f.t for f in items if f] == pytest.approx([0, 1 / 30, 2 / 30, 3 / 30, 6 / 30, 7 / 30])
    assert all(f.handedness == "right" for f in items if f)
    assert images == [(360, 640, 3)] * 8
    assert next(src, "end") == "end"  # closed and exhausted


def test_mirrored_video_is_undone_in_landmarks_and_live_image(tmp_path, small) -> None:
    path = tmp_path / "selfie.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, SIZE)
    for _ in range(3):
        writer.write(np.ascontiguousarray(small["hand"][:, ::-1, ::-1]))  # mirrored, BGR
    writer.release()
    raw = cv2.VideoCapture(str(path))
    ok, first = raw.read()
    raw.release()
    assert ok
    with open_source(f"video:{path}", mirrored=True) as src:
        f = next(src)
        # the live image is shown in the geometry of the landmarks: un-mirrored, RGB
        np.testing.assert_array_equal(src.last_image, first[:, ::-1, ::-1])
    assert f is not None and f.handedness == "right"
    with open_source(f"video:{path}") as src:  # not told: a (mirrored) right hand is "left"
        assert next(src) is None


def test_video_stride_and_max_frames(short_video) -> None:
    with open_source(f"video:{short_video}", stride=3, max_frames=2) as src:
        items = list(src)
    assert len(items) == 2 and [f.t for f in items] == pytest.approx([0.0, 0.1])


def test_missing_or_corrupt_video_is_a_clear_error(tmp_path) -> None:
    with pytest.raises(ValueError, match="does not exist"):
        open_source(f"video:{tmp_path / 'nope.mp4'}")
    bad = tmp_path / "corrupt.mp4"
    bad.write_bytes(b"\x00\x00\x00\x18ftypmp42" + bytes(range(256)) * 40)
    with pytest.raises(ValueError, match=r"cannot open video|no decodable frame"):
        open_source(f"video:{bad}")
    empty = tmp_path / "empty.avi"
    empty.write_bytes(b"")
    with pytest.raises(ValueError, match=r"cannot open video|no decodable frame"):
        open_source(f"video:{empty}")


# ------------------------------------------------------------------------- webcam


def test_a_camera_that_does_not_open_is_a_clear_error() -> None:
    with pytest.raises(RuntimeError, match=r"camera 97 did not open.*webcam:1"):
        open_source("webcam:97")
    with pytest.raises(ValueError, match="integer"):
        open_source("webcam:front")


def test_camera_lost_mid_stream_ends_cleanly_and_keeps_the_recording(short_video, tmp_path):
    # a real OpenCV capture whose reads stop succeeding after 8 frames: the path a camera
    # that is unplugged takes (cap.read() -> False)
    cap = cv2.VideoCapture(str(short_video))
    src = WebcamSource(capture=cap, width=None, height=None, fps=None)
    out = tmp_path / "lost.jsonl"
    seen = list(record(src, out, source="webcam:0"))
    assert len(seen) == 8 and src.lost
    times = [f.t for f in seen if f is not None]  # time.monotonic() [s]
    assert len(times) == 6 and np.all(np.diff(times) > 0)
    replayed = list(ReplaySource(out))
    assert len(replayed) == 8 and all(_same(a, b) for a, b in zip(seen, replayed, strict=True))


# ------------------------------------------------------------------------- images


def test_image_folder_one_item_per_file_in_name_order(tmp_path, small) -> None:
    names = ["b_blank.png", "a_hand.jpg", "c_hand.png"]
    for name in names:
        img = small["blank" if "blank" in name else "hand"]
        cv2.imwrite(str(tmp_path / name), img[:, :, ::-1])
    cv2.imwrite(str(tmp_path / "d_gray.png"), cv2.cvtColor(small["hand"], cv2.COLOR_RGB2GRAY))
    (tmp_path / "notes.txt").write_text("not an image")
    with open_source(f"images:{tmp_path}", mode="video") as src:  # IMAGE mode regardless
        assert isinstance(src, ImageFolderSource)
        assert src._detector.config.mode == "image"
        items, paths = [], []
        for f in src:
            items.append(f)
            paths.append(src.last_path.name)
    assert paths == ["a_hand.jpg", "b_blank.png", "c_hand.png", "d_gray.png"]
    assert [f is not None for f in items] == [True, False, True, True]
    assert {f.handedness for f in items if f} == {"right"}


def test_image_folder_bad_input(tmp_path) -> None:
    with pytest.raises(ValueError, match="does not exist"):
        open_source(f"images:{tmp_path / 'nope'}")
    with pytest.raises(ValueError, match="no image files"):
        open_source(f"images:{tmp_path}")
    (tmp_path / "broken.png").write_bytes(b"\x89PNG not really")
    with open_source(f"images:{tmp_path}") as src, pytest.raises(ValueError, match="broken.png"):
        next(src)


# ------------------------------------------------------------------------- replay


def test_replay_of_the_real_video_is_identical_twice(video_run) -> None:
    header = read_header(video_run.recording)
    assert header["format"] == "oat_teleop.hand_stream" and header["version"] == 1
    assert header["image_size"] == [1280, 720]
    runs = []
    for _ in range(2):
        with open_source(f"replay:{video_run.recording}") as src:
            runs.append(list(src))
            assert src.image_size == (1280, 720) and src.last_image is None
    assert len(runs[0]) == len(runs[1]) == len(video_run.frames)
    assert all(_same(a, b) for a, b in zip(runs[0], runs[1], strict=True))
    # and so is everything computed from them (the wrist stage)
    from oat_teleop import wrist

    poses = []
    for frames in runs:
        est = wrist.WristEstimator(CameraIntrinsics.default_guess(1280, 720))
        poses.append(np.stack([est.estimate(f).position for f in frames if f is not None]))
    assert np.array_equal(poses[0], poses[1])


def test_replay_through_the_pipeline_twice_gives_identical_commands(video_run) -> None:
    import oat_envs
    from oat_teleop import pipeline

    robot = oat_envs.ROBOTS[oat_envs.DEFAULT_ROBOT]
    k = CameraIntrinsics.default_guess(1280, 720)
    runs = []
    for _ in range(2):
        pipe = pipeline.build_pipeline(k, robot.hand_model(), robot.name, robot.hand_ctrl_from_q)
        pipe.engage()
        ee = (np.array([0.45, 0.0, 0.25]), np.diag([1.0, -1.0, -1.0]))
        cmds, frames = [], []
        with open_source(f"replay:{video_run.recording}") as src:
            for frame in itertools.islice(src, 150):
                frames.append(frame)
                cmd = pipe.step(frame, ee)
                ee = (cmd.wrist_position, cmd.wrist_rotation)  # a robot that tracks perfectly
                cmds.append(
                    np.concatenate(
                        [cmd.wrist_position, cmd.wrist_rotation.ravel(), cmd.hand, [cmd.engaged]]
                    )
                )
        runs.append(np.stack(cmds))
    a, b = runs
    assert np.array_equal(a, b)
    # and the commands follow the hand's known motion: the gripper target against the
    # thumb-index distance of the detected landmarks (the pipeline's input, not its output).
    # The 2F-85 config documents "a pinch closer than 2 cm closes the jaws, ~10.5 cm opens
    # the 85 mm gripper fully" (ctrl 255 closed, 0 open); this clip spans 1.7-10.4 cm.
    assert a[:, -1].mean() > 0.9
    assert np.ptp(a[:, :3], axis=0).max() > 0.01
    seen = [i for i, f in enumerate(frames) if f is not None]
    pinch = np.array([np.linalg.norm(np.subtract(*frames[i].landmarks_3d[[4, 8]])) for i in seen])
    grip = a[seen, 12]
    assert np.corrcoef(grip, pinch)[0, 1] < -0.9  # closing the hand closes the gripper
    closed, wide = grip[pinch < 0.02], grip[pinch > 0.10]
    assert closed.size and wide.size, (pinch.min(), pinch.max())
    assert closed.min() > 0.95 * 255  # shut
    assert wide.max() < 0.2 * 255  # a gap >= ~8 cm of 8.5


def test_recorder_round_trip_with_none_items_and_header(tmp_path, small) -> None:
    k = CameraIntrinsics(900.0, 905.0, 320.5, 180.5, 640, 360)
    rng = np.random.default_rng(1)
    l3 = rng.normal(size=(21, 3)) * 0.05
    frames = [
        HandFrame(0.1 * i, rng.uniform(0, 360, (21, 2)), l3 - l3[0], "left", 0.5, SIZE)
        if i % 3
        else None
        for i in range(10)
    ]
    path = tmp_path / "s.jsonl"
    with Recorder(path, source="test", intrinsics=k, image_size=SIZE, meta={"x": 1}) as rec:
        for i, f in enumerate(frames):
            rec.write(f, t=0.1 * i if f is None else None)
    src = ReplaySource(path)
    assert src.intrinsics == k and src.header["meta"] == {"x": 1}
    back = list(src)
    assert all(_same(a, b) for a, b in zip(frames, back, strict=True))
    lines = path.read_text().splitlines()
    assert len(lines) == 11 and json.loads(lines[1]) == {"i": 0, "t": 0.0, "hand": None}
    with pytest.raises(ValueError, match="needs its time"):
        Recorder(tmp_path / "x.jsonl").write(None)


def test_a_crash_keeps_what_was_recorded(tmp_path, video_run) -> None:
    out = tmp_path / "crash.jsonl"
    code = textwrap.dedent(
        f"""
        import os
        from oat_teleop.sources import open_source, record
        src = open_source("replay:{video_run.recording}")
        for i, _ in enumerate(record(src, "{out}")):
            if i == 19:
                os._exit(3)  # a hard crash: no close(), no finally, no atexit
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=120)
    assert proc.returncode == 3, proc.stderr.decode()[-2000:]
    back = list(ReplaySource(out))
    assert len(back) == 20
    assert all(_same(a, b) for a, b in zip(back, video_run.frames[:20], strict=True))


def test_replay_tolerates_a_truncated_last_line_only(tmp_path, video_run) -> None:
    lines = video_run.recording.read_text().splitlines(keepends=True)[:6]
    cut = tmp_path / "cut.jsonl"
    cut.write_text("".join(lines[:5]) + lines[5][:40])  # a crash in the middle of a write
    assert len(list(ReplaySource(cut))) == 4
    bad = tmp_path / "bad.jsonl"
    bad.write_text("".join(lines[:3]) + '{"i": 2, "t": "soon"}\n' + "".join(lines[3:]))
    with pytest.raises(ValueError, match="line 4 is malformed"):
        list(ReplaySource(bad))
    other = tmp_path / "other.jsonl"
    other.write_text('{"format": "something else"}\n')
    with pytest.raises(ValueError, match="not a recorded hand stream"):
        open_source(f"replay:{other}")
    future = tmp_path / "v9.jsonl"
    future.write_text('{"format": "oat_teleop.hand_stream", "version": 9}\n')
    with pytest.raises(ValueError, match="version 9"):
        ReplaySource(future)
    with pytest.raises(ValueError, match="does not exist"):
        open_source(f"replay:{tmp_path / 'nope.jsonl'}")


# ------------------------------------------------------------------------- factory


def test_synthetic_needs_an_operator_and_wraps_it(video_run) -> None:
    with pytest.raises(ValueError, match="operator="):
        open_source("synthetic:stack")

    class Operator:  # what the synthetic operator provides (DESIGN.md)
        intrinsics = CameraIntrinsics.default_guess(1280, 720)
        image_size = (1280, 720)

        def __init__(self) -> None:
            self.closed = False

        def __iter__(self):
            yield from video_run.frames[:5]
            yield None

        def close(self) -> None:
            self.closed = True

    op = Operator()
    with open_source("synthetic:stack", operator=op) as src:
        assert isinstance(src, IteratorSource) and src.intrinsics == op.intrinsics
        assert src.operator is op
        items = list(src)
    assert op.closed and len(items) == 6 and items[-1] is None
    assert all(_same(a, b) for a, b in zip(items[:5], video_run.frames[:5], strict=True))
    with pytest.raises(ValueError, match="expected HandFrame"):
        list(IteratorSource([np.zeros(3)], name="synthetic:x"))


@pytest.mark.parametrize("spec", ["", "camera:0", "video:", "images", "replay:", "synthetic:"])
def test_unknown_spec_lists_the_valid_forms(spec) -> None:
    with pytest.raises(ValueError, match="webcam"):
        open_source(spec)
    assert "replay:PATH" in SPEC_FORMS


def test_source_kinds_declare_who_operates_and_the_closed_loop() -> None:
    """The properties the collect loop relies on are declared per kind, not guessed from the
    spec: only a live camera has a person at it, only the synthetic operator must be fed the
    robot's intent each step, only a replay carries its recorded intrinsics."""
    assert {k for k, v in SOURCE_KINDS.items() if v.operated_by_person} == {"webcam"}
    assert {k for k, v in SOURCE_KINDS.items() if v.closed_loop} == {"synthetic"}
    assert {k for k, v in SOURCE_KINDS.items() if v.own_intrinsics} == {"replay"}
    assert source_kind("webcam") is source_kind("webcam:2") is SOURCE_KINDS["webcam"]
    assert source_kind("replay:x.jsonl").name == "replay"
    assert tuple(k.form for k in SOURCE_KINDS.values()) == SPEC_FORMS


def test_unknown_options_are_rejected(short_video) -> None:
    with pytest.raises(ValueError, match="unknown option.*hands"):
        open_source(f"video:{short_video}", hands="right")
    with pytest.raises(ValueError, match="must be one of"):
        open_source(f"video:{short_video}", hand="both")
