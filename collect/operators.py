"""The simulated operator: ONE model of a person, shared by the keyboard, SpaceMouse and OAT.

    env (true state) ─▶ Perception ──(delayed, noisy view of robot + objects)──▶ Planner
                          (the live view)                                        (the task plan,
                                                                                 reaction time)
    Planner ─intent: wrist pose + grasp─▶ interface-specific hands
        keyboard:   which key to hold      ─▶ DeltaController (robosuite key steps)
        SpaceMouse: how far to deflect     ─▶ DeltaController (device full-scale speeds)
        OAT:        where to hold the hand ─▶ SyntheticOperator camera ─▶ the real OAT pipeline

What every operator shares (`OperatorModel`, one set of numbers for all three):

1. **Perception.** It sees the robot and the objects as a person sees them on the live view:
   `visual_delay_s` late (camera/render/display latency plus visual processing), with a
   per-episode misjudgement of where each object is (`object_bias_m` per axis, `yaw_bias_rad`
   about the vertical) and a per-look jitter on every position it reads (`look_jitter_m`).
   Near the robot it judges an object *relative to the robot* instead (the live view shows the
   wrist camera beside the scene camera, where the fingers and the object are seen together):
   the misjudgement shrinks in proportion to the seen tcp-object distance below
   `alignment_range_m`, down to `alignment_floor` of itself at contact. It never reads the
   env's exact state, the delta controller's internal target, or the OAT pipeline's clutch
   anchor.
2. **Planning.** What to do next is the task's scripted plan (`oat_envs.make_expert`), run on
   the *perceived* world: where to grasp comes from the perceived object poses, "arrived" and
   "the object came up / fell out" are judged on the perceived robot and object.
3. **Reaction time.** Each decision (a new plan phase: start the descent, close, lift, a
   retry) reaches the hand `reaction_time_s` after the perception that triggered it; the
   operator holds its previous command meanwhile.
4. **Correction.** Closed loop on that delayed, noisy perception, with an efference copy: the
   operator knows what it commanded since the frame it is looking at was taken, so it
   compares the robot it sees with the intent it had *then* (a keyboard or SpaceMouse
   operator adds the motion it commanded since; the OAT operator shifts its hand by the
   error it sees, integrated at `correction_gain_per_s` while its intent is at rest and the
   robot it sees has settled, bounded by `max_correction_m`).

Only then the interface-specific part:

- keyboard: one key at a time, the one that most reduces the largest predicted error, at the
  interface's own robosuite key steps (`collect.interfaces.KEY_POS_STEP`, `KEY_ROT_STEP`),
  held while that error exceeds `key_deadband_m` / `key_deadband_rad`; `space` toggles the
  gripper when the plan's grasp changes.
- SpaceMouse: deflection per axis in [-1, 1] proportional to the predicted error, full
  deflection at `mouse_full_error_m` / `mouse_full_error_rad`, times the device's full-scale
  speeds (`collect.interfaces.SPACEMOUSE_MAX_VEL`, `SPACEMOUSE_MAX_ANG_VEL`, derived from
  robosuite's SpaceMouse driver, not from the expert); button 0 toggles the gripper.
- OAT: the human hand (`oat_teleop.sources.synthetic.SyntheticOperator`) moves as the intent
  mapped back through the operator's own idea of the clutch (its hand and the *perceived*
  robot at the moment it engaged); its landmarks, with the detector error model, go through
  the real OAT pipeline, which is given the intrinsics a user would have (the paper's
  uncalibrated guess, not the virtual camera's exact focal).

What this model cannot tell about people: it does not learn, hesitate, get tired or plan
differently per interface; it re-decides every control step (33 ms), faster than a person's
discrete sub-movements; it holds one key at a time; its perception noise and delays are round
figures from the literature on visual reaction (~0.2-0.3 s) rather than measured on our live
view. Its completion times rank the interfaces under these assumptions only.
"""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from mink.lie import SO3
from numpy.typing import NDArray

from collect.interfaces import (
    KEY_POS_STEP,
    KEY_ROT_STEP,
    SPACEMOUSE_MAX_ANG_VEL,
    SPACEMOUSE_MAX_VEL,
    DeltaCommand,
)
from oat_envs.action import ActionLayout

#: fixtures a task may have (a bin, a target pad): name -> the task's method giving its position;
#: the operator sees them as it sees the objects (late, misjudged, jittered)
FIXTURES = {"bin": "bin_position", "pad": "pad_position"}


def n_arms(env: Any) -> int:
    """How many arms the env (unwrapped) has: the blocks of its action layout."""
    return len(env.layout.arms)


@dataclass(frozen=True)
class OperatorModel:
    """The simulated person, one parameter set for every interface (see the module docstring)."""

    # perception: what the operator sees on the live view
    visual_delay_s: float = 0.2  # [s] render/display latency + visual processing
    look_jitter_m: float = 0.003  # [m] std per axis, each look, every position it reads
    object_bias_m: float = 0.006  # [m] std per axis, per object and episode (misjudged place)
    yaw_bias_rad: float = 0.05  # [rad] std, per object and episode
    # relative alignment: within this seen tcp-object distance the object is judged against the
    # robot (the wrist camera shows both: a relative judgement, not a place in the scene)
    alignment_range_m: float = 0.10  # [m] the misjudgement scales with distance / this below it
    alignment_floor: float = 0.25  # [-] the share of the misjudgement left at contact
    # decision and correction
    reaction_time_s: float = 0.25  # [s] from a perceived event to the changed command
    correct_below_intent_speed_m_s: float = 0.03  # [m/s] OAT: corrects while its intent is
    # slower than this: a person corrects a robot that stopped off target, not one on its way
    correction_gain_per_s: float = 2.0  # [1/s] OAT: how fast the hand corrects a seen error
    max_correction_m: float = 0.3  # [m, robot frame] OAT: most the hand shifts to correct
    # keyboard (robosuite key steps live in collect.interfaces)
    key_deadband_m: float = 0.004  # [m] no key below this predicted error
    key_deadband_rad: float = 0.04  # [rad]
    # SpaceMouse (full-scale speeds live in collect.interfaces)
    mouse_full_error_m: float = 0.05  # [m] predicted error at which the operator pushes fully
    mouse_full_error_rad: float = 0.3  # [rad]

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"OperatorModel.{k} must be finite and >= 0, got {v}")
        if self.mouse_full_error_m <= 0 or self.mouse_full_error_rad <= 0:
            raise ValueError("mouse_full_error_m and mouse_full_error_rad must be positive")
        if self.alignment_floor > 1:
            raise ValueError(
                f"OperatorModel.alignment_floor must be <= 1, got {self.alignment_floor}"
            )

    def to_dict(self) -> dict:
        return asdict(self)

    def steps(self, seconds: float, dt: float) -> int:
        return int(round(seconds / dt))


class Perception:
    """The operator's view of the env: delayed by `visual_delay_s`, biased and jittered.

    Call `observe(env)` once per control step (after the env stepped); the `object_pose`,
    `ee_pose(arm)`, `tcp_position(arm)` and fixture positions (`bin_position`, `pad_position`)
    it answers are what the operator saw `visual_delay_s` ago (the first frame of an episode
    until that much time has passed). A two-arm env's arms are all seen, each late."""

    def __init__(self, model: OperatorModel) -> None:
        self.model = model
        self._frames: deque = deque()
        self.rng = np.random.default_rng(0)
        self._bias: dict[str, tuple[NDArray, float]] = {}

    def reset(self, env: Any, seed: int | None) -> None:
        u = env.unwrapped
        self.rng = np.random.default_rng(None if seed is None else [seed, 0x0A7])
        m = self.model
        self._fixtures = [n for n, method in FIXTURES.items() if hasattr(u.task, method)]
        names = list(u._obj_qadr) + self._fixtures
        self._bias = {
            n: (self.rng.normal(0.0, m.object_bias_m, 3), float(self.rng.normal(0, m.yaw_bias_rad)))
            for n in names
        }
        self._bias_of_robot = np.zeros(3)  # the robot is seen where it is (jitter only)
        self._extent = {n: _body_box(u.model, u._obj_body[n]) for n in u._obj_qadr}
        self._n_arms = n_arms(u)
        self._lag = m.steps(m.visual_delay_s, u.control_dt)
        self._frames = deque(maxlen=self._lag + 1)
        self.observe(env)

    def observe(self, env: Any) -> None:
        """Snapshot the true scene (what the camera shows now; seen `visual_delay_s` later)."""
        u = env.unwrapped
        objects = {n: u.object_pose(n) for n in u._obj_qadr}
        for n in self._fixtures:
            pos = np.asarray(getattr(u.task, FIXTURES[n])(u), float)
            objects[n] = (pos, np.array([1.0, 0, 0, 0]))
        arms = [u.ee_pose(i) for i in range(self._n_arms)]
        offsets = getattr(u, "tcp_offsets", None) or [u.tcp_offset] * self._n_arms
        tcps = [p + r @ o for (p, r), o in zip(arms, offsets, strict=True)]
        self._frames.append((arms, objects, tcps))

    def _seen(self) -> tuple[list[tuple[NDArray, NDArray]], dict, list[NDArray]]:
        return self._frames[0]  # maxlen = lag + 1: the oldest is `lag` steps old

    @property
    def objects(self) -> list[str]:
        """The objects (and fixtures) this person judges, each with its own misjudgement."""
        return list(self._bias)

    def alignment_scale(self, name: str) -> float:
        """The share of object `name`'s misjudgement left as the operator sees it now: 1 while
        every tcp in view is `alignment_range_m` or more from the object's surface, falling in
        proportion to the nearest tcp's distance below that, never below `alignment_floor`
        (the relative judgement's own error). A fixture (bin, pad) counts as its point."""
        m = self.model
        if m.alignment_range_m <= 0:
            return 1.0
        pos, quat = self._seen()[1][name]
        rot = SO3(np.asarray(quat, float)).as_matrix()
        lo, hi = self._extent.get(name, (np.zeros(3), np.zeros(3)))
        d = min(
            float(np.linalg.norm(local - np.clip(local, lo, hi)))
            for local in (rot.T @ (t - pos) for t in self._seen()[2])
        )
        return float(np.clip(d / m.alignment_range_m, m.alignment_floor, 1.0))

    def _jitter(self) -> NDArray:
        return self.rng.normal(0.0, self.model.look_jitter_m, 3)

    def object_pose(self, name: str) -> tuple[NDArray, NDArray]:
        pos, quat = self._seen()[1][name]
        bias, yaw = self._bias[name]
        k = self.alignment_scale(name)
        bias, yaw = k * bias, k * yaw
        q = SO3.exp(np.array([0.0, 0.0, yaw])) @ SO3(np.asarray(quat, float))
        return pos + bias + self._jitter(), np.asarray(q.wxyz)

    def ee_pose(self, arm: int = 0) -> tuple[NDArray, NDArray]:
        pos, rot = self._seen()[0][arm]
        return pos + self._bias_of_robot + self._jitter(), rot

    def bin_position(self) -> NDArray:
        return self.object_pose("bin")[0]

    def pad_position(self) -> NDArray:
        return self.object_pose("pad")[0]


def _body_box(model: Any, body: int) -> tuple[NDArray, NDArray]:
    """(lo, hi) (3,) each: the box in `body`'s frame that holds all its geoms (their MuJoCo
    bounding boxes, placed by the geoms' poses in the body)."""
    corners = []
    for g in np.flatnonzero(model.geom_bodyid == body):
        c, h = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = SO3(model.geom_quat[g].copy()).as_matrix()
        signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T
        corners.append(model.geom_pos[g] + (c + signs * h) @ rot.T)
    if not corners:
        return np.zeros(3), np.zeros(3)
    pts = np.concatenate(corners)
    return pts.min(axis=0), pts.max(axis=0)


class _PerceivedTask:
    """The task as the operator sees it: task methods read the perceived world."""

    def __init__(self, task: Any, perception: Perception) -> None:
        self._task, self._p = task, perception

    def __getattr__(self, name: str) -> Any:
        return getattr(self._task, name)

    def bin_position(self, env: Any) -> NDArray:
        return self._p.bin_position()

    def pad_position(self, env: Any) -> NDArray:
        return self._p.pad_position()


class PerceivedEnv:
    """What the task plan reads instead of the env: poses from `Perception`; the robot's
    kinematics, layout and task constants are known to the operator (it knows the robot)."""

    def __init__(self, env: Any, perception: Perception) -> None:
        self._env = env.unwrapped
        self._p = perception
        self.task = _PerceivedTask(self._env.task, perception)

    @property
    def unwrapped(self) -> PerceivedEnv:
        return self

    def __getattr__(self, name: str) -> Any:
        if name in ("data", "model"):  # the simulator's state is not visible to a person
            raise AttributeError(f"the operator cannot read env.{name}")
        return getattr(self._env, name)

    def object_pose(self, name: str) -> tuple[NDArray, NDArray]:
        return self._p.object_pose(name)

    def ee_pose(self, arm: int = 0) -> tuple[NDArray, NDArray]:
        return self._p.ee_pose(arm)

    def tcp_position(self, arm: int = 0) -> NDArray:
        p, r = self.ee_pose(arm)
        offsets = getattr(self._env, "tcp_offsets", None)
        return p + r @ (self._env.tcp_offset if offsets is None else offsets[arm])


REAIM_STEP = 0.1  # re-aim once an object's seen misjudgement share moved by this much [-]
REAIM_MAX_YAW_RAD = 0.5  # a fresh plan that turns the hand more than this is a different plan
# The move under way keeps the aim it started with (a person re-aims the next reach, not the
# one the hand is making): re-aiming it too was measured worse on the two-arm tasks (LiftBox
# 62/80 against 71/80, Handover 25/40 against 28/40) and on the Shadow (benchmarks/README)


def _turn(new: Any, old: Any) -> float:
    """The largest hand-yaw change [rad] from plan phase `old` to `new` (one arm: `Phase`;
    several: `DualPhase`, whose arms must have goals in both); inf when they differ in shape."""
    pairs = list(zip(getattr(new, "goals", (new,)), getattr(old, "goals", (old,)), strict=False))
    if len(getattr(new, "goals", (new,))) != len(getattr(old, "goals", (old,))):
        return np.inf
    if any((g is None) != (h is None) for g, h in pairs):
        return np.inf
    turns = [abs((g.yaw - h.yaw + np.pi) % (2 * np.pi) - np.pi) for g, h in pairs if g is not None]
    return float(max(turns, default=0.0))


class Planner:
    """The task plan on the perceived world, with reaction time and an efference copy.

    `step(env)` once per control step returns the intent (wrist position, rotation, grasp
    closure in [0, 1]); `intent_seen()` is the intent the operator had when the frame it now
    sees was taken. With several arms (`BimanualEnv`: one person, one plan, a hand per arm)
    `step_arms` and `intents_seen` give one intent per arm."""

    def __init__(self, model: OperatorModel | None = None) -> None:
        self.model = model or OperatorModel()
        self.perception = Perception(self.model)
        self.expert: Any = None

    def reset(self, env: Any, seed: int | None) -> None:
        from oat_envs import make_expert

        u = env.unwrapped
        self.perception.reset(env, seed)
        self.world = PerceivedEnv(env, self.perception)
        self.expert = make_expert(self.world)
        self.layout: ActionLayout = u.layout
        robots = [a.robot for a in u.arms] if n_arms(u) > 1 else [u.robot]
        self._open = [np.asarray(r.grasp.open_ctrl, float) for r in robots]
        self._span = [
            np.asarray(r.grasp.close_ctrl, float) - o
            for r, o in zip(robots, self._open, strict=True)
        ]
        self.dt = u.control_dt
        self._react = self.model.steps(self.model.reaction_time_s, self.dt)
        self._hold = 0
        self._decision = (0, 0)
        self._action: NDArray | None = None
        self._history: deque = deque(maxlen=self.perception._lag + 1)
        self._aimed_at: dict[str, float] | None = None
        self.reaims = 0

    def step(self, env: Any) -> tuple[NDArray, NDArray, float]:
        """Look (the env as it is now enters the delayed view), decide, return the intent."""
        return self.step_arms(env)[0]

    def step_arms(self, env: Any) -> list[tuple[NDArray, NDArray, float]]:
        """`step` for every arm: one look, one decision, one intent per arm."""
        self.perception.observe(env)
        self._reaim()
        if self._hold > 0 and self._action is not None:
            self._hold -= 1  # reacting: the previous command stands
        else:
            self._action = np.asarray(self.expert(None), float)
            decision = (self.expert.index, self.expert.retries)
            if decision != self._decision:
                self._decision = decision
                self._hold = self._react
        intents = self.unpack_arms(self._action)
        self._history.append(intents)
        return intents

    def _reaim(self) -> None:
        """As the hand nears an object the operator judges it against the robot (its
        misjudgement shrinks, `Perception.alignment_scale`); once that share has moved by
        REAIM_STEP since the plan's aim, the plan is made again on the sharper view and the
        phases not yet begun take the fresh aim (the one under way keeps its own): a person
        corrects where they reach for next, not only how they get there."""
        e = self.expert
        if not getattr(e, "phases", None) or e.done:
            return  # the plan is made on the expert's first call
        p = self.perception
        scales = {n: p.alignment_scale(n) for n in p.objects}
        if self._aimed_at is None:
            self._aimed_at = scales
            return
        if max(abs(scales[n] - self._aimed_at[n]) for n in scales) < REAIM_STEP:
            return
        self._aimed_at = scales
        fresh: dict[str, list] = {}
        for ph in e.plan():
            fresh.setdefault(ph.name, []).append(ph)
        seen: dict[str, int] = {}
        for i, ph in enumerate(e.phases):
            k = seen.get(ph.name, 0)
            seen[ph.name] = k + 1
            if i <= e.index:
                continue  # done, or under way
            same = fresh.get(ph.name, [])
            if k >= len(same):
                continue
            if _turn(same[k], ph) <= REAIM_MAX_YAW_RAD:
                e.phases[i] = same[k]
        self.reaims += 1

    def unpack(self, action: NDArray) -> tuple[NDArray, NDArray, float]:
        return self.unpack_arms(action)[0]

    def unpack_arms(self, action: NDArray) -> list[tuple[NDArray, NDArray, float]]:
        out = []
        for (pos, rot, hand), o, span in zip(
            self.layout.unpack_arms(action), self._open, self._span, strict=True
        ):
            c = float((hand - o) @ span / max(span @ span, 1e-12))
            out.append((pos, rot, float(np.clip(c, 0.0, 1.0))))
        return out

    def intent_seen(self) -> tuple[NDArray, NDArray, float]:
        """The intent of `visual_delay_s` ago: what the robot in view was being asked to do."""
        return self._history[0][0]

    def intents_seen(self) -> list[tuple[NDArray, NDArray, float]]:
        """`intent_seen` for every arm."""
        return self._history[0]


def _rotvec_error(target: NDArray, current: NDArray) -> NDArray:
    """Rotation vector taking `current` to `target`, in the base frame."""
    return SO3.from_matrix(target @ current.T).log()


class SimulatedDeltaOperator:
    """The shared model driving a delta device (keyboard or SpaceMouse) from what it sees.

    Its prediction of the robot now = the robot it sees (`visual_delay_s` old) + the motion it
    has commanded since (an efference copy); it never reads the controller's target."""

    operated_by_person = False  # an operator model, not a device in a person's hand

    def __init__(self, model: OperatorModel | None = None) -> None:
        self.planner = Planner(model)
        self.model = self.planner.model
        self.closed = False

    def reset(self, env: Any, obs: dict, seed: int | None = None) -> None:
        """A new episode; the perception noise is drawn from `seed`, by default the env's
        reset seed (the delta controller resets its device without one)."""
        self.env = env
        if seed is None:
            seed = getattr(env.unwrapped, "np_random_seed", None)
        self.planner.reset(env, seed)
        self.closed = False
        lag = self.planner.perception._lag
        self._sent: deque = deque([(np.zeros(3), np.zeros(3))] * lag, maxlen=max(lag, 1))

    def predicted_pose(self) -> tuple[NDArray, NDArray]:
        pos, rot = self.planner.perception.ee_pose()
        for dp, dr in self._sent:  # the commands sent since the frame in view was taken
            pos = pos + dp
            if np.any(dr):
                rot = SO3.exp(dr).as_matrix() @ rot
        return pos, rot

    def read(self, obs: dict, target_pos: NDArray, target_rot: NDArray) -> DeltaCommand:
        del target_pos, target_rot  # the controller's internal target: not visible to a person
        pos, rot, closure = self.planner.step(self.env)
        want_closed = closure > 0.5
        toggle = want_closed != self.closed
        self.closed = want_closed
        p_now, r_now = self.predicted_pose()
        cmd = self.command(pos - p_now, _rotvec_error(rot, r_now), toggle)
        if self.planner.perception._lag:
            self._sent.append((np.asarray(cmd.dpos, float), np.asarray(cmd.drot, float)))
        return cmd

    def command(self, dp: NDArray, dr: NDArray, toggle: bool) -> DeltaCommand:
        raise NotImplementedError

    def settings(self) -> dict:
        return {"operator_model": self.model.to_dict()}


class SimKeyboard(SimulatedDeltaOperator):
    """The shared operator on a keyboard: one key held at a time at robosuite's key steps;
    the gripper toggle costs its step (a key press)."""

    def command(self, dp: NDArray, dr: NDArray, toggle: bool) -> DeltaCommand:
        zero = np.zeros(3)
        if toggle:
            return DeltaCommand(zero, zero, toggle_gripper=True)
        m = self.model
        scores = np.concatenate([np.abs(dp) / KEY_POS_STEP, np.abs(dr) / KEY_ROT_STEP])
        active = np.concatenate([np.abs(dp) > m.key_deadband_m, np.abs(dr) > m.key_deadband_rad])
        if not active.any():
            return DeltaCommand(zero, zero)
        k = int(np.argmax(np.where(active, scores, -1.0)))
        d = np.zeros(6)
        d[k] = np.sign(np.concatenate([dp, dr])[k]) * (KEY_POS_STEP if k < 3 else KEY_ROT_STEP)
        return DeltaCommand(d[:3], d[3:])


class SimSpaceMouse(SimulatedDeltaOperator):
    """The shared operator on a SpaceMouse: per-axis deflection in [-1, 1] proportional to the
    predicted error, times the device's full-scale speeds; the button toggles the gripper."""

    def command(self, dp: NDArray, dr: NDArray, toggle: bool) -> DeltaCommand:
        m = self.model
        dt = self.planner.dt
        u_pos = np.clip(dp / m.mouse_full_error_m, -1.0, 1.0)
        u_rot = np.clip(dr / m.mouse_full_error_rad, -1.0, 1.0)
        return DeltaCommand(
            u_pos * SPACEMOUSE_MAX_VEL * dt, u_rot * SPACEMOUSE_MAX_ANG_VEL * dt, toggle
        )


#: The pinch (`oat_teleop.hand_model.PinchShape` fields) the simulated person makes per robot
#: hand: a person shapes the pinch so that the robot's thumb and fingers, as retargeted, close on
#: the object (they watch the robot hand). Fitted with the retargeter of the robot's config: the
#: open pinch's thumb-fingers line along the expert's pre-grasp one, its aperture the expert's,
#: and the retargeted pinch centre at the expert's `grasp.tcp_offset` (within ~1 cm) both open
#: and closed (`benchmarks/README.md`, "Synthetic operator on the dexterous hands"), every
#: collision geom of the open hand (phalanges too) clear of the cube and the table, and the
#: close bounded to the expert's closed aperture (`benchmarks/fit_human_pinch.py`; issue 12,
#: 2026-12-23: `--restarts 2 --maxfev 500`, the first restart's shape, then the close bound).
PINCH_SHAPES: dict[str, dict] = {
    "ur5e_allegro": dict(
        finger_open=(0.288, 1.045, 0.362),
        finger_close=(0.804, 0.875, 0.372),
        thumb_open=(0.001, 0.001, 0.001),
        thumb_close=(0.14, 0.281, 0.005),
        opposition_open=0.502,
        opposition_close=0.496,
    ),
    "ur5e_shadow": dict(
        finger_open=(1.596, 0.005, 0.0),
        finger_close=(0.621, 1.493, 0.432),
        thumb_open=(0.022, 0.369, 0.002),
        thumb_close=(0.001, 0.23, 0.853),
        opposition_open=0.001,
        opposition_close=0.522,
    ),
}

#: what each parameter of the model means, for the benchmark page (units in brackets)
_PARAMETER_NOTES = {
    "visual_delay_s": "perception: the scene is seen this late [s] (render + display + vision)",
    "look_jitter_m": "perception: jitter of every position read, per look, per axis [m]",
    "object_bias_m": "perception: misjudged object position, per object and episode, per axis [m]",
    "yaw_bias_rad": "perception: misjudged object yaw, per object and episode [rad]",
    "alignment_range_m": "perception: within this tcp-object distance the object is judged "
    "against the robot (wrist camera): its misjudgement scales with the distance [m]",
    "alignment_floor": "perception: the share of the misjudgement left at contact [-]",
    "reaction_time_s": "decision: a new plan phase reaches the hand this much later [s]",
    "correct_below_intent_speed_m_s": "OAT correction: only while the intent is slower than "
    "this [m/s]",
    "correction_gain_per_s": "OAT correction: rate of the hand's shift towards the seen error "
    "[1/s]",
    "max_correction_m": "OAT correction: bound on that shift, robot frame [m]",
    "key_deadband_m": "keyboard: no key below this predicted position error [m]",
    "key_deadband_rad": "keyboard: no key below this predicted rotation error [rad]",
    "mouse_full_error_m": "SpaceMouse: full deflection at this predicted position error [m]",
    "mouse_full_error_rad": "SpaceMouse: full deflection at this predicted rotation error [rad]",
}


def model_markdown(model: OperatorModel | None = None) -> str:
    """The model's parameters and the interface constants, as a markdown table."""
    model = model or OperatorModel()
    lines = ["| parameter | value | meaning |", "| --- | --- | --- |"]
    for k, v in model.to_dict().items():
        lines.append(f"| `{k}` | {v:g} | {_PARAMETER_NOTES[k]} |")
    lines += [
        f"| keyboard key step | {KEY_POS_STEP:g} m, {KEY_ROT_STEP:g} rad per 30 Hz step | "
        "`collect.interfaces`, robosuite's held-key semantics (the real keyboard's too) |",
        f"| SpaceMouse full scale | {SPACEMOUSE_MAX_VEL:.3f} m/s, {SPACEMOUSE_MAX_ANG_VEL:.2f} "
        "rad/s per axis | `collect.interfaces`: robosuite's SpaceMouse-to-key ratio (0.625 "
        "translation, 0.25/0.15 rotation) applied to the key steps (the real device's too) |",
        "| OAT hand | synthetic hand + detector error model | "
        "`oat_teleop.sources.synthetic` (the detector's errors, not the person's) |",
    ]
    return "\n".join(lines)
