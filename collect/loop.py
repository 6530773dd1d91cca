"""The episode loop: one for `collect`, `collect bench` and `benchmarks/bench_loop.py`.

    env.reset(seed) ─▶ interface.reset ─▶ ┌ interface.act(obs) ─Step─▶ env.step(action)
                                          │   success streak, recorder.add_frame(...)
                                          │   on_step(StepView) ─▶ events (save / discard)
                                          └ pace to fps (real time) ─┘ until an end

LeRobot's split (`lerobot/scripts/lerobot_record.py`): `record()` sets up the robot, the
dataset and the keyboard events and loops over episodes; `record_loop()` runs one episode. Here
`run_episode` is the `record_loop`: whoever calls it (`collect.cli.run`, `collect.bench`, the
benchmark) owns the episodes around it. An episode ends when success has held `hold_steps`
control steps ("success"), at the env's time limit ("time limit") or termination
("terminated"), on the operator's save or discard event, or when the hand source ends
("source ended"). The frames of the episode are written to `recorder` as they happen; keeping
or dropping the episode is the caller's decision (from `EpisodeOutcome`).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from collect.interfaces import Interface, Step, StreamEnded

SAVE = "save"
"""Event: end the episode now and keep it if success was reached at some step."""
DISCARD = "discard"
"""Event: end the episode now and drop it (re-record)."""


class FrameSink(Protocol):
    """Where the frames go (`collect.recorder.EpisodeRecorder`)."""

    def add_frame(
        self, obs: dict, action: Any, reward: float, done: bool, success: bool, human: dict
    ) -> None: ...


@dataclass(frozen=True)
class StepView:
    """What the step hook sees after each env step."""

    step: Step  # the interface's step (action, the human signal, clutch state)
    obs: dict  # the observation after the step
    info: dict  # the env's info
    steps: int  # control steps taken so far in this episode
    success: bool  # the task's success at this step
    loop_dt: deque[float]  # wall-clock seconds of the recent loop iterations


StepHook = Callable[[StepView], set[str] | None]
"""Called after every step (live view, keys, progress bar, signals); returns events (`SAVE`,
`DISCARD`) or None; raising (KeyboardInterrupt to quit) ends the episode by that exception."""


@dataclass
class EpisodeOutcome:
    """How an episode went.

    Attributes:
        steps: control steps taken (= frames written).
        reason: "success", "time limit", "terminated", "saved by operator", "discarded by
            operator" or "source ended".
        success: held for hold_steps, or saved by the operator after success at some step.
        success_step: the step at which the held success began (1-based), else None.
        ended: the StreamEnded that stopped the episode, if the source ended.
        timings: per-step seconds of "interface", "env.step", "add_frame" and "loop" (only
            when asked for with `timings=True`).
    """

    steps: int
    reason: str
    success: bool
    success_step: int | None = None
    ended: StreamEnded | None = None
    timings: dict[str, list[float]] = field(default_factory=dict)

    @property
    def discarded(self) -> bool:
        return self.reason == "discarded by operator"


def run_episode(
    env: Any,
    interface: Interface,
    seed: int,
    *,
    hold_steps: int,
    recorder: FrameSink | None = None,
    on_step: StepHook | None = None,
    fps: float | None = None,
    max_steps: int | None = None,
    timings: bool = False,
    loop_dt: deque[float] | None = None,
) -> EpisodeOutcome:
    """Run one episode of `interface` in `env` from `seed` (see the module docstring).

    Args:
        hold_steps: success must hold this many consecutive control steps to end it.
        recorder: gets every frame (observation before the step, action, reward, done,
            success and the human signal of the step); None records nothing.
        on_step: the step hook (`StepHook`).
        fps: pace the loop to this rate [Hz] (a person at the controls); None runs as fast
            as it can.
        max_steps: stop after this many steps ("time limit"), before the env's own limit.
        timings: measure the parts of each step into `EpisodeOutcome.timings`.
        loop_dt: where to append each iteration's wall-clock time [s] (a bounded deque the
            caller keeps across episodes for its status line); a fresh one if None.
    """
    from collect.recorder import step_human_signal

    obs, _ = env.reset(seed=seed)
    interface.reset(env, obs, seed=seed)
    parts: dict[str, list[float]] = (
        {"interface": [], "env.step": [], "add_frame": [], "loop": []} if timings else {}
    )
    loop_dt = deque(maxlen=120) if loop_dt is None else loop_dt
    streak = steps = 0
    success_any = False
    reason = "time limit"
    ended: StreamEnded | None = None
    t_prev = time.perf_counter()
    while True:
        t0 = time.perf_counter()
        try:
            step = interface.act(obs)
        except StreamEnded as e:  # the frames so far stay written; the caller decides
            ended, reason = e, "source ended"
            break
        t1 = time.perf_counter()
        next_obs, reward, terminated, truncated, info = env.step(step.action)
        t2 = time.perf_counter()
        success = bool(info.get("is_success", False))
        streak = streak + 1 if success else 0
        success_any |= success
        done = streak >= hold_steps or terminated or truncated
        if recorder is not None:
            human = step_human_signal(step, env.unwrapped.layout.arm_names)
            recorder.add_frame(obs, step.action, float(reward), done, success, human)
        t3 = time.perf_counter()
        steps += 1
        obs = next_obs
        events = on_step(StepView(step, obs, info, steps, success, loop_dt)) if on_step else None
        events = events or set()
        if fps:
            _sleep_until(t_prev + 1.0 / fps)
        now = time.perf_counter()
        loop_dt.append(now - t_prev)
        t_prev = now
        if timings:
            for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t3 - t0), strict=True):
                parts[key].append(dt)
        if streak >= hold_steps:
            reason = "success"
            break
        if SAVE in events:
            reason = "saved by operator"
            break
        if DISCARD in events:
            reason = "discarded by operator"
            break
        if terminated or truncated:
            reason = "terminated" if terminated else "time limit"
            break
        if max_steps is not None and steps >= max_steps:
            break
    ok = reason == "success" or (reason == "saved by operator" and success_any)
    first = steps - hold_steps + 1 if reason == "success" else None
    return EpisodeOutcome(steps, reason, ok, first, ended, parts)


def _sleep_until(t: float) -> None:
    delay = t - time.perf_counter()
    if delay > 0:
        time.sleep(delay)
