"""The one episode loop (`collect.loop.run_episode`): its ends, events and frames, checked
against a plain reference loop over the same env, expert and seed (written out here)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import oat_envs  # noqa: E402
from collect.interfaces import Step, StreamEnded  # noqa: E402
from collect.loop import DISCARD, SAVE, run_episode  # noqa: E402

SEED = 3
HOLD = 4


class ExpertInterface:
    """The env's scripted expert as an interface (a real expert, the loop's simplest user);
    `fail_at`: raise StreamEnded on that call, as a source that ends."""

    name = "expert"
    operated_by_person = False

    def __init__(self, fail_at: int | None = None) -> None:
        self.fail_at = fail_at

    def reset(self, env, obs, seed=None) -> None:
        self.expert = oat_envs.make_expert(env)
        self.calls = 0

    def act(self, obs) -> Step:
        self.calls += 1
        if self.calls == self.fail_at:
            raise StreamEnded("the hand source ended")
        return Step(action=self.expert(obs))


class Frames:
    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def add_frame(self, obs, action, reward, done, success, human) -> None:
        self.rows.append((obs["agent_pos"].copy(), np.asarray(action).copy(), done, success, human))


@pytest.fixture(scope="module")
def env():
    e = gym.make("oat_envs/Stack-v0")
    yield e
    e.close()


@pytest.fixture(scope="module")
def reference(env):
    """Per step of a plain loop (no collect code): is_success and the action, to the end."""
    obs, _ = env.reset(seed=SEED)
    expert = oat_envs.make_expert(env)
    successes, actions = [], []
    while True:
        action = expert(obs)
        obs, _, term, trunc, info = env.step(action)
        successes.append(bool(info["is_success"]))
        actions.append(np.asarray(action))
        streak = 0
        for s in successes[::-1]:
            if not s:
                break
            streak += 1
        if streak >= HOLD or term or trunc:
            return successes, actions


def test_success_ends_the_episode_where_the_reference_holds_it(env, reference):
    successes, actions = reference
    frames = Frames()
    out = run_episode(env, ExpertInterface(), SEED, hold_steps=HOLD, recorder=frames)
    assert successes[-1], "the expert should solve this seed"
    first = len(successes) - HOLD + 1  # 1-based step where the held streak began
    assert (out.reason, out.success, out.steps, out.success_step) == (
        "success",
        True,
        len(successes),
        first,
    )
    assert len(frames.rows) == out.steps
    np.testing.assert_allclose(np.stack([r[1] for r in frames.rows]), np.stack(actions))
    assert [r[3] for r in frames.rows] == successes
    assert [r[2] for r in frames.rows] == [False] * (out.steps - 1) + [True]  # done on the last
    # The human signal of a step without a hand: all-zero landmarks, marked invalid.
    assert not frames.rows[0][4]["human.valid"].any()


def test_events_and_a_source_that_ends(env, reference):
    successes, _ = reference

    def discard_at(k):
        return lambda v: {DISCARD} if v.steps == k else None

    out = run_episode(env, ExpertInterface(), SEED, hold_steps=HOLD, on_step=discard_at(7))
    assert (out.reason, out.steps, out.success, out.discarded) == (
        "discarded by operator",
        7,
        False,
        True,
    )
    # Saved by the operator on the step after the first success: a success (reached once).
    k = successes.index(True) + 2
    out = run_episode(
        env,
        ExpertInterface(),
        SEED,
        hold_steps=10_000,
        on_step=lambda v: {SAVE} if v.steps == k else None,
    )
    assert (out.reason, out.steps, out.success, out.success_step) == (
        "saved by operator",
        k,
        True,
        None,
    )
    out = run_episode(env, ExpertInterface(), SEED, hold_steps=HOLD, on_step=discard_at(2))
    assert not out.success
    frames = Frames()
    out = run_episode(env, ExpertInterface(fail_at=6), SEED, hold_steps=HOLD, recorder=frames)
    assert (out.reason, out.steps, out.success) == ("source ended", 5, False)
    assert isinstance(out.ended, StreamEnded) and len(frames.rows) == 5


def test_max_steps_and_timings(env):
    out = run_episode(env, ExpertInterface(), SEED, hold_steps=HOLD, max_steps=9, timings=True)
    assert (out.reason, out.steps) == ("time limit", 9)
    assert set(out.timings) == {"interface", "env.step", "add_frame", "loop"}
    assert all(len(v) == 9 for v in out.timings.values())
    parts = np.array([out.timings[k] for k in ("interface", "env.step", "add_frame")]).sum(0)
    np.testing.assert_allclose(parts, out.timings["loop"], rtol=1e-6, atol=1e-6)
