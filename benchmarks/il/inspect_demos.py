"""What a recorded dataset asks a policy to learn: per-episode plots and the figures that decide
whether the data is learnable as recorded (idle frames, the gripper command, the hold after
a grasp, success-hold tails, absolute vs relative action spread), and where the demos grasp:
at each episode's first close command, the grasp centre (the robot's tcp, from the recorded ee
pose) against the first object's centre (the first pose of `observation.environment_state`:
cube A on Stack), in the grasp frame: across the closing line, along it, and in height [mm].

    uv run python -m benchmarks.il.inspect_demos DATASET_ROOT [--episodes 0,1,2] [--png out.png]

Reads the dataset's parquet files directly (no video decoding); the state layout is the
env's (`observation.state` names ee.x/ee.y/ee.z, `action` [wrist xyz, rotation (6), hand]).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

IDLE_M = 1e-4  # an action step that moves the wrist target less than this is idle [m]
CLOSE_FRACTION = 0.6  # hand command above this fraction of its range counts as closed


def load(root: Path) -> dict[str, np.ndarray]:
    """The tabular columns of the dataset at `root` as arrays (frames in index order)."""
    import pandas as pd

    files = sorted((root / "data").glob("*/*.parquet"))
    if not files:
        raise SystemExit(f"inspect_demos: no data/*/*.parquet under {root}; is it a dataset?")
    cols = ["action", "observation.state", "observation.environment_state", "episode_index"]
    extra = ["next.success", "human.valid"]
    df = pd.concat([pd.read_parquet(f) for f in files]).sort_values("index")
    out = {c: np.stack(df[c].to_numpy()) for c in cols if c != "episode_index"}
    out["episode_index"] = df["episode_index"].to_numpy()
    for c in extra:
        if c in df:
            out[c] = np.asarray(df[c].to_numpy(), dtype=float).reshape(-1)
    return out


def _r(x: object) -> list[float]:
    return [round(float(v), 1) for v in np.ravel(x)]


def grasp_offsets(
    d: dict[str, np.ndarray],
    names: list[str],
    robot: str,
    closed: np.ndarray,
    task: str | None = None,
) -> np.ndarray:
    """(episodes, 3) [mm]: per episode, at its first closed frame, the grasp centre − the first
    object's centre in the grasp frame (y = the closing line: [along x, across y, height z]).
    The grasp frame is the ee frame turned by the robot's grasp rotation for `task` (its env
    name; None: the robot's default, `GraspProfile.rotvec_for`)."""
    import mink

    import oat_envs

    g = oat_envs.ROBOTS[robot].grasp
    r_grasp_ee = mink.SO3.exp(np.asarray(g.rotvec_for(task), float)).as_matrix()
    p_i = [names.index(n) for n in ("ee.x", "ee.y", "ee.z")]
    q_i = [names.index(n) for n in ("ee.qw", "ee.qx", "ee.qy", "ee.qz")]
    s, env, ep = d["observation.state"], d["observation.environment_state"], d["episode_index"]
    out = []
    for e in np.unique(ep):
        k = np.flatnonzero((ep == e) & closed)
        if not len(k):
            continue
        r_ee = mink.SO3(wxyz=s[k[0], q_i]).as_matrix()
        tcp = s[k[0], p_i] + r_ee @ np.asarray(g.tcp_offset, float)
        grasp = r_ee @ r_grasp_ee.T
        out.append(1000 * grasp.T @ (tcp - env[k[0], :3]))
    return np.array(out).reshape(-1, 3)


def summary(
    d: dict[str, np.ndarray], names: list[str], robot: str | None = None, task: str | None = None
) -> dict:
    """Figures that decide learnability (see the module docstring), over all frames."""
    ee = [names.index(n) for n in ("ee.x", "ee.y", "ee.z")]
    a, s, ep = d["action"], d["observation.state"], d["episode_index"]
    first = np.r_[True, ep[1:] != ep[:-1]]
    step = np.r_[0.0, np.linalg.norm(np.diff(a[:, :3], axis=0), axis=1)]
    idle = (step < IDLE_M) & ~first
    hand = a[:, -1]
    lo, hi = np.percentile(hand, 1), np.percentile(hand, 99)
    closed = hand > lo + CLOSE_FRACTION * (hi - lo)
    out = {
        "episodes": int(len(np.unique(ep))),
        "frames": int(len(ep)),
        "abs_action_std_mm": _r(a[:, :3].std(0) * 1000),
        "rel_action_std_mm": _r((a[:, :3] - s[:, ee]).std(0) * 1000),
        "idle_frames_pc": round(100 * float(idle.mean()), 1),
        "hand_percentiles_5_50_95": _r(np.percentile(hand, [5, 50, 95])),
        "hand_between_open_and_closed_pc": round(
            100 * ((hand > lo + 0.25 * (hi - lo)) & (hand < lo + 0.75 * (hi - lo))).mean(), 1
        ),
        "first_frame_hand": _r(np.unique(hand[first])),
    }
    if "human.valid" in d:
        valid = d["human.valid"] > 0.5
        out["hand_lost_frames_pc"] = round(100 * (~valid).mean(), 1)
        out["idle_frames_with_hand_lost_pc"] = round(100 * (~valid[idle]).mean(), 1)
    if "next.success" in d:
        out["success_hold_frames_pc"] = round(100 * (d["next.success"] > 0.5).mean(), 1)
    closes, waits = [], []
    for e in np.unique(ep):
        m = ep == e
        c = closed[m]
        closes.append(int((c[1:] & ~c[:-1]).sum()))
        # frames from the first close command until the wrist target moves up by 1 cm
        k = np.flatnonzero(c)
        if len(k):
            z = a[m, 2]
            up = np.flatnonzero(z[k[0] :] > z[k[0]] + 0.01)
            if len(up):
                waits.append(int(up[0]))
    out["close_commands_per_episode"] = closes
    out["frames_close_to_lift_median"] = float(np.median(waits)) if waits else None
    if robot is not None and "observation.environment_state" in d:
        off = grasp_offsets(d, names, robot, closed, task)
        across, along = np.abs(off[:, 1]), np.abs(off[:, 0])
        out["first_close_across_mm_median_p90"] = _r(np.percentile(across, [50, 90]))
        out["first_close_along_mm_median_p90"] = _r(np.percentile(along, [50, 90]))
        out["first_close_height_mm_median"] = _r(np.median(off[:, 2]))
    return out


def plot(d: dict[str, np.ndarray], names: list[str], episodes: list[int], png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ee = [names.index(n) for n in ("ee.x", "ee.y", "ee.z")]
    fig, axs = plt.subplots(4, len(episodes), figsize=(4.5 * len(episodes), 11), squeeze=False)
    for j, e in enumerate(episodes):
        m = d["episode_index"] == e
        if not m.any():
            raise SystemExit(f"inspect_demos: no episode {e} in the dataset")
        a, s, env = d["action"][m], d["observation.state"][m], d["observation.environment_state"][m]
        t = np.arange(m.sum())
        ax = axs[0, j]
        ax.set_title(f"episode {e}: wrist target (-) / ee (--) [m]")
        for k, c in enumerate("rgb"):
            ax.plot(t, a[:, k], c, lw=1)
            ax.plot(t, s[:, ee[k]], c + "--", lw=1)
        ax = axs[1, j]
        ax.set_title("relative action: target - ee [m] (x r, y g, z b)")
        for k, c in enumerate("rgb"):
            ax.plot(t, a[:, k] - s[:, ee[k]], c, lw=1)
        ax = axs[2, j]
        ax.set_title("hand command (k); idle steps (grey); hand lost (red)")
        ax.plot(t, a[:, -1], "k", lw=1)
        step = np.r_[1.0, np.linalg.norm(np.diff(a[:, :3], axis=0), axis=1)]
        top = float(a[:, -1].max()) or 1.0
        ax.fill_between(t, 0, top * (step < IDLE_M), color="0.8", step="mid")
        if "human.valid" in d:
            ax.fill_between(t, 0, 0.5 * top * (d["human.valid"][m] < 0.5), color="r", step="mid")
        ax = axs[3, j]
        ax.set_title("object 1 (-) / object 2 (--) position [m]")
        for k, c in enumerate("rgb"):
            ax.plot(t, env[:, k], c, lw=1)
            if env.shape[1] >= 10:
                ax.plot(t, env[:, 7 + k], c + "--", lw=1)
        ax.set_xlabel("frame")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=70)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("root", type=Path, help="a LeRobot dataset folder (as written by collect)")
    p.add_argument("--episodes", default="0,1,2", help="episodes to plot (comma-separated)")
    p.add_argument("--png", type=Path, default=None, help="write the plots here")
    a = p.parse_args(argv)
    info_path = a.root / "meta" / "info.json"
    if not info_path.is_file():
        raise SystemExit(f"inspect_demos: {info_path} not found; give a LeRobot dataset folder")
    info = json.loads(info_path.read_text())
    names = info["features"]["observation.state"]["names"]
    import oat_envs

    robot = info.get("robot_type") if info.get("robot_type") in oat_envs.ROBOTS else None
    # the task (for its grasp rotation) from collect's settings where the folder has them (a
    # state-only copy made by lerobot-edit-dataset does not)
    from collect.recorder import recording_sessions

    sessions = recording_sessions(a.root)
    task = oat_envs.TASKS.resolve(sessions[0]["task"]).name if sessions else None
    d = load(a.root)
    print(json.dumps(summary(d, names, robot, task), indent=1))
    if a.png:
        try:
            episodes = [int(e) for e in a.episodes.split(",") if e.strip()]
        except ValueError:
            bad = f"inspect_demos: --episodes wants integers, got {a.episodes!r}"
            raise SystemExit(bad) from None
        plot(d, names, episodes, a.png)
        print(f"inspect_demos: plots of episodes {episodes} -> {a.png}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
