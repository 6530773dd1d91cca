"""LeRobot's name for our envs: `lerobot-eval --env.type=oat` imports `gym_oat` and makes
`gym_oat/<Task>-v0`. The ids are `oat_envs/<Task>-v0` (same env, same time limit) with one more
keyword, `action_mode` (`gym_oat.actions`: absolute, as recorded, or relative); the env config
lives in `gym_oat.lerobot_config`."""

from __future__ import annotations

import gymnasium as gym

import oat_envs

for _name, _env_id in oat_envs.ENV_IDS.items():
    _alias = f"gym_oat/{_name}-v0"
    if _alias not in gym.registry:
        _spec = gym.registry[_env_id]
        gym.register(
            id=_alias,
            entry_point="gym_oat.actions:make_env",
            kwargs=dict(_spec.kwargs),
            max_episode_steps=_spec.max_episode_steps,
        )
