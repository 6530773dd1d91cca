"""Data preparation for training: a std floor for normalisation, and relative-action copies.

LeRobot normalises every state and action feature by (x - mean) / (std + 1e-8) (ACT) or maps
[min, max] to [-1, 1] (Diffusion Policy's default for states and actions). A feature
that barely moves in the demos gets a tiny std: in stack, `cube_b.z` (the bottom cube rests on
the table) has a std of 0.4-0.8 mm, yet a policy pressing on it moves it by up to 14 mm, an
18-sigma input at the moment it has to let go. Flooring the std at `STD_FLOOR` (1 cm, 0.01
in quaternion units, both far below what matters to a grasp) keeps such inputs bounded;
features that vary keep their stats. The same floor widens a feature's [min, max] to at least
2 x `STD_FLOOR` about its centre, for the min-max normalisation.
"""

from __future__ import annotations

import json
from pathlib import Path

STD_FLOOR = 1e-2
FEATURES = ("observation.state", "observation.environment_state")


def floor_std(root: Path, floor: float = STD_FLOOR) -> list[str]:
    """Floor the std of the state features in `root`/meta/stats.json at `floor` and widen their
    [min, max] to at least 2 `floor` about its centre; returns the names changed (either)."""
    path = Path(root) / "meta" / "stats.json"
    stats = json.loads(path.read_text())
    info = json.loads((Path(root) / "meta" / "info.json").read_text())
    changed = []
    for key in FEATURES:
        if key not in stats:
            continue
        names = info["features"][key]["names"]
        std, lo, hi = stats[key]["std"], stats[key]["min"], stats[key]["max"]
        for i, s in enumerate(std):
            narrow = hi[i] - lo[i] < 2 * floor * (1 - 1e-9)  # idempotent despite rounding
            if narrow:
                centre = 0.5 * (hi[i] + lo[i])
                lo[i], hi[i] = centre - floor, centre + floor
            if s < floor:
                std[i] = floor
            if narrow or s < floor:
                changed.append(names[i] if names else f"{key}[{i}]")
    path.write_text(json.dumps(stats, indent=4))
    return changed


def training_copy(
    src: Path,
    dst: Path,
    repo_id: str,
    relative: bool = True,
    velocity: bool = False,
    hand_state: bool = True,
    hand_noise: float = 0.0,
    smooth: int = 0,
    object_relative: bool = False,
) -> Path:
    """A copy of the dataset at `src` for training, written with LeRobot's own create ->
    add_frame -> save_episode -> finalize (stats recomputed; camera features left out):
    - `relative`: the actions are relative (`gym_oat.actions`): the wrist position minus the
      ee position of the frame's own observation.state;
    - observation.state is laid out as `gym_oat.state.policy_state` makes it, the same as
      `gym_oat/<Task>-v0` with the same `hand_state` and `state_velocity=velocity`:
      `hand_state=False` leaves the hand's joints out, `velocity` appends velocities,
      `object_relative` the objects' positions minus the ee's (from
      observation.environment_state);
    - `hand_noise` [rad]: Gaussian noise of this std on the hand's joints in the copy's state
      (with `hand_state`; seeded, so a copy is reproducible; the env at evaluation shows the
      true joints). It hides the small changes that feed the copycat loop (an early close
      command moves the gripper 0.03-0.1 rad) and keeps the large one that says the hand has
      closed (0.45-0.78 rad on the 2F-85);
    - `smooth` (odd, frames): the wrist target (position and rotation 6D, not the hand) is a
      centred moving average over this many frames of the episode (`smooth_wrist`): what the
      operator meant, without the detector's frame-to-frame jitter, which no policy can
      predict from the state."""
    import numpy as np
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from gym_oat.actions import to_relative
    from gym_oat.state import ee_position_index, hand_state_names, policy_state, policy_state_names

    source = LeRobotDataset(repo_id, root=src)
    meta = source.meta
    state_names = list(meta.features["observation.state"]["names"])
    index = ee_position_index(state_names)
    defaults = {"timestamp", "frame_index", "episode_index", "index", "task_index"}
    features = {  # cameras stay behind: the copy is for a state-based policy
        k: dict(v)
        for k, v in meta.features.items()
        if k not in defaults and v["dtype"] not in ("video", "image")
    }
    hand = None if hand_state else hand_state_names(meta.robot_type)
    if hand_noise and not hand_state:
        raise ValueError("hand_noise needs hand_state: there is no hand state to noise")
    noisy = [state_names.index(n) for n in hand_state_names(meta.robot_type)] if hand_noise else []
    rng = np.random.default_rng(0)
    env_key = "observation.environment_state"
    env_names = list(meta.features[env_key]["names"]) if object_relative else None
    names = policy_state_names(state_names, hand, velocity, env_names)
    features["observation.state"] |= {"shape": (len(names),), "names": names}
    out = LeRobotDataset.create(
        repo_id,
        fps=meta.fps,
        features=features,
        root=dst,
        robot_type=meta.robot_type,
        use_videos=False,
    )
    data = source.hf_dataset.with_format("numpy")
    columns = {k: np.asarray(data[k]) for k in features}
    episode = np.asarray(data["episode_index"])
    task_index = np.asarray(data["task_index"])
    tasks = meta.tasks
    for e in np.unique(episode):
        rows = np.flatnonzero(episode == e)  # in frame order
        states = columns["observation.state"][rows]
        actions = columns["action"][rows]
        if smooth:
            actions = smooth_wrist(actions, smooth)
        if relative:
            actions = to_relative(actions, states, index)
        if noisy:  # after the relative actions (they read the ee, never the hand)
            states = states.copy()
            states[:, noisy] += rng.normal(0.0, hand_noise, (len(rows), len(noisy)))
        env_states = columns[env_key][rows] if object_relative else None
        states = policy_state(
            states, state_names, 1.0 / meta.fps, hand, velocity, env_states, env_names
        )
        for j, i in enumerate(rows):
            frame = {
                k: np.asarray(columns[k][i]).reshape(features[k]["shape"])
                for k in features
                if k not in ("action", "observation.state")
            }
            frame["action"] = actions[j]
            frame["observation.state"] = states[j]
            frame["task"] = tasks.index[int(task_index[i])]
            out.add_frame(frame)
        out.save_episode()
    out.finalize()
    return Path(dst)


def smooth_wrist(actions, window: int):
    """(T, 9 + n) actions with columns 0-8 (wrist position, rotation 6D) replaced by their
    centred moving average over `window` frames (odd); near the episode's ends the window
    shrinks symmetrically, so the first and last targets are kept and nothing is shifted in
    time. The hand columns are returned as they are."""
    import numpy as np

    if window < 1 or window % 2 == 0:
        raise ValueError(f"smoothing window must be an odd number of frames, got {window}")
    a = np.array(actions, dtype=np.float64, copy=True)
    wrist = a[:, :9]
    c = np.vstack([np.zeros((1, 9)), np.cumsum(wrist, axis=0)])
    t = np.arange(len(a))
    half = np.minimum(window // 2, np.minimum(t, len(a) - 1 - t))
    a[:, :9] = (c[t + half + 1] - c[t - half]) / (2 * half + 1)[:, None]
    return a.astype(np.asarray(actions).dtype)
