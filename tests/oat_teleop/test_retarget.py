import dataclasses

import mujoco
import numpy as np
import pytest
from toy_hands import TOY_HANDS, random_q

from oat_envs.robots import ROBOTS
from oat_teleop.hand_model import HandModel, grasp_pose
from oat_teleop.retarget import (
    HandRetargeter,
    RetargetConfig,
    VectorMatch,
    load_config,
    shipped_configs,
)

#: the robot whose config each toy hand borrows (same site names)
CONFIG_FOR_TOY = {
    "parallel_gripper": "ur5e_2f85",
    "three_finger": "jaco_three_finger",
    "five_finger": "ur5e_shadow",
}
ROBOT_NAMES = tuple(ROBOTS)  # the envs ship in this repo: a broken import fails, never skips

HAND_CASES = [f"toy {n}" for n in TOY_HANDS] + list(ROBOT_NAMES)


def _hand_case(label: str):
    """(config name, MjModel) for a HAND_CASES label: a toy hand or a registered robot's."""
    if label.startswith("toy "):
        kind = label.removeprefix("toy ")
        return CONFIG_FOR_TOY[kind], TOY_HANDS[kind]()
    return label, ROBOTS[label].hand_model()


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
    model, cfg, seed: int, trials: int = 12, frames: int = 5, robot=None, margin: float = 0.05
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
            m = margin * (hi - lo)
            q = robot.hand_q_from_ctrl(rng.uniform(lo + m, hi - m))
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


@pytest.mark.parametrize("kind", TOY_HANDS)
def test_round_trip_on_toy_hands(kind):
    errs = round_trip_errors(TOY_HANDS[kind](), load_config(CONFIG_FOR_TOY[kind]), seed=1)
    assert max(errs) <= 0.005


#: robots whose round trip is known to miss 1.5 mm, and why (strict: the mark fails once fixed)
ROUND_TRIP_KNOWN = {
    "ur5e_leap": "1 of these 24 poses ends 9.5 mm off (the LEAP thumb: with its restart, 21 of "
    "192 poses miss 1.5 mm in 10 frames and 10 in 30 or more: minima the one restart does not "
    "reach; the rest converge slowly where beta meets a flat pip/dip valley)",
}


def test_leap_thumb_restart_keeps_every_pose_on_the_right_side_of_the_palm():
    """The LEAP thumb (cmc and axl ranges of 140 deg) has a second minimum that the warm start
    from a neutral hand sinks into: without the config's restart 41 of these 192 random poses
    miss 1.5 mm and some end 98 mm off (the thumb across the palm). With it (shipped config),
    measured 2026-12-24: 171 within 1.5 mm, the worst 30.5 mm. Ground truth: the robot's own
    FK at the sampled q."""
    spec = ROBOTS["ur5e_leap"]
    cfg = load_config("ur5e_leap")
    assert cfg.restarts, "the shipped LEAP config restarts the thumb"
    errs = np.concatenate(
        [
            round_trip_errors(spec.hand_model(), cfg, seed=s, robot=spec, frames=10, trials=24)
            for s in range(2, 10)
        ]
    )
    assert np.mean(errs <= 0.0015) >= 0.85, np.sort(errs)[-30:]
    assert errs.max() <= 0.035, np.sort(errs)[-5:]


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=pytest.mark.xfail(reason=ROUND_TRIP_KNOWN[n], strict=True))
        if n in ROUND_TRIP_KNOWN
        else n
        for n in ROBOT_NAMES
    ],
)
def test_every_robot_ships_a_config_and_round_trips_within_1p5_mm(name):
    """Every registered robot: its own config (`configs/<name>.yaml`) builds against its hand
    model, and robot q -> FK keypoints -> retarget -> q' puts every matched site back within
    1.5 mm (the ground truth is the robot's own FK at q) for 24 random poses, each held for
    10 frames (1/3 s at 30 fps; the warm start converges over frames, beta > 0)."""
    spec = ROBOTS[name]
    cfg = load_config(name)
    assert cfg.name == name and name in shipped_configs()
    rt = cfg.build(spec.hand_model(), spec.hand_ctrl_from_q)
    used = {s for v in rt.matches for s in v.robot if s != "base"}
    assert used <= set(spec.keypoint_sites), "configs match keypoint sites only"
    # every required matched site exists: no non-optional match was dropped
    errs = round_trip_errors(spec.hand_model(), cfg, seed=2, robot=spec, frames=10, trials=24)
    assert max(errs) <= 0.0015, errs


def test_shipped_configs_are_one_per_robot():
    assert set(shipped_configs()) == set(ROBOT_NAMES)
    assert set(CONFIG_FOR_TOY.values()) <= set(shipped_configs())


def test_single_call_from_the_last_solution_tracks_a_slow_motion():
    model = TOY_HANDS["five_finger"]()
    rt = HandRetargeter(model, unit_scale(load_config("ur5e_shadow")))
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


@pytest.mark.parametrize("label", ["toy three_finger", "toy parallel_gripper", *ROBOT_NAMES[:1]])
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
    cfg = load_config("ur5e_shadow")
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
    cfg = load_config("ur5e_shadow")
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
    rt = HandRetargeter(model, load_config("ur5e_2f85"), ctrl_from_q=lambda q: 1000 * q)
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
        HandRetargeter(free, load_config("ur5e_2f85"))
    with pytest.raises(ValueError, match="shipped"):
        load_config("tentacle")
    with pytest.raises(ValueError, match="rotation"):
        RetargetConfig("x", (VectorMatch((0, 4), ("base", "a")),), robot_R_human=np.eye(3) * 2)


def test_warm_start_cache_gives_the_same_solution_as_a_cold_solve():
    """The kinematics kept from the previous frame (keyed by the read-only q) must not change
    the answer: a retargeter fed a sequence equals one that recomputes everything each frame
    (reset to a copy of the same q, so its cache misses, and given the same carried-over LM
    damping)."""
    model = TOY_HANDS["five_finger"]()
    warm = HandRetargeter(model, load_config("ur5e_shadow"))
    cold = HandRetargeter(model, load_config("ur5e_shadow"))
    hand = HandModel()
    for k, closure in enumerate(np.linspace(0.0, 1.0, 12)):
        lm = hand.local_keypoints(grasp_pose(float(closure)))
        cold.reset(warm.q.copy())  # same warm start, fresh array: no cached kinematics
        cold._lam = warm._lam  # ... and the same damping to start from
        a = warm.retarget(lm, np.eye(3))
        b = cold.retarget(lm, np.eye(3))
        np.testing.assert_allclose(a, b, atol=1e-12, err_msg=f"frame {k}")
        assert warm.stats.last_iterations == cold.stats.last_iterations
    assert warm.stats.iterations > 12  # it really iterated
    with pytest.raises(ValueError, match="read-only"):
        warm.q[0] = 0.0  # the cache key cannot be changed in place


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name: x\nvectors: []\n", "no vectors"),
        ("vectors: [{human: [0, 4], robot: [base, a]}]\n", "required keys.*name"),
        ("name: x\nalpah: 1\nvectors: [{human: [0, 4], robot: [base, a]}]\n", "alpah"),
        ("name: x\nvectors: [{human: [0, 40], robot: [base, a]}]\n", r"\[0, 20\]"),
        ("name: x\nvectors: [{human: [0, 4], robot: [base, a], wieght: 2}]\n", "wieght"),
        ("name: x\nvectors: [{human: [0, 4]}]\n", "'robot'"),
        ("name: x\nbeta: lots\nvectors: [{human: [0, 4], robot: [base, a]}]\n", "non-number"),
        ("name: x\nvectors: [{human: [0, 4], robot: [base, a], kind: angle}]\n", "kind"),
        (
            "name: x\nrobot_R_human: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\nvectors: "
            "[{human: [0, 4], robot: [base, a]}]\n",
            "det",
        ),
        ("name: x\nvectors: {human: [0, 4]}\n", "list"),
        ("name: x\nrestarts: {j: 1}\nvectors: [{human: [0, 4], robot: [base, a]}]\n", "restarts"),
        (
            "name: x\nrestarts: [{j: high}]\nvectors: [{human: [0, 4], robot: [base, a]}]\n",
            "numbers",
        ),
        ("name: x\nrestart_every: 0\nvectors: [{human: [0, 4], robot: [base, a]}]\n", ">= 1"),
        ("name: [unclosed\n", "not valid YAML"),
        ("- just\n- a list\n", "mapping"),
    ],
)
def test_a_bad_config_file_is_refused_with_the_file_and_the_problem(tmp_path, text, message):
    path = tmp_path / "hand.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as err:
        load_config(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_config_round_trips_through_its_dict_and_builds_the_retargeter(tmp_path):
    import yaml

    for name in shipped_configs():
        cfg = load_config(name)
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(cfg.to_dict()))
        assert load_config(path) == cfg
    rt = load_config("ur5e_2f85").build(TOY_HANDS["parallel_gripper"]())
    assert isinstance(rt, HandRetargeter) and rt.nq == 1
    with pytest.raises(ValueError, match="does not exist"):
        load_config(tmp_path / "missing.yaml")


def test_a_restart_naming_a_missing_joint_or_a_value_out_of_range_is_refused():
    spec = ROBOTS["ur5e_leap"]
    cfg = load_config("ur5e_leap")
    for restarts, message in (
        ([{"thumb": 0.0}], "not in the hand model"),
        ([{"th_axl": 3.0}], "outside"),
    ):
        with pytest.raises(ValueError, match=message) as err:
            dataclasses.replace(cfg, restarts=restarts).build(spec.hand_model())
        assert "\n" not in str(err.value)


#: The thumb-index scaling each robot's YAML documents (its header comment), as (scale,
#: offset [m]): robot pinch = scale * human pinch + offset. Written here, not read from the YAML,
#: so that an edited config fails the test below.
DOCUMENTED_PINCH_SCALE = {
    "ur5e_2f85": (1.0, -0.02),  # "a human pinch closer than 2 cm closes the jaws"
    "jaco_three_finger": (2.0, 0.0),  # "thumb-tip distances (alpha 2)"
    "ur5e_allegro": (1.25, 0.0),  # "robot hand length / human hand length"
    "ur5e_leap": (1.2, 0.0),
    "ur5e_shadow": (1.0, 0.0),  # a human-sized hand, matched by wrist->tip vectors
}


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_shipped_config_scales_a_known_human_pinch_to_the_robot(name):
    """The SHIPPED config's scaling (not a unit-scale copy): a synthetic human hand
    (`hand_model`, thumb-index distance d known by construction) must put the robot's
    thumb-index sites, measured by MuJoCo's own kinematics, at the documented
    scale * d + offset. 10 % + 4 mm: what a wrong alpha (1.0 for 1.25) or a dropped offset
    exceeds, and the 3-DoF Jaco's compromise does not."""
    spec = ROBOTS[name]
    model = spec.hand_model()
    rt = load_config(name).build(model, spec.hand_ctrl_from_q)
    data = mujoco.MjData(model)
    pair = ("right_pad", "left_pad") if name == "ur5e_2f85" else ("thumb_tip", "index_tip")
    scale, offset = DOCUMENTED_PINCH_SCALE[name]
    robot_pinch = []
    for closure in (0.0, 0.3, 0.6):
        lm = HandModel().local_keypoints(grasp_pose(closure))
        d = float(np.linalg.norm(lm[4] - lm[8]))
        for _ in range(15):  # beta > 0: the warm start converges over frames
            rt.retarget(lm, np.eye(3))
        data.qpos[:] = rt.q
        mujoco.mj_kinematics(model, data)
        got = float(np.linalg.norm(data.site(pair[0]).xpos - data.site(pair[1]).xpos))
        want = scale * d + offset
        assert abs(got - want) <= 0.1 * want + 0.004, (closure, d, want, got)
        robot_pinch.append(got)
    # the direction too: a closing human hand closes the robot's pinch
    assert robot_pinch[0] > robot_pinch[1] > robot_pinch[2]
