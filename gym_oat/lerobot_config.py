"""The LeRobot plugin for our envs, so that `lerobot-eval` can run a policy in them:

    lerobot-eval --env.discover_packages_path=gym_oat --env.type=oat \
        --env.task=Stack-v0 --policy.path=<checkpoint>/pretrained_model ...

The two-arm tasks the same way (`--env.task=Handover-v0`, `LiftBox-v0`): their action is both
arms' blocks and their state both arms' (`arm0.*`, `arm1.*`), as `collect` records them.

LeRobot then imports `gym_oat` (which aliases `oat_envs/<Task>-v0` as `gym_oat/<Task>-v0`),
builds the env with `gym_kwargs`, reads `info["is_success"]`, `max_episode_steps` and
`render()`, and maps `pixels/<cam>` -> `observation.images.<cam>`, `agent_pos` ->
`observation.state`, `environment_state` -> `observation.environment_state`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_IMAGES, OBS_STATE


@EnvConfig.register_subclass("oat")
@dataclass
class OatEnvConfig(EnvConfig):
    """Our envs for LeRobot, one arm or two (`Handover-v0`, `LiftBox-v0`). `robot` and
    `cameras` (comma-separated) default to the task's env's: `ur5e_2f85` and `front,wrist`
    for one arm, `bimanual_ur5e_2f85` and `front,arm0_wrist,arm1_wrist` for two."""

    task: str | None = "Stack-v0"
    fps: int = 30
    robot: str | None = None
    obs_type: str = "pixels_agent_pos"
    render_mode: str = "rgb_array"
    cameras: str | None = None
    camera_height: int = 96
    camera_width: int = 128
    episode_length: int | None = None  # control steps; None = the task's own time limit
    action_mode: str = "absolute"  # or "relative" (gym_oat.actions): how the policy acts
    state_velocity: bool = False  # agent_pos + finite-difference velocities (gym_oat.state)
    hand_state: bool = True  # False: agent_pos without the hand's joints (gym_oat.state)
    object_relative: bool = False  # agent_pos + objects' positions minus the ee's (gym_oat.state)
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    features_map: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        import gymnasium as gym

        import gym_oat  # noqa: F401  (registers the ids)

        env = gym.make(f"gym_oat/{self.task}", **self.gym_kwargs)
        try:
            spaces = env.observation_space
            self.features = {
                ACTION: PolicyFeature(type=FeatureType.ACTION, shape=env.action_space.shape),
                "agent_pos": PolicyFeature(type=FeatureType.STATE, shape=spaces["agent_pos"].shape),
                "environment_state": PolicyFeature(
                    type=FeatureType.ENV, shape=spaces["environment_state"].shape
                ),
            }
            self.features_map = {
                ACTION: ACTION,
                "agent_pos": OBS_STATE,
                "environment_state": OBS_ENV_STATE,
            }
            if "pixels" in spaces.spaces:
                for cam, space in spaces["pixels"].spaces.items():
                    self.features[f"pixels/{cam}"] = PolicyFeature(
                        type=FeatureType.VISUAL, shape=space.shape
                    )
                    self.features_map[f"pixels/{cam}"] = f"{OBS_IMAGES}.{cam}"
        finally:
            env.close()

    @property
    def gym_kwargs(self) -> dict:
        extra = {} if self.episode_length is None else {"max_episode_steps": self.episode_length}
        if self.robot is not None:
            extra["robot"] = self.robot
        if self.cameras is not None:
            extra["cameras"] = tuple(c.strip() for c in self.cameras.split(",") if c.strip())
        return extra | {
            "action_mode": self.action_mode,
            "state_velocity": self.state_velocity,
            "hand_state": self.hand_state,
            "object_relative": self.object_relative,
            "obs_type": self.obs_type,
            "render_mode": self.render_mode,
            "camera_height": self.camera_height,
            "camera_width": self.camera_width,
        }
