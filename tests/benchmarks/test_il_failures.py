"""`benchmarks.il.failures` classifies a rollout by the last stage it reached. Checked with
actors whose outcome is known from the task itself: the scripted expert (solves the seed, the
env says so, on every task), the same expert with its hand never closing (reaches cube A,
cannot lift it), and an actor that holds the arm at its start (never reaches)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import gym_oat  # noqa: E402, F401  (registers gym_oat/<Task>-v0)
import oat_envs  # noqa: E402
from benchmarks.il.failures import TASK_STAGES, rollout, stages  # noqa: E402

SEED = 3


class Expert:
    def __init__(self, env, open_hand: bool = False) -> None:
        self.env, self.open_hand = env, open_hand

    def reset(self) -> None:
        self.expert = oat_envs.make_expert(self.env)

    def __call__(self, obs):
        a = np.array(self.expert(obs))
        if self.open_hand:
            a[9:] = self.env.unwrapped.robot.grasp.open_ctrl
        return a


class Still:
    def __init__(self, env) -> None:
        self.env = env

    def reset(self) -> None:
        u = self.env.unwrapped
        pos, rot = u.ee_pose()
        self.action = u.layout.pack(pos, rot, np.asarray(u.robot.grasp.open_ctrl, float))

    def __call__(self, obs):
        return self.action


@pytest.fixture(scope="module")
def env():
    e = gym.make("gym_oat/Stack-v0", obs_type="state", max_episode_steps=240)
    yield e
    e.close()


@pytest.mark.parametrize("task", sorted(TASK_STAGES))
def test_the_expert_reaches_every_stage(task):
    e = gym.make(f"gym_oat/{task}", obs_type="state")
    try:
        missed, fig = rollout(Expert(e), e, SEED)
    finally:
        e.close()
    assert missed == "done" and fig["max_lift_mm"] > 50 and fig["min_reach_mm"] < 30
    assert stages(task)[-1] == "success" and len(stages(task)) >= 4
    # the expert lets go of a placed object; the knife is taken, i.e. still held
    held = task == "TakeKnife-v0"
    assert fig["touching_at_end"] is held and (fig["hand_closed_at_end"] > 0.5) is held
    lateral, height = fig["close_offset_mm"]  # it closes on its grasp point
    assert lateral < 2 and abs(height) < 10  # measured: 0.1 mm and +3 to +5 mm


def test_a_hand_that_never_closes_fails_at_the_grasp(env):
    missed, fig = rollout(Expert(env, open_hand=True), env, SEED)
    assert missed == "grasp" and fig["min_reach_mm"] < 30 and fig["max_lift_mm"] < 20
    assert fig["hand_closed_at_end"] == 0.0 and fig["close_offset_mm"] is None  # never closed


def test_an_arm_that_stays_put_fails_at_the_reach(env):
    missed, fig = rollout(Still(env), env, SEED)
    assert missed == "reach" and fig["min_reach_mm"] > 100
