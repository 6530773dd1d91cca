"""PrefetchSource: the detector in its own thread delivers what the source delivers."""

import time

import numpy as np
import pytest

from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.sources import IteratorSource, PrefetchSource, VideoSource
from oat_teleop.types import CameraIntrinsics

CAM = CameraIntrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)
FACING = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _frame(i: int):
    kp = HandModel().keypoints(grasp_pose(0.5), FACING, np.array([0.0, 0.05, 0.5]))
    return hand_frame_from_keypoints(kp, CAM, "right", t=float(i))


def test_prefetch_gives_the_same_detections_as_the_source(human_hand_video):
    """MediaPipe in VIDEO mode is deterministic: 40 frames of the real video through the
    thread are the same frames, in order, with the images they came from."""
    with VideoSource(human_hand_video, max_frames=40) as src:
        plain = [(f, src.last_image.copy()) for f in src]
    with PrefetchSource(VideoSource(human_hand_video, max_frames=40)) as src:
        threaded = [(f, src.last_image.copy()) for f in src]
    assert len(threaded) == len(plain) == 40
    for (a, ia), (b, ib) in zip(plain, threaded, strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a.landmarks_2d, b.landmarks_2d)
            assert a.t == b.t
        np.testing.assert_array_equal(ia, ib)


def test_detection_overlaps_the_consumer():
    """Each item is produced (a 20 ms "detection") while the consumer still works on the one
    before: the producer's start of item k+1 precedes the consumer's end of item k (checked on
    timestamps, not on a wall-time budget, which a loaded machine would break)."""
    started: list[float] = []

    def slow():
        for i in range(30):
            started.append(time.perf_counter())
            time.sleep(0.02)
            yield None if i % 7 == 0 else _frame(i)

    ended: list[float] = []
    got = []
    with PrefetchSource(IteratorSource(slow())) as src:
        for item in src:
            time.sleep(0.02)
            got.append(item)
            ended.append(time.perf_counter())
    assert [None if f is None else f.t for f in got] == [
        None if i % 7 == 0 else float(i) for i in range(30)
    ]
    overlapped = np.mean([started[k + 1] < ended[k] for k in range(29)])
    assert overlapped > 0.8, f"only {overlapped:.0%} of the items overlapped"


def test_an_error_in_the_source_reaches_the_consumer():
    def broken():
        yield _frame(1)
        raise RuntimeError("camera lost")

    src = PrefetchSource(IteratorSource(broken()))
    assert next(src).t == 1.0
    with pytest.raises(RuntimeError, match="camera lost"):
        next(src)
    src.close()
    assert not src._thread.is_alive()
