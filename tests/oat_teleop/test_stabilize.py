import numpy as np
import pytest
from mink.lie import SO3
from oat_method_helpers import CAMERA, FACING

from oat_teleop.filters import OneEuroConfig, OneEuroFilter, RotationOneEuroFilter
from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.stabilize import GraspStabilizer, StabilizerConfig
from oat_teleop.types import HandFrame, WristPose
from oat_teleop.wrist import WristEstimator

FPS = 30.0
HOME = np.array([0.0, 0.02, 0.55])
# What closing the hand does to the estimate (the palm arches, landmark errors change): the
# estimated wrist moves 3 cm and turns 8 degrees at a full grasp, though the arm stays still.
DRIFT_P = np.array([0.0, -0.03, 0.0])
DRIFT_R = np.array([0.14, 0.0, 0.0])


def grasp_then_reach(rng: np.random.Generator, noise: bool = True, close_frames: int = 20):
    """Frames of: rest 15, close `close_frames`, hold 15, open 20, rest 15, free reach (20 cm
    in 1 s) with the hand still, rest 20. Returns (frames, true arm wrist positions, phase
    labels)."""
    closure = np.concatenate(
        [
            np.zeros(15),
            np.linspace(0, 1, close_frames),
            np.ones(15),
            np.linspace(1, 0, 20),
            np.zeros(15),
        ]
    )
    n_grasp = len(closure)
    s = np.linspace(0, 1, 30)
    reach = np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, [0.2, 0.0, 0.05])  # min-jerk
    arm = np.vstack([np.tile(HOME, (n_grasp, 1)), HOME + reach, np.tile(HOME + reach[-1], (20, 1))])
    closure = np.concatenate([closure, np.full(50, 0.0)])
    phase = np.array(["grasp"] * n_grasp + ["reach"] * 30 + ["rest"] * 20)
    model = HandModel("right")
    frames = []
    for k, (c, p) in enumerate(zip(closure, arm, strict=True)):
        pos = p + DRIFT_P * c
        rot = SO3.exp(DRIFT_R * c).as_matrix() @ FACING
        kp = model.keypoints(grasp_pose(c), rot, pos)
        f = hand_frame_from_keypoints(kp, CAMERA, "right", t=k / FPS)
        if noise:
            l3 = f.landmarks_3d + rng.normal(scale=0.0015, size=(21, 3))
            f = HandFrame(
                f.t,
                f.landmarks_2d + rng.normal(scale=0.5, size=(21, 2)),
                l3 - l3[0],
                "right",
                1.0,
                f.image_size,
            )
        frames.append(f)
    return frames, arm, phase


def run(frames, stabilizer, one_euro: OneEuroConfig | None):
    est = WristEstimator(CAMERA)
    filt = OneEuroFilter(one_euro) if one_euro else None
    rfilt = RotationOneEuroFilter() if one_euro else None
    out_p, out_r = [], []
    for f in frames:
        w = est.estimate(f)
        signal = f.landmarks_3d @ w.rotation  # the hand in its palm frame
        if filt:  # the pipeline's order: low-pass first, then the stabilizer holds
            w = WristPose(filt(w.position, f.t), rfilt(w.rotation, f.t))
        if stabilizer is not None:
            w = stabilizer.stabilize(w, signal, f.t)
        out_p.append(w.position)
        out_r.append(w.rotation)
    return np.array(out_p), np.array(out_r)


def _smooth(x: np.ndarray, k: int = 5) -> np.ndarray:
    return np.array([x[max(0, i - k + 1) : i + 1].mean(axis=0) for i in range(len(x))])


def grasp_drift(out_p, out_r, phase):
    """Largest deviation during the grasp from the rest before it, of the 5-frame moving
    average (drift, not the per-frame detector noise): position [m], rotation [rad]."""
    g = (phase == "grasp") & (np.arange(len(phase)) >= 15)  # from the start of the closing
    ref = SO3.from_matrix(out_r[12])
    rotvec = np.array([(SO3.from_matrix(r) @ ref.inverse()).log() for r in out_r])
    p_s, r_s = _smooth(out_p), _smooth(rotvec)
    dp = np.linalg.norm(p_s[g] - p_s[8:15].mean(axis=0), axis=1).max()
    dr = np.linalg.norm(r_s[g] - r_s[8:15].mean(axis=0), axis=1).max()
    return dp, dr


@pytest.mark.parametrize(
    ("mode", "close_frames"),
    [
        ("hold_on_change", 20),
        ("paper", 20),
        # a quick close: the 3 cm drift at up to ~0.2 m/s, the fastest grasp-induced drift the
        # pipeline's filtered estimate showed for the synthetic hand with the mild detector
        # errors (40 closures, exact focal: p90 0.14, max 0.19 m/s); a hold that ended above
        # 0.1 m/s let it through (the robot rose 6 cm as the two-handed operator closed)
        ("hold_on_change", 8),
    ],
)
def test_grasp_drift_is_removed_and_a_free_reach_is_followed(mode, close_frames):
    frames, arm, phase = grasp_then_reach(np.random.default_rng(0), close_frames=close_frames)
    raw_p, raw_r = run(frames, None, None)
    raw_dp, raw_dr = grasp_drift(raw_p, raw_r, phase)
    assert raw_dp > 0.025 and raw_dr > 0.11  # the drift is really there
    stab = GraspStabilizer(StabilizerConfig(mode=mode))
    p, r = run(frames, stab, OneEuroConfig())
    dp, dr = grasp_drift(p, r, phase)
    print(
        f"{mode}: drift {raw_dp * 100:.1f} cm -> {dp * 100:.2f} cm, "
        f"{np.degrees(raw_dr):.1f} deg -> {np.degrees(dr):.2f} deg"
    )
    if mode == "hold_on_change":
        assert dp <= 0.1 * raw_dp and dr <= 0.1 * raw_dr  # >= 90 % less drift
    else:  # the paper's debounce lets 10 frames of drift through before taking it back
        end = np.flatnonzero(phase == "grasp")[-1]
        final = np.linalg.norm(p[end - 4 : end + 1].mean(axis=0) - p[8:15].mean(axis=0))
        assert final <= 0.35 * raw_dp
    # the free reach (hand still) passes: displacement tracked with a bounded lag
    reach = np.flatnonzero(phase != "grasp")
    moved = p[reach] - p[reach[0] - 1]
    truth = arm[reach] - arm[reach[0] - 1]
    lag_err = np.linalg.norm(moved - truth, axis=1)
    print(
        f"reach tracking error: max {lag_err.max() * 100:.2f} cm, end {lag_err[-1] * 1000:.1f} mm"
    )
    assert lag_err.max() < 0.03  # at 0.4 m/s peak: < 75 ms of lag
    assert lag_err[-5:].max() < 0.006  # settles on the target
    assert not stab.holding


def test_noise_alone_does_not_hold_the_wrist():
    frames, _, phase = grasp_then_reach(np.random.default_rng(1))
    stab = GraspStabilizer()
    est = WristEstimator(CAMERA)
    held = 0
    for f, ph in zip(frames, phase, strict=True):
        w = est.estimate(f)
        stab.stabilize(w, f.landmarks_3d @ w.rotation, f.t)
        held += int(stab.holding and ph != "grasp")
    assert held == 0


def test_q_signal_and_bad_config():
    stab = GraspStabilizer(
        StabilizerConfig(
            signal="q", threshold=0.5, debounce_frames=2, window_frames=1, anchor_frames=1
        )
    )
    w = WristPose(np.zeros(3), np.eye(3))
    for k in range(5):  # a slow wrist drift (3 cm/s), fingers still: passes
        stab.stabilize(WristPose([0.001 * k, 0, 0], np.eye(3)), np.zeros(3), k / FPS)
    assert not stab.holding
    out = stab.stabilize(WristPose([0.005, 0, 0], np.eye(3)), np.ones(3), 5 / FPS)  # fingers jump
    assert stab.holding and out.position[0] == pytest.approx(0.004)  # held at the last pose
    # a fast wrist motion (0.3 m/s) with moving fingers is intended: it ends the hold, passes
    start = out.position[0]
    for k in range(6, 16):
        x = 0.005 + 0.01 * (k - 5)
        out = stab.stabilize(WristPose([x, 0, 0], np.eye(3)), np.ones(3) * k, k / FPS)
    assert not stab.holding
    assert out.position[0] - start > 0.07  # at most 3 of the 10 cm were held back
    with pytest.raises(ValueError, match="signal"):
        StabilizerConfig(signal="joints")
    with pytest.raises(ValueError, match="mode"):
        StabilizerConfig(mode="magic")
    with pytest.raises(ValueError, match="landmark"):
        GraspStabilizer().stabilize(w, np.zeros((5, 3)), 0.0)


def test_one_euro_filter_smooths_rest_and_follows_motion():
    rng = np.random.default_rng(2)
    f = OneEuroFilter(OneEuroConfig(min_cutoff=1.0, beta=5.0))
    t = np.arange(120) / FPS
    noisy = 0.003 * rng.normal(size=(120, 3))
    out = np.array([f(x, tt) for x, tt in zip(noisy, t, strict=True)])
    assert out[30:].std() < 0.4 * noisy[30:].std()
    f.reset()
    ramp = np.outer(t, [0.3, 0, 0])  # 0.3 m/s
    out = np.array([f(x, tt) for x, tt in zip(ramp, t, strict=True)])
    assert np.abs(out[60:, 0] - ramp[60:, 0]).max() < 0.3 * 0.1  # under 100 ms of lag
    rf = RotationOneEuroFilter()
    r0 = SO3.exp(np.array([0.1, 0.2, 0.3])).as_matrix()
    for k in range(60):
        r = rf(r0, k / FPS)
    np.testing.assert_allclose(r, r0, atol=1e-9)
    with pytest.raises(ValueError, match="NaN"):
        f(np.array([np.nan, 0, 0]), 10.0)
