"""`lerobot-eval` survives whatever a policy outputs: LeRobot's own vector env over our env
clips out-of-box actions and fails fast, with the env's message, on NaN (issue 10 item 6)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from lerobot.envs.factory import make_env  # noqa: E402

from gym_oat.lerobot_config import OatEnvConfig  # noqa: E402


def test_lerobot_vector_env_clips_and_rejects_nan() -> None:
    """Async, as `lerobot-eval` runs by default (`eval.use_async_envs=True`): the worker's
    ValueError reaches the caller instead of a hang."""
    cfg = OatEnvConfig(task="Stack-v0", obs_type="state", render_mode="rgb_array")
    envs = make_env(cfg, n_envs=1, use_async_envs=True)
    (vec,) = [v for suite in envs.values() for v in suite.values()]
    try:
        obs, _ = vec.reset(seed=[0])
        space = vec.single_action_space
        wild = np.full((1, space.shape[0]), 50.0)  # every entry far above its bound
        wild[0, 3:9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]  # a valid rotation
        obs, reward, term, trunc, info = vec.step(wild)
        assert np.all(np.isfinite(obs["agent_pos"])) and np.all(np.isfinite(reward))
        nan = wild.copy()
        nan[0, 0] = np.nan
        with pytest.raises(ValueError, match=r"non-finite entries \['wrist_x'\]"):
            vec.step(nan)
    finally:
        vec.close()
