import dataclasses

import mujoco
import numpy as np
import pytest

from oat_teleop.hand_model import HandModel, grasp_pose
from oat_teleop.retarget import (
    CONFIG_NAMES,
    HandRetargeter,
    RetargetConfig,
    VectorMatch,
    load_config,
)
from oat_teleop.toy_hands import TOY_HANDS, random_q

REAL = {
    "parallel_gripper": "ur5e_2f85",
    "three_finger": "jaco_three_finger",
    "five_finger": "ur5e_shadow",
}


HAND_CASES = [f"toy {n}" for n in CONFIG_NAMES] + [REAL[n] for n in CONFIG_NAMES]


def _hand_case(label: str):
    """(config name, MjModel) for a HAND_CASES label: a toy hand or a registered robot's."""
    if label.startswith("toy "):
        name = label.removeprefix("toy ")
        return name, TOY_HANDS[name]()
    robots = pytest.importorskip("oat_envs.robots")
    name = next(n for n, r in REAL.items() if r == label)
    return name, robots.ROBOTS[label].hand_model()


def unit_scale(cfg: RetargetConfig) -> RetargetConfig:
    """The shipped config with every scale 1 and no offsets: robot FK can then be fed back
    as human landmarks exactly (same terms, weights, beta and solver settings)."""
    vectors = tuple(dataclasses.replace(v, alpha=None, offset=0.0) for v in cfg.vectors)
    return dataclasses.replace(cfg, alpha=1.0, vectors=vectors)


def fk_as_landmarks(rt: HandRetargeter, q: np.ndarray) -> np.ndarray:
    """(21, 3) 'human' landmarks in the palm frame whose key vectors equal the robot's at q."""
    pos = rt.site_positions(q)
    r = np.asarray(rt.config.robot_R_human)
    lm = np.zeros((21, 3))
    owner: dict[int, str] = {}
    for v in rt.matches:
        for idx, site in zip(v.human, v.robot, strict=True):
            if site == "base":
                continue
            assert owner.setdefault(idx, site) == site, "a landmark must map to one site"
            lm[idx] = r.T @ pos[site]
    return lm


def round_trip_errors(
    model, cfg, seed: int, trials: int = 12, frames: int = 5, robot=None
) -> list[float]:
    """Random robot hand poses -> FK -> 'human' landmarks -> retarget -> FK; the largest
    matched-site error per trial. With a robot spec, poses are sampled through its action
    (q = hand_q_from_ctrl(ctrl): e.g. the 2F-85's two coupled pad joints) and the retargeted
    q is executed the same way (q -> ctrl -> q), as the env would."""
    ctrl_map = None if robot is None else robot.hand_ctrl_from_q
    rt = HandRetargeter(model, unit_scale(cfg), ctrl_map)
    rng = np.random.default_rng(seed)
    errs = []
    failures = 0
    for _ in range(trials):
        if robot is None:
            q = random_q(model, rng)
        else:
            lo, hi = np.array(robot.action_layout.hand_low), np.array(robot.action_layout.hand_high)
            q = robot.hand_q_from_ctrl(rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)))
        target = rt.site_positions(q)
        lm = fk_as_landmarks(rt, q)
        rt.reset(0.5 * (rt.lower + rt.upper))  # from a neutral hand, not the last random one
        for _ in range(frames):  # the pose held for a few frames (warm start, beta > 0)
            out = rt.retarget(lm, np.eye(3))
        q_exec = rt.q if robot is None else robot.hand_q_from_ctrl(out)
        got = rt.site_positions(q_exec)
        errs.append(max(np.linalg.norm(got[s] - target[s]) for s in target))
        assert np.all(rt.q >= rt.lower - 1e-12) and np.all(rt.q <= rt.upper + 1e-12)
        failures += rt.stats.failures
    assert failures == 0
    return errs


@pytest.mark.parametrize("name", CONFIG_NAMES)
def test_round_trip_on_toy_hands(name):
    errs = round_trip_errors(TOY_HANDS[name](), load_config(name), seed=1)
    assert max(errs) <= 0.005


@pytest.mark.parametrize("name", CONFIG_NAMES)
def test_round_trip_on_the_real_robot_hands(name):
    robots = pytest.importorskip("oat_envs.robots")
    if REAL[name] not in robots.ROBOTS:
        pytest.skip(f"{REAL[name]} is not registered in oat_envs yet")
    spec = robots.ROBOTS[REAL[name]]
    errs = round_trip_errors(spec.hand_model(), load_config(name), seed=2, robot=spec)
    assert max(errs) <= 0.005, errs


def test_single_call_from_the_last_solution_tracks_a_slow_motion():
    model = TOY_HANDS["five_finger"]()
    rt = HandRetargeter(model, unit_scale(load_config("five_finger")))
    rng = np.random.default_rng(3)
    q_a, q_b = random_q(model, rng, 0.2), random_q(model, rng, 0.2)
    rt.reset(q_a)
    worst = 0.0
    for s in np.linspace(0.0, 1.0, 30):  # 1 s of motion at 30 fps, one solve per frame
        q = (1 - s) * q_a + s * q_b
        rt.retarget(fk_as_landmarks(rt, q), np.eye(3))
        got, want = rt.site_positions(rt.q), rt.site_positions(q)
        worst = max(worst, max(np.linalg.norm(got[k] - want[k]) for k in want))
    assert worst < 0.005


@pytest.mark.parametrize("label", ["toy three_finger", "toy parallel_gripper", "ur5e_2f85"])
def test_jacobian_matches_finite_differences(label):
    """The residual's Jacobian (vector and distance rows) against central differences."""
    config, model = _hand_case(label)
    rt = HandRetargeter(model, load_config(config))
    lm = HandModel().local_keypoints(grasp_pose(0.4))
    tv, td = rt.targets(lm)
    tvw = tv.reshape(-1) * rt._sqrt_wv
    q = random_q(model, np.random.default_rng(4))
    e, jac = rt._residual(q, tvw, td)
    num = np.zeros_like(jac)
    for i in range(model.nq):
        dq = np.zeros(model.nq)
        dq[i] = 1e-6
        num[:, i] = (rt._residual(q + dq, tvw, td)[0] - rt._residual(q - dq, tvw, td)[0]) / 2e-6
    np.testing.assert_allclose(jac, num, atol=1e-6)


@pytest.mark.parametrize("label", HAND_CASES)
def test_analytic_site_jacobians_equal_mujocos_mj_jac_site(label):
    """Our tree-walk Jacobians (axes x lever arms) against MuJoCo's mj_jacSite, the ground
    truth, at random joint configurations of every hand (hinges and slides)."""
    config, model = _hand_case(label)
    rt = HandRetargeter(model, load_config(config))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = random_q(model, rng)
        ours = rt.site_jacobians(q)  # (S, 3, nv)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        for k, sid in enumerate(rt._site_ids):
            want = np.zeros((3, model.nv))
            mujoco.mj_jacSite(model, data, want, None, int(sid))
            np.testing.assert_allclose(ours[k], want, atol=1e-12, err_msg=label)
        assert np.abs(ours).max() > 1e-3  # the sites do move with the joints


def test_joint_limits_hold_for_unreachable_targets_and_failures_are_counted():
    model = TOY_HANDS["five_finger"]()
    cfg = load_config("five_finger")
    rt = HandRetargeter(model, cfg)
    lm = HandModel().local_keypoints(grasp_pose(1.0)) * 3.0  # a giant hand: out of reach
    rt.retarget(lm, np.eye(3))
    assert np.all(rt.q >= rt.lower) and np.all(rt.q <= rt.upper)
    assert np.any(np.isclose(rt.q, rt.upper) | np.isclose(rt.q, rt.lower))
    strict = HandRetargeter(
        model, dataclasses.replace(cfg, max_iterations=1, tolerance=1e-12, cost_tolerance=0.0)
    )
    strict.retarget(HandModel().local_keypoints(grasp_pose(0.7)), np.eye(3))
    assert strict.stats.failures == 1 and not strict.stats.last_converged
    assert "not converged" in strict.stats.last_reason
    assert np.all(np.isfinite(strict.q))  # the best iterate is returned, and it is reported


def test_left_hand_is_mirrored_into_the_right_hand_mapping():
    model = TOY_HANDS["five_finger"]()
    cfg = load_config("five_finger")
    rng = np.random.default_rng(5)
    from oat_method_helpers import random_rotation

    rot = random_rotation(rng)
    pose = grasp_pose(0.6)
    right = HandModel("right").keypoints(pose, rot)
    left = HandModel("left").keypoints(pose, rot)
    q_r = HandRetargeter(model, cfg).retarget(right, rot, "right")
    q_l = HandRetargeter(model, cfg).retarget(left, rot, "left")
    np.testing.assert_allclose(q_l, q_r, atol=1e-9)


def test_ctrl_map_and_bad_input():
    model = TOY_HANDS["parallel_gripper"]()
    rt = HandRetargeter(model, load_config("parallel_gripper"), ctrl_from_q=lambda q: 1000 * q)
    lm = HandModel().local_keypoints(grasp_pose(0.0))
    ctrl = rt.retarget(lm, np.eye(3))
    np.testing.assert_allclose(ctrl, 1000 * rt.q)
    # open hand (thumb-index ~10.4 cm, offset -2 cm) -> gap ~8.4 cm -> q = 0.085 - gap
    gap = np.linalg.norm(np.subtract(*rt.site_positions(rt.q).values()))
    assert gap == pytest.approx(np.linalg.norm(lm[4] - lm[8]) - 0.02, abs=1e-6)
    with pytest.raises(ValueError, match="shape"):
        rt.retarget(np.zeros((20, 3)), np.eye(3))
    with pytest.raises(ValueError, match="NaN"):
        rt.retarget(np.full((21, 3), np.nan), np.eye(3))
    with pytest.raises(ValueError, match="available sites"):
        HandRetargeter(model, RetargetConfig("x", (VectorMatch((0, 4), ("base", "nope")),)))
    free = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    with pytest.raises(ValueError, match="hinge/slide"):
        HandRetargeter(free, load_config("parallel_gripper"))
    with pytest.raises(ValueError, match="shipped"):
        load_config("tentacle")
    with pytest.raises(ValueError, match="rotation"):
        RetargetConfig("x", (VectorMatch((0, 4), ("base", "a")),), robot_R_human=np.eye(3) * 2)


def test_warm_start_cache_gives_the_same_solution_as_a_cold_solve():
    """The kinematics kept from the previous frame (keyed by the read-only q) must not change
    the answer: a retargeter fed a sequence equals one that recomputes everything each frame
    (reset to a copy of the same q, so its cache misses)."""
    model = TOY_HANDS["five_finger"]()
    warm = HandRetargeter(model, load_config("five_finger"))
    cold = HandRetargeter(model, load_config("five_finger"))
    hand = HandModel()
    for k, closure in enumerate(np.linspace(0.0, 1.0, 12)):
        lm = hand.local_keypoints(grasp_pose(float(closure)))
        cold.reset(warm.q.copy())  # same warm start, fresh array: no cached kinematics
        a = warm.retarget(lm, np.eye(3))
        b = cold.retarget(lm, np.eye(3))
        np.testing.assert_allclose(a, b, atol=1e-12, err_msg=f"frame {k}")
        assert warm.stats.last_iterations == cold.stats.last_iterations
    assert warm.stats.iterations > 12  # it really iterated
    with pytest.raises(ValueError, match="read-only"):
        warm.q[0] = 0.0  # the cache key cannot be changed in place
