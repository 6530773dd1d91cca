"""Handover (two arms): arm0 picks up the bar on its side, hands it to arm1 above the table
centre, and arm1 places it on the target pad on its side.

The object is a bar (a cuboid 22 cm long) rather than a small cube so that two parallel
grippers can hold it at once from above (one at each end) during the handover. Success = the
bar resting on the target pad (centre within 3 cm of the pad centre), released by both hands,
after having been held by arm1 alone (a handover took place), for `settle_steps` steps.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.tasks.base import PlacementSampler, Task, add_free_box, quat_yaw, yaw_quat
from oat_envs.tasks.bimanual import ArmGoal, BimanualExpert, BimanualScene, DualPhase

BAR_HALF = (0.0175, 0.11, 0.0175)  # m: the bar lies along its own y axis
GRASP_ALONG = 0.07  # m: the two grasp points, at -/+ this along the bar (arm0 / arm1 end)
PAD_HALF = (0.06, 0.13, 0.002)  # m: the target pad (visual only)
PAD_TOL = 0.03  # m
HANDOVER_POINT = (0.48, 0.0, 0.22)  # m: the bar's centre while it changes hands
ALIGN_HEIGHT = 0.05  # m: a tcp this far above its grasp point has the fingertips above the bar
#: arm1's closed fingers seen on the bar: its grasp centre within this of the bar end across the
#: closing line (closed jaws centre the bar between them; a miss leaves them 2-4 cm to one side)
RECEIVE_ACROSS = 0.012  # m
MAX_REGRIPS = 2  # per attempt: arm1 opened, lined up again, lowered and closed again


def bar_point(pos: NDArray, quat: NDArray, along: float) -> NDArray:
    """The point `along` [m] along the bar's axis from its centre (world frame)."""
    yaw = quat_yaw(quat)
    return np.asarray(pos, float) + along * np.array([-np.sin(yaw), np.cos(yaw), 0.0])


class HandoverTask(Task):
    name = "Handover"
    description = (
        "Hand the blue bar from the right arm to the left arm and put it on the green pad."
    )
    horizon_s = 30.0
    n_arms = 2
    object_names = ("bar",)
    reward_term_names = ("reward_reach", "reward_place")
    settle_steps = 3

    def __init__(self) -> None:
        self.sampler_bar = PlacementSampler((0.42, 0.55), (-0.30, -0.20), (-0.25, 0.25))
        self.sampler_pad = PlacementSampler((0.42, 0.55), (0.20, 0.30))
        self._count = 0
        self._held_by_arm1 = False

    def add_objects(self, spec: mujoco.MjSpec) -> None:
        w = spec.worldbody
        add_free_box(w, "bar", BAR_HALF, (0.15, 0.3, 0.85, 1.0), 0.1)
        pad = w.add_body(name="pad", pos=[0.5, 0.25, 0.0], mocap=True)
        pad.add_geom(
            name="pad",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(PAD_HALF),
            pos=[0.0, 0.0, PAD_HALF[2]],
            rgba=[0.2, 0.75, 0.3, 0.6],
            contype=0,
            conaffinity=0,
        )

    def place(self, scene: BimanualScene, rng: np.random.Generator) -> None:
        xy, yaw = self.sampler_bar.sample(rng)
        pxy, _ = self.sampler_pad.sample(rng)
        scene.set_object_pose("bar", [*xy, BAR_HALF[2]], yaw_quat(yaw))
        scene.data.mocap_pos[scene.model.body("pad").mocapid[0]] = [*pxy, 0.0]

    def pad_position(self, scene: BimanualScene) -> NDArray:
        return scene.data.mocap_pos[scene.model.body("pad").mocapid[0]].copy()

    def reset_counters(self) -> None:
        self._count = 0
        self._held_by_arm1 = False

    def evaluate(self, scene: BimanualScene) -> tuple[bool, dict[str, float]]:
        p, _ = scene.object_pose("bar")
        pad = self.pad_position(scene)
        lifted = p[2] > BAR_HALF[2] + 0.05
        if lifted and scene.hand_touches("bar", 1) and not scene.hand_touches("bar", 0):
            self._held_by_arm1 = True
        on_pad = (
            np.linalg.norm(p[:2] - pad[:2]) < PAD_TOL
            and p[2] < BAR_HALF[2] + 0.01
            and np.linalg.norm(scene.object_velocity("bar")) < 0.05
        )
        ok = self._held_by_arm1 and on_pad and not scene.hand_touches("bar")
        self._count = self._count + 1 if ok else 0
        reacher = 1 if self._held_by_arm1 else 0
        d_reach = float(np.linalg.norm(scene.tcp_position(reacher) - p))
        d_goal = float(np.linalg.norm(p - (pad + np.array([0.0, 0.0, BAR_HALF[2]]))))
        terms = {
            "reward_reach": 0.1 * (1.0 - np.tanh(10.0 * d_reach)),
            "reward_place": 0.2 * (1.0 - np.tanh(10.0 * d_goal)),
        }
        return self._count >= self.settle_steps, terms

    def extra_state_names(self) -> list[str]:
        return ["pad.x", "pad.y", "pad.z"]

    def extra_state(self, scene: BimanualScene) -> NDArray:
        return self.pad_position(scene)


class HandoverExpert(BimanualExpert):
    """arm0: pick at its end, carry to the handover point; arm1: grasp the other end; arm0
    lets go and backs off; arm1 carries the bar to the pad, lowers, releases, retreats."""

    def plan(self) -> list[DualPhase]:
        env = self.env
        pos, quat = env.object_pose("bar")
        bar_yaw = quat_yaw(quat)
        yaw0 = self.grasp_yaw(0, bar_yaw, np.pi)
        # On the table, or where a retry left it; no lower than the hand allows.
        z_grasp = max(float(pos[2]), self.env.robot.grasp.min_tcp_height)
        end0 = bar_point(pos, quat, -GRASP_ALONG)
        o0, c0, r0 = self.open[0], self.close[0], self.release[0]
        o1, c1, r1 = self.open[1], self.close[1], self.release[1]
        hand_over = np.asarray(HANDOVER_POINT, dtype=float)
        pad = env.task.pad_position(env) + np.array([0.0, 0.0, BAR_HALF[2]])

        def arm0_carry() -> NDArray:
            return hand_over - self.memo.get("off0", np.zeros(3))

        def arm1_ready() -> NDArray:
            """Above where arm1's end of the bar will be once arm0 has carried it over: the
            receiving hand goes there while the other carries (a person moves both hands)."""
            _, q = env.object_pose("bar")
            return bar_point(hand_over, q, GRASP_ALONG) + np.array([0.0, 0.0, 0.10])

        def arm1_at(dz: float):
            def f() -> NDArray:
                p, q = env.object_pose("bar")
                return bar_point(p, q, GRASP_ALONG) + np.array([0.0, 0.0, dz])

            return f

        def arm1_yaw() -> float:
            _, q = env.object_pose("bar")
            return self.grasp_yaw(1, quat_yaw(q), np.pi)

        def arm1_place(dz: float):
            def f() -> NDArray:
                return pad + np.array([0.0, 0.0, dz]) - self.memo.get("off1", np.zeros(3))

            return f

        def remember(arm: int):
            def f() -> None:
                self.memo[f"off{arm}"] = self.offset_in_hand("bar", arm)

            return f

        retreat0 = np.array([0.35, -0.35, 0.30])
        y1 = self.memo.setdefault("yaw1", arm1_yaw())  # fixed for the whole plan
        at0 = np.array([end0[0], end0[1], z_grasp])

        def arm1_line_up(name: str) -> tuple[DualPhase, DualPhase]:
            """arm1 lined up just clear of the bar end (`name`), then down onto it: the first
            approach's last two moves and a regrip's (fresh phases each call)."""
            return (
                DualPhase(
                    name,
                    (None, ArmGoal(lambda: self.memo["align1"], y1, o1, tol=0.01)),
                    on_enter=lambda: self.memo.update(align1=arm1_at(ALIGN_HEIGHT)()),
                    timeout=3.0,
                ),
                DualPhase(
                    "arm1_descend",
                    (None, ArmGoal(lambda: self.memo["down1"], y1, o1, tol=0.01)),
                    on_enter=lambda: self.memo.update(down1=arm1_at(0.0)()),
                    timeout=2.0,
                ),
            )

        self._regrip = arm1_line_up("arm1_hop")
        return [
            DualPhase(
                "arm0_above", (ArmGoal(at0 + [0, 0, 0.12], yaw0, o0, tol=0.02), None), timeout=3.0
            ),
            # lined up just clear of the bar's top, then down in one short move
            DualPhase(
                "arm0_align",
                (ArmGoal(at0 + [0, 0, ALIGN_HEIGHT], yaw0, o0, tol=0.008), None),
                timeout=3.0,
            ),
            DualPhase("arm0_descend", (ArmGoal(at0, yaw0, o0, tol=0.01), None), timeout=2.0),
            DualPhase("arm0_close", (ArmGoal(at0, yaw0, c0, tol=0.05), None), dwell=0.6),
            DualPhase(
                "arm0_lift",
                (ArmGoal(at0 + [0, 0, 0.12], yaw0, c0, tol=0.03), None),
                on_enter=remember(0),
            ),
            DualPhase(
                "arm0_carry",
                (
                    ArmGoal(arm0_carry, yaw0, c0, tol=0.02),
                    ArmGoal(lambda: self.memo["ready1"], y1, o1, 0.05),
                ),
                on_enter=lambda: (remember(0)(), self.memo.update(ready1=arm1_ready())),
                timeout=5.0,
            ),
            # arm1 goes for the end of the bar as it is when each move starts (a person picks a
            # spot and reaches for it rather than chasing every tremor of the other hand)
            DualPhase(
                "arm1_above",
                (None, ArmGoal(lambda: self.memo["above1"], y1, o1, tol=0.02)),
                dwell=0.2,
                on_enter=lambda: self.memo.update(above1=arm1_at(0.10)()),
                timeout=4.0,
            ),
            *arm1_line_up("arm1_align"),
            DualPhase(
                "arm1_close",
                (None, ArmGoal(lambda: self.memo["grip1"], y1, c1, tol=0.05)),
                dwell=0.6,
                on_enter=lambda: self.memo.update(grip1=arm1_at(0.0)()),
            ),
            DualPhase(
                "arm0_release",
                (ArmGoal(arm0_carry, yaw0, r0, tol=0.05), None),
                dwell=0.4,
                on_enter=remember(1),
            ),
            DualPhase(
                "arm0_up",
                (ArmGoal(lambda: arm0_carry() + [0.0, 0.0, 0.08], yaw0, r0, tol=0.03), None),
                timeout=2.0,
            ),
            DualPhase(
                "arm1_carry",
                (
                    ArmGoal(retreat0, yaw0, o0, tol=0.05),
                    ArmGoal(arm1_place(0.10), y1, c1, tol=0.03),
                ),
                on_enter=remember(1),
                timeout=5.0,
            ),
            DualPhase(
                "arm1_lower",
                (None, ArmGoal(arm1_place(0.005), y1, c1, tol=0.015)),
                dwell=0.2,
                timeout=3.0,
            ),
            DualPhase("arm1_release", (None, ArmGoal(arm1_place(0.005), y1, r1, 0.05)), dwell=0.4),
            DualPhase("arm1_retreat", (None, ArmGoal(arm1_place(0.15), y1, r1, tol=0.05))),
        ]

    def receiver_missed(self) -> bool:
        """Whether arm1's closed fingers are seen off the bar end (its grasp centre more than
        `RECEIVE_ACROSS` across its closing line from it): what a person sees before the
        other hand lets go."""
        p, q = self.env.object_pose("bar")
        d = self.env.tcp_position(1) - bar_point(p, q, GRASP_ALONG)
        yaw = self.memo["yaw1"]
        return abs(float(d[0] * np.cos(yaw) + d[1] * np.sin(yaw))) > RECEIVE_ACROSS

    def _advance(self, ph: DualPhase) -> None:
        """arm0 lets go only once arm1's closed fingers are seen on the bar; otherwise arm1
        opens, lifts to the align height, lines up on the bar end again, lowers and closes
        (at most MAX_REGRIPS times per attempt), arm0 holding."""
        start = self.timer == 0.0 and self.elapsed == 0.0
        if ph.name == "arm0_release" and start and not self.memo.get(ph.name):
            n = self.memo.get("regrips", 0)
            if n < MAX_REGRIPS and self.receiver_missed():
                self.memo["regrips"] = n + 1
                for done in ("arm1_hop", "arm1_descend", "arm1_close"):
                    self.memo.pop(done, None)  # their goals are read again
                close = self.phases[self.index - 1]  # arm1_close
                self.phases[self.index : self.index] = [*self._regrip, close]
                ph = self.phases[self.index]
        super()._advance(ph)

    def needs_retry(self) -> bool:
        """The bar is not in the hand that should carry it: arm0's from its lift to the
        handover, arm1's from the handover to the pad."""
        p, q = self.env.object_pose("bar")
        if self.phase_name in (
            "arm0_carry",
            "arm1_above",
            "arm1_align",
            "arm1_hop",
            "arm1_descend",
        ):
            return not self.holds("bar", 0, bar_point(p, q, -GRASP_ALONG))
        if self.phase_name in ("arm1_carry", "arm1_lower"):
            return not self.holds("bar", 1, bar_point(p, q, GRASP_ALONG))
        return False
