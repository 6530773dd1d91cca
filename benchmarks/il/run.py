"""One imitation-learning run, end to end, offline on the CPU, with LeRobot's own tools:

    collect (N demos) ─▶ lerobot-edit-dataset remove_feature (state-only copy)
        ─▶ prepare (optional data fixes, see benchmarks/il/prepare.py) ─▶ lerobot-train
        ─▶ lerobot-eval in gym_oat/<Task>-v0 (obs_type=state, seeds disjoint from the demos')
        ─▶ benchmarks/results/il/<name>.json

    uv run python -m benchmarks.il.run --task stack --demos 50    (make il TASK=stack DEMOS=50)

The demos are recorded once per (task, source) into `--work` and reused by later runs
(`--dataset.episodes` picks the first N), so a data-efficiency sweep records only once. The
training seeds are the seeds `collect` logged for the episodes it kept; the eval seeds start at
`--eval-seed` and must not overlap them (refused otherwise, unless `--fit-check`, which
evaluates on the training seeds on purpose to see whether the policy can fit its data at all).

`--source expert` records the task's scripted expert driving the env (`collect --interface
expert`, the clean-data control); the policy's state leaves out the hand's own joints
unless `--hand-state` (`gym_oat.state`: they are a lagged copy of the hand command, and a
policy that sees them copies them); `--state-velocity` trains and evaluates on the state plus its
finite-difference velocities (`gym_oat.state`); `--from-run NAME:STEP` evaluates checkpoint
STEP of an earlier (or stopped) run, and `--resume NAME --steps N` trains run NAME on to N
steps in all (LeRobot's `--resume`) and evaluates that checkpoint.
`benchmarks.il.closedloop_check` steps a checkpoint on one of its demo's seeds beside the demo,
to see where a rollout leaves it.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from benchmarks.il.prepare import STD_FLOOR, floor_std, training_copy
from oat_envs.tasks import TASKS

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / "benchmarks" / "results" / "il"
BIN = Path(sys.executable).parent
# the single-arm tasks by their command-line name -> gym_oat's task id ("stack" -> "Stack-v0")
TASK_IDS = {e.slug: f"{e.name}-v0" for e in TASKS.with_arms(1).values()}
# Who demonstrates, as `collect` records it without a person: the synthetic operator through
# the OAT pipeline, or the task's scripted expert driving the env directly (the clean control).
SOURCES = {
    "synthetic": ["--interface", "oat", "--source", "synthetic"],
    "expert": ["--interface", "expert"],
    # the same operator model on the simulated keyboard / SpaceMouse (`collect bench`'s)
    "keyboard": ["--interface", "keyboard", "--source", "synthetic"],
    "spacemouse": ["--interface", "spacemouse", "--source", "synthetic"],
}
# A state-based policy never sees the cameras: record the smallest one to save render time
# (they are dropped before training). An image-based one sees the env's two cameras.
RECORD_CAMERAS = ["--cameras", "front", "--camera-size", "32x32"]
PIXEL_CAMERAS = "front,wrist"
HUMAN = ("human.landmarks_2d", "human.landmarks_3d", "human.wrist_pose", "human.valid")
# Dropped from the training copy: the cameras (state-based only) and the human signal (never a
# policy input; every extra column costs per-sample decode time).
DROPPED = ("observation.images.front", "observation.images.wrist", *HUMAN)
LOG_FREQ = 100  # lerobot-train steps between logged losses
STOPPED_AFTER_S = 300  # a training whose log is older than this is taken as stopped (--resume)
EVAL_SEED = 100_000  # far above any seed `collect` uses for a few hundred attempts

# The recipe that trains on this CPU (see benchmarks/README.md for why each setting).
POLICY_ARGS = {
    "act": {
        "dim_model": 128,  # every measured run used this size (benchmarks/README.md)
        "n_heads": 8,
        "dim_feedforward": 512,
        "n_encoder_layers": 2,
        "n_decoder_layers": 1,
        # round 4 (benchmarks/README.md): without the hand's joints the chunk must span the
        # grasp's close -> lift (27 frames in the expert demos), or the policy never lifts
        "chunk_size": 40,
        # n_action_steps: the whole chunk by default (set from chunk_size below). It is an
        # inference setting only (ACT's loss does not read it); round 10 (benchmarks/README.md)
        # evaluated the same checkpoints with 20 / 40 / 60 / 80 of chunk 80 run: PickPlace 38 /
        # 74 / 84 / 86 %, Stack 38 / 50 / 58 % (40 / 60 / 80): every re-plan from a state that
        # does not show the grasp dwell costs.
        "use_vae": False,  # 3/4 of a state-only update (step_cost); the demos are unimodal
        "optimizer_lr": 3e-4,
        "pretrained_backbone_weights": None,
    },
    "diffusion": {
        # sized for the CPU (round 10): horizon 64 with down_dims 128/256/512 cost 2.55 s per
        # step at batch 64 here, this 0.5-0.7 s; most of the horizon run before re-planning
        # (round 10: re-planning after half of each chunk cost ACT 12-22 points);
        # 24 + n_obs_steps 2 + LeRobot's drop_n_last_frames 7 = horizon + 1
        "horizon": 32,
        "n_action_steps": 24,
        "n_obs_steps": 2,
        "down_dims": [64, 128, 256],
        "noise_scheduler_type": "DDIM",  # few denoising steps at inference: DDIM, not DDPM
        "num_inference_steps": 10,
        "optimizer_lr": 1e-4,
    },
}


def _arg(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list):
        return "[" + ",".join(str(v) for v in value) + "]"
    return str(value)


def _value(text: str) -> object:
    """A `--policy-arg` / `--eval-arg` value as the JSON records it: a number, bool, null or
    list where it reads as one (`80`, `true`, `3e-4`, `[128,256]`), else the text."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


#: LeRobot's scheduler behind `--lr-schedule cosine` (its `--scheduler.type`)
COSINE_SCHEDULER = "cosine_annealing_with_warmup"


def lr_schedule_args(schedule: str, policy: str, overrides: dict, steps: int) -> list[str]:
    """lerobot-train arguments for `--lr-schedule`: none for the policy's own preset; for
    "cosine", the preset's optimizer written out (ACT's: AdamW at `optimizer_lr` with
    `optimizer_weight_decay`, LeRobot's default gradient clip) and LeRobot's cosine annealing
    to 0 after a warm-up of 2 % of the steps."""
    if schedule == "constant":
        return []
    if policy != "act":
        raise SystemExit("il: --lr-schedule cosine is wired for ACT's optimizer preset only")
    from lerobot.policies.act.configuration_act import ACTConfig

    default = ACTConfig()
    lr = overrides.get("optimizer_lr", default.optimizer_lr)
    wd = overrides.get("optimizer_weight_decay", default.optimizer_weight_decay)
    return [
        "--use_policy_training_preset=false",
        "--optimizer.type=adamw",
        f"--optimizer.lr={lr}",
        f"--optimizer.weight_decay={wd}",
        f"--scheduler.type={COSINE_SCHEDULER}",
        f"--scheduler.num_warmup_steps={max(1, round(0.02 * steps))}",
    ]


def _run(cmd: list[str], log: Path, env: dict) -> float:
    """Run `cmd`, output to `log`; returns the wall time [s]. Exits with the log's tail on error."""
    t0 = time.perf_counter()
    with log.open("w") as f:
        f.write(" ".join(cmd) + "\n")
        f.flush()
        r = subprocess.run(cmd, cwd=REPO, env=env, stdout=f, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        tail = "\n".join(log.read_text().splitlines()[-15:])
        raise SystemExit(
            f"il: {Path(cmd[0]).name} failed (exit {r.returncode}), see {log}:\n{tail}"
        )
    return wall


def kept_seeds(root: Path) -> list[int]:
    """Seeds of the episodes `collect` kept, in dataset episode order."""
    log = root / "oat_episodes.jsonl"
    rows = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    return [r["seed"] for r in rows if r["kept"]]


@dataclass(frozen=True)
class Recording:
    """Where and how the demos of one (task, operator) are recorded: `collect` into `raw`, and
    LeRobot's `remove_feature` copy of them that the policy trains on (`dataset`); with `pixels`
    (a camera size HxW) both keep the front and wrist cameras at that size."""

    task: str
    source: str
    work: Path
    env: dict
    pixels: str | None = None
    workers: int = 1  # collect --workers (Ray); the same seeds give the same episodes
    success_hold: float | None = None  # collect --success-hold [s]; None: collect's default

    @property
    def _stem(self) -> str:
        stem = f"{self.task}_{self.source}" + (f"_pix{self.pixels}" if self.pixels else "")
        return stem + (f"_hold{self.success_hold:g}" if self.success_hold is not None else "")

    @property
    def raw(self) -> Path:
        return self.work / f"{self._stem}_raw"

    @property
    def dataset(self) -> Path:
        return self.work / f"{self._stem}_{'pixels' if self.pixels else 'state'}"

    def collect(self, n: int, resume: bool) -> None:
        """`n` more episodes into `raw` with `collect` (appended with --resume: the seeds go on)."""
        cmd = [str(BIN / "collect"), "--task", self.task, *SOURCES[self.source]]
        cmd += ["--episodes", str(n)]
        if self.success_hold is not None:
            cmd += ["--success-hold", str(self.success_hold)]
        if self.workers > 1:
            cmd += ["--workers", str(self.workers)]
        cmd += (
            ["--cameras", PIXEL_CAMERAS, "--camera-size", self.pixels]
            if self.pixels
            else RECORD_CAMERAS
        )
        cmd += ["--root", str(self.raw), "--view", "none", "--quiet"]
        if resume:
            cmd.append("--resume")
        _run(cmd, self.work / f"{self.raw.name}.collect.log", self.env)


def _episodes(root: Path) -> int:
    return json.loads((root / "meta" / "info.json").read_text())["total_episodes"]


def record(rec: Recording, demos: int) -> Path:
    """The training dataset of at least `demos` episodes (recorded once, reused by later runs)."""
    raw, state = rec.raw, rec.dataset
    if (state / "meta" / "info.json").is_file():
        if _episodes(state) >= demos:
            return state
        shutil.rmtree(state)
    if (raw / "meta" / "info.json").is_file():
        have = _episodes(raw)
        if have < demos:  # append the missing episodes (collect continues the seeds)
            rec.collect(demos - have, resume=True)
    else:
        rec.collect(demos, resume=False)
    have = _episodes(raw)
    if have < demos:
        raise SystemExit(f"il: collect kept only {have} of {demos} demos in {raw}; see its log")
    # LeRobot's own tool makes the state-only copy (the policy never sees the cameras).
    present = json.loads((raw / "meta" / "info.json").read_text())["features"]
    dropped = [k for k in (HUMAN if rec.pixels else DROPPED) if k in present]
    cmd = [
        str(BIN / "lerobot-edit-dataset"),
        f"--repo_id=local/{raw.name}",
        f"--root={raw}",
        f"--new_repo_id=local/{state.name}",
        f"--new_root={state}",
        "--operation.type=remove_feature",
        f"--operation.feature_names=[{','.join(dropped)}]",
    ]
    _run(cmd, rec.work / f"{state.name}.log", rec.env)
    shutil.copy(raw / "oat_episodes.jsonl", state / "oat_episodes.jsonl")
    return state


def operator_models(root: Path) -> list[dict]:
    """The simulated person's settings (`collect.operators.OperatorModel`) each recording
    session of the dataset at `root` ran with, once each, in session order (from collect's
    `oat_settings.json`; none for a person, a replay or the scripted expert)."""
    from collect.recorder import recording_sessions

    out: list[dict] = []
    for session in recording_sessions(root):
        model = session.get("operator_model")
        if model and model not in out:
            out.append(model)
    return out


def final_loss(train_log: Path) -> float | None:
    losses = re.findall(r"(?<![a-z_])loss:([0-9.]+)", train_log.read_text())
    return float(losses[-1]) if losses else None


def _step(checkpoint_dir: Path) -> int:
    """The training step of a checkpoint folder (`<run>/train/checkpoints/<step or last>`)."""
    state = checkpoint_dir / "training_state" / "training_step.json"
    return int(json.loads(state.read_text())["step"])


def train_segments(run: Path) -> list[dict]:
    """The run's training, one entry per `lerobot-train` process: `from` / `to` step, `start`
    (epoch s), `log` (under the run), and once it finished `wall_s` and `loss`. A run trained
    only once (or by an older recipe) has one, made from `train_start.txt` and
    `train_info.json`; `--resume` appends one per continuation."""
    info_path = run / "train_info.json"
    info = json.loads(info_path.read_text()) if info_path.is_file() else {}
    if "segments" in info:
        return info["segments"]
    first = {"from": 0, "start": float((run / "train_start.txt").read_text()), "log": "train.log"}
    if info:  # finished: it ended at the run's last checkpoint
        first |= {"to": _step(run / "train" / "checkpoints" / "last")}
        first |= {"wall_s": info["train_wall_s"], "loss": info["loss"]}
    return [first]


def _write_segments(run: Path, segments: list[dict]) -> None:
    done = [s for s in segments if "wall_s" in s]
    info = {
        "train_wall_s": round(sum(s["wall_s"] for s in done), 1),
        "loss": done[-1]["loss"] if done else None,
        "segments": segments,
    }
    (run / "train_info.json").write_text(json.dumps(info) + "\n")


def checkpoint_info(run: Path, checkpoint: Path) -> tuple[int, dict]:
    """(training steps, {train_wall_s, loss}) of a checkpoint of the run at `run`: the time
    spent training up to it, summed over the `lerobot-train` processes that made it (the pauses
    between a stop and a `--resume` left out), and the last loss logged by then. A checkpoint
    that ends a finished process takes that process's own record; one saved on the way (or by
    a process still running) its weights' time since the process started."""
    step = _step(checkpoint.parent)
    before = 0.0
    for seg in train_segments(run):
        if step > seg.get("to", step):  # an earlier process: all of its time counts
            before += seg["wall_s"]
            continue
        if step == seg.get("to") and "wall_s" in seg:
            return step, {"train_wall_s": round(before + seg["wall_s"], 1), "loss": seg["loss"]}
        wall, loss = _partial(run, seg, checkpoint, step)
        return step, {"train_wall_s": round(before + wall, 1), "loss": loss}
    raise SystemExit(f"il: {checkpoint}: step {step} is in none of {run}'s trainings")


def _partial(run: Path, seg: dict, checkpoint: Path, step: int) -> tuple[float, float | None]:
    """(seconds from the segment's start to `checkpoint`'s weights, the loss logged by `step`)
    for a checkpoint saved on the way through the training segment `seg`."""
    wall = (checkpoint / "model.safetensors").stat().st_mtime - seg["start"]
    # lerobot-train logs every LOG_FREQ steps (its step counter reads "2K" past 1000)
    losses = re.findall(r"(?<![a-z_])loss:([0-9.]+)", (run / seg["log"]).read_text())
    losses = [float(v) for v in losses[: (step - seg["from"]) // LOG_FREQ]]
    return wall, (losses[-1] if losses else None)


def resumable(run: Path, steps: int) -> tuple[list[dict], int]:
    """(the run's training segments, its last checkpoint's step), or a one-line refusal."""
    last = run / "train" / "checkpoints" / "last"
    if not (last / "pretrained_model" / "train_config.json").is_file():
        raise SystemExit(f"il: --resume: no checkpoint to go on from at {last}")
    segments = train_segments(run)
    now = _step(last)
    if "wall_s" not in segments[-1]:  # still training, or stopped (killed) on the way
        seg = segments[-1]
        if time.time() - (run / seg["log"]).stat().st_mtime < STOPPED_AFTER_S:
            raise SystemExit(f"il: --resume: {run.name} is still training (its log is fresh); wait")
        # stopped: what it trained after its last checkpoint is lost; LeRobot resumes there
        if now <= seg["from"]:  # it saved nothing: none of its time made the checkpoint
            segments.pop()
        else:
            wall, loss = _partial(run, seg, last / "pretrained_model", now)
            seg |= {"to": now, "wall_s": round(wall, 1), "loss": loss, "stopped": True}
    if steps <= now:
        raise SystemExit(f"il: --resume: {run.name} has trained {now} steps; ask --steps > {now}")
    return segments, now


def resume_training(run: Path, steps: int, save_freq: int | None, env: dict) -> None:
    """Train the run at `run` on from its last checkpoint to `steps` with LeRobot's own
    `lerobot-train --resume=true` (its optimiser, scheduler and data order go on), and record
    the continuation as a segment of the run's training."""
    segments, now = resumable(run, steps)
    last = run / "train" / "checkpoints" / "last"
    seg = {"from": now, "to": steps, "start": round(time.time(), 1)}
    seg["log"] = f"train_resume_{steps}.log"
    _write_segments(run, [*segments, seg])
    cmd = [
        str(BIN / "lerobot-train"),
        f"--config_path={last / 'pretrained_model' / 'train_config.json'}",
        "--resume=true",
        f"--steps={steps}",
        *([f"--save_freq={save_freq}"] if save_freq else []),
    ]
    seg["wall_s"] = round(_run(cmd, run / seg["log"], env), 1)
    seg["loss"] = final_loss(run / seg["log"])
    _write_segments(run, [*segments, seg])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--task", choices=sorted(TASK_IDS), default="stack")
    p.add_argument("--robot", default="ur5e_2f85")
    p.add_argument("--source", choices=SOURCES, default="synthetic", help="who demonstrates")
    p.add_argument("--demos", type=int, default=50, help="demonstrations to train on")
    p.add_argument(
        "--obs",
        choices=("state", "pixels"),
        default="state",
        help="what the policy sees: the state (agent_pos + environment_state), or the state "
        "and the front + wrist cameras (the image-based recipe: the recorded dataset as it "
        "is, absolute actions, the hand's joints in; ACT's ResNet-18 from scratch, offline)",
    )
    p.add_argument(
        "--camera-size",
        default="96x128",
        metavar="HxW",
        help="with --obs pixels: the cameras' size, recorded and in eval (the env's default)",
    )
    p.add_argument(
        "--actions",
        choices=("absolute", "relative"),
        default="absolute",
        help="train on the recorded absolute wrist positions or on offsets from the current "
        "ee position (gym_oat.actions; eval then runs with --env.action_mode=relative); "
        "absolute by default (held-out stack success 14 %% vs 4 %% at 2000 steps, 30 %% vs "
        "24 %% at 3000: benchmarks/README.md)",
    )
    p.add_argument(
        "--state-velocity",
        action="store_true",
        help="train on observation.state + its finite-difference velocities (gym_oat.state; "
        "eval then runs with --env.state_velocity=true)",
    )
    p.add_argument(
        "--object-relative",
        action="store_true",
        help="train on observation.state + each object's position minus the ee's "
        "(gym_oat.state: the few mm that decide a grasp as an input of their own; eval then "
        "runs with --env.object_relative=true)",
    )
    p.add_argument(
        "--hand-state",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="let the policy see the hand's own joints in observation.state (gym_oat.state; "
        "off by default with --obs state: the policy copies them and closes on nothing, "
        "benchmarks/README.md; on with --obs pixels)",
    )
    p.add_argument(
        "--hand-noise",
        type=float,
        default=0.0,
        metavar="STD",
        help="with --hand-state: train on the hand's joints plus Gaussian noise of this std "
        "[rad] (benchmarks.il.prepare; the env shows the true joints)",
    )
    p.add_argument(
        "--smooth-actions",
        type=int,
        default=0,
        metavar="FRAMES",
        help="train on wrist targets averaged over this many frames (odd; centred, per "
        "episode; benchmarks.il.prepare.smooth_wrist): the operator's intent without the "
        "detector's frame-to-frame jitter; 0 = as recorded",
    )
    p.add_argument("--policy", choices=sorted(POLICY_ARGS), default="act")
    p.add_argument("--steps", type=int, default=4000, help="lerobot-train steps")
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument(
        "--save-freq",
        type=int,
        default=None,
        help="also checkpoint every this many steps (default: only at the end)",
    )
    p.add_argument("--num-workers", type=int, default=2, help="lerobot-train data loader workers")
    p.add_argument(
        "--success-hold",
        type=float,
        default=None,
        metavar="S",
        help="record with `collect --success-hold S`: each demo ends S seconds into its success "
        "(default: collect's 1/3 s); longer keeps more of the release and what follows it",
    )
    p.add_argument(
        "--collect-workers",
        type=int,
        default=1,
        metavar="N",
        help="record the demos with `collect --workers N` (Ray; needs the distributed extra)",
    )
    p.add_argument(
        "--policy-arg",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a policy setting (repeatable), e.g. chunk_size=30",
    )
    p.add_argument(
        "--lr-schedule",
        choices=("constant", "cosine"),
        default="constant",
        help="the learning rate over training: the policy's own preset (ACT: constant), or "
        "cosine annealing from it to 0 after a 2 %% warm-up (LeRobot's "
        "cosine_annealing_with_warmup, the preset's AdamW otherwise unchanged)",
    )
    p.add_argument(
        "--eval-arg",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="policy setting for evaluation only, e.g. temporal_ensemble_coeff=0.01",
    )
    p.add_argument(
        "--from-run",
        default=None,
        metavar="NAME[:STEP]",
        help="skip training: evaluate the policy of the earlier run NAME (under --work/runs); "
        "NAME:STEP takes its checkpoint at STEP (of a run still training, or stopped)",
    )
    p.add_argument(
        "--resume",
        default=None,
        metavar="NAME",
        help="train the earlier run NAME (under --work/runs) on from its last checkpoint to "
        "--steps in all (LeRobot's own lerobot-train --resume; its training time adds up "
        "without the pause), then evaluate that checkpoint as --from-run NAME:STEPS does",
    )
    p.add_argument("--eval-episodes", type=int, default=50)
    p.add_argument("--eval-seed", type=int, default=EVAL_SEED, help="first eval seed")
    p.add_argument(
        "--eval-steps",
        type=int,
        default=None,
        help="episode length in eval [control steps] (default: the task's own time limit)",
    )
    p.add_argument("--eval-batch", type=int, default=1, help="envs stepped together in eval")
    p.add_argument(
        "--fit-check",
        action="store_true",
        help="evaluate on the training seeds (a diagnostic: can the policy fit its data?)",
    )
    p.add_argument("--work", type=Path, default=REPO / "outputs" / "il", help="scratch folder")
    p.add_argument("--name", default=None, help="result name (default from the settings)")
    p.add_argument("--results", type=Path, default=RESULTS, help="folder for the JSON")
    a = p.parse_args(argv)
    pixels = a.obs == "pixels"
    if pixels and (
        a.actions == "relative" or a.hand_state is False or a.state_velocity or a.object_relative
    ):
        raise SystemExit(
            "il: --obs pixels trains on the recorded dataset as it is: absolute actions, the "
            "hand's joints in, no velocities or offsets (drop --actions relative / "
            "--no-hand-state / --state-velocity / --object-relative)"
        )
    if pixels and not re.fullmatch(r"\d+x\d+", a.camera_size):
        raise SystemExit(f"il: --camera-size wants HxW, e.g. 96x128, got {a.camera_size!r}")
    a.hand_state = pixels if a.hand_state is None else a.hand_state
    if a.hand_noise < 0 or (a.hand_noise and not a.hand_state):
        raise SystemExit("il: --hand-noise wants a std >= 0 and --hand-state")
    if a.smooth_actions < 0 or (a.smooth_actions and a.smooth_actions % 2 == 0):
        raise SystemExit(
            f"il: --smooth-actions wants an odd number of frames, got {a.smooth_actions}"
        )
    if a.smooth_actions and pixels:
        raise SystemExit(
            "il: --smooth-actions makes a state-only training copy; not with --obs pixels"
        )
    if a.demos < 1 or a.steps < 1 or a.eval_episodes < 1:
        raise SystemExit("il: --demos, --steps and --eval-episodes must be at least 1")
    if a.robot != "ur5e_2f85":
        raise SystemExit("il: collect records the synthetic operator for ur5e_2f85 only here")
    if a.resume is not None:
        if a.from_run is not None or ":" in a.resume:
            raise SystemExit("il: --resume NAME goes on from NAME's last checkpoint; no --from-run")
        a.from_run = f"{a.resume}:{a.steps}"  # what gets evaluated once it is trained
    overrides = dict(POLICY_ARGS[a.policy])
    for kv in a.policy_arg:
        if "=" not in kv:
            raise SystemExit(f"il: --policy-arg wants KEY=VALUE, got {kv!r}")
        k, v = kv.split("=", 1)
        overrides[k] = _value(v)
    if "chunk_size" in overrides and "n_action_steps" not in overrides:
        overrides["n_action_steps"] = overrides["chunk_size"]  # run the whole chunk
    eval_overrides = {}
    for kv in a.eval_arg:
        if "=" not in kv:
            raise SystemExit(f"il: --eval-arg wants KEY=VALUE, got {kv!r}")
        k, v = kv.split("=", 1)
        eval_overrides[k] = _value(v)

    env = {
        **os.environ,
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
        "HF_HUB_OFFLINE": "1",
        "HF_DATASETS_OFFLINE": "1",
        "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1"),
    }
    # With PYTHONDONTWRITEBYTECODE set (this machine sets it), every lerobot-train/-eval
    # process and each of their data-loader and env workers compiles torch, pandas and lerobot
    # from source: ~30 s of CPU per process. Let the first one write the bytecode.
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    a.work.mkdir(parents=True, exist_ok=True)
    if a.from_run is not None:  # the state and actions the policy was trained with
        src_recipe = a.work / "runs" / a.from_run.partition(":")[0] / "recipe.json"
        if not src_recipe.is_file():
            raise SystemExit(f"il: --from-run {a.from_run}: no run at {src_recipe.parent}")
        trained_with = json.loads(src_recipe.read_text())
        a.actions = trained_with["actions"]
        a.state_velocity = trained_with["state_velocity"]
        a.hand_state = trained_with["hand_state"]
        a.object_relative = trained_with.get("object_relative", False)
        a.hand_noise = trained_with.get("hand_noise", 0.0)
        a.smooth_actions = trained_with.get("smooth_actions", 0)
        a.success_hold = trained_with.get("success_hold", None)
        a.obs = trained_with.get("obs", "state")
        a.camera_size = trained_with.get("camera_size", a.camera_size)
        pixels = a.obs == "pixels"
    # What the training copy changes in the recording (state layout, noise, smoothing): it
    # names the copy (with "_rel" for relative actions) and, with the cameras, the run.
    layout_tag = "_vel" if a.state_velocity else ""
    layout_tag += "" if a.hand_state else "_nohand"
    layout_tag += "_objrel" if a.object_relative else ""
    layout_tag += f"_hn{a.hand_noise:g}" if a.hand_noise else ""
    layout_tag += f"_sm{a.smooth_actions}" if a.smooth_actions else ""
    vel = layout_tag + (f"_pixels{a.camera_size}" if pixels else "")
    name = (
        a.name or f"{a.task}_{a.source}_{a.policy}_{a.actions}{vel}_{a.demos}demos_{a.steps}steps"
    )
    if a.fit_check:
        name += "_fitcheck"
    run_dir = a.work / "runs" / name
    if a.from_run is not None and name == a.from_run.partition(":")[0]:
        flag = f"--resume {a.resume}" if a.resume else f"--from-run {a.from_run}"
        raise SystemExit(f"il: {flag} would overwrite that run; give a --name")
    if a.resume is not None:
        resumable(a.work / "runs" / a.resume, a.steps)  # refused before anything runs
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    layout = {
        "task": a.task,
        "actions": a.actions,
        "state_velocity": a.state_velocity,
        "hand_state": a.hand_state,
        "object_relative": a.object_relative,
        "hand_noise": a.hand_noise,
        "smooth_actions": a.smooth_actions,
        "success_hold": a.success_hold,
        "obs": a.obs,
        **({"camera_size": a.camera_size} if pixels else {}),
    }
    (run_dir / "recipe.json").write_text(json.dumps(layout) + "\n")

    recording = Recording(
        a.task,
        a.source,
        a.work,
        env,
        a.camera_size if pixels else None,
        a.collect_workers,
        a.success_hold,
    )
    dataset = record(recording, a.demos)
    relative = a.actions == "relative"
    if relative or layout_tag:
        copy = dataset.with_name(dataset.name + ("_rel" if relative else "") + layout_tag)
        have = (
            json.loads((copy / "meta" / "info.json").read_text())["total_episodes"]
            if (copy / "meta" / "info.json").is_file()
            else 0
        )
        if have < a.demos:  # none yet, or made from fewer demos than this run needs
            if copy.exists():
                shutil.rmtree(copy)
            training_copy(
                dataset,
                copy,
                f"local/{copy.name}",
                relative,
                a.state_velocity,
                a.hand_state,
                a.hand_noise,
                a.smooth_actions,
                a.object_relative,
            )
            shutil.copy(dataset / "oat_episodes.jsonl", copy / "oat_episodes.jsonl")
        dataset = copy
    floored = floor_std(dataset)  # idempotent
    print(
        f"il: {dataset.name}: std floored (and [min, max] widened) at {STD_FLOOR} for {floored}",
        file=sys.stderr,
    )
    train_seeds = kept_seeds(dataset)[: a.demos]
    episodes = list(range(a.demos))

    # lerobot-eval seeds rollout i with `--seed` + i (batch by batch, in order).
    first = train_seeds[0] if a.fit_check else a.eval_seed
    n_eval = min(a.eval_episodes, len(train_seeds)) if a.fit_check else a.eval_episodes
    eval_seeds = list(range(first, first + n_eval))
    if a.fit_check:
        if eval_seeds != train_seeds[:n_eval]:  # the seeds must be the demos' own
            raise SystemExit("il: --fit-check: the training seeds are not consecutive")
    elif set(eval_seeds) & set(train_seeds):
        raise SystemExit(
            f"il: eval seeds {first}..{first + n_eval - 1} overlap the training seeds; "
            f"choose --eval-seed above {max(train_seeds)}"
        )

    train = [
        str(BIN / "lerobot-train"),
        f"--dataset.repo_id=local/{dataset.name}",
        f"--dataset.root={dataset}",
        f"--dataset.episodes=[{','.join(map(str, episodes))}]",
        f"--policy.type={a.policy}",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        *(f"--policy.{k}={_arg(v)}" for k, v in overrides.items()),
        f"--steps={a.steps}",
        f"--batch_size={a.batch_size}",
        f"--num_workers={a.num_workers}",
        f"--save_freq={a.save_freq or a.steps}",
        f"--log_freq={LOG_FREQ}",
        "--wandb.enable=false",
        f"--output_dir={run_dir / 'train'}",
        *lr_schedule_args(a.lr_schedule, a.policy, overrides, a.steps),
    ]
    steps = a.steps
    if a.from_run is None:
        start = round(time.time(), 1)
        (run_dir / "train_start.txt").write_text(f"{start}\n")
        train_wall = _run(train, run_dir / "train.log", env)
        seg = {"from": 0, "to": a.steps, "start": start, "log": "train.log"}
        seg |= {"wall_s": round(train_wall, 1), "loss": final_loss(run_dir / "train.log")}
        _write_segments(run_dir, [seg])
        train_info = {"train_wall_s": seg["wall_s"], "loss": seg["loss"]}
        checkpoint = run_dir / "train" / "checkpoints" / "last" / "pretrained_model"
    else:  # evaluate another run's policy (other inference settings, an earlier checkpoint)
        if a.resume:  # ... once it has trained on to --steps
            resume_training(a.work / "runs" / a.resume, a.steps, a.save_freq, env)
        src_name, _, at = a.from_run.partition(":")
        src = a.work / "runs" / src_name
        folder = f"{int(at):06d}" if at else "last"
        checkpoint = src / "train" / "checkpoints" / folder / "pretrained_model"
        if not checkpoint.is_dir():
            raise SystemExit(f"il: --from-run {a.from_run}: no checkpoint at {checkpoint}")
        steps, train_info = checkpoint_info(src, checkpoint)
        # the JSON describes the policy that was trained, not this command's defaults
        trained = json.loads((checkpoint / "train_config.json").read_text())
        a.batch_size = int(trained["batch_size"])
        scheduler = trained.get("scheduler") or {}
        cosine = scheduler.get("type") == COSINE_SCHEDULER
        a.lr_schedule = "cosine" if cosine else "constant"
        config = json.loads((checkpoint / "config.json").read_text())
        keys = set(overrides) | {"use_vae", "temporal_ensemble_coeff"}
        overrides = {k: config[k] for k in sorted(keys) if k in config}
    evaluate = [
        str(BIN / "lerobot-eval"),
        f"--policy.path={checkpoint}",
        "--policy.device=cpu",
        *(f"--policy.{k}={_arg(v)}" for k, v in eval_overrides.items()),
        "--env.discover_packages_path=gym_oat",
        "--env.type=oat",
        f"--env.task={TASK_IDS[a.task]}",
        f"--env.robot={a.robot}",
        *(
            [
                "--env.obs_type=pixels_agent_pos",
                f"--env.cameras={PIXEL_CAMERAS}",
                f"--env.camera_height={a.camera_size.split('x')[0]}",
                f"--env.camera_width={a.camera_size.split('x')[1]}",
            ]
            if pixels
            else ["--env.obs_type=state"]
        ),
        f"--env.action_mode={a.actions}",
        f"--env.state_velocity={str(a.state_velocity).lower()}",
        f"--env.hand_state={str(a.hand_state).lower()}",
        f"--env.object_relative={str(a.object_relative).lower()}",
        f"--eval.n_episodes={n_eval}",
        f"--eval.batch_size={a.eval_batch}",
        *([f"--env.episode_length={a.eval_steps}"] if a.eval_steps else []),
        f"--seed={first}",
        f"--output_dir={run_dir / 'eval'}",
    ]
    eval_wall = _run(evaluate, run_dir / "eval.log", env)
    info = json.loads((run_dir / "eval" / "eval_info.json").read_text())
    successes = [bool(s) for t in info["per_task"] for s in t["metrics"]["successes"]]
    # lerobot-eval seeds rollout i with `--seed` + i (batch by batch, in order).
    if len(successes) != len(eval_seeds):
        raise SystemExit(f"il: lerobot-eval ran {len(successes)} episodes, not {len(eval_seeds)}")

    result = {
        "task": a.task,
        "robot": a.robot,
        "policy": a.policy,
        "obs": a.obs,
        **({"cameras": PIXEL_CAMERAS, "camera_size": a.camera_size} if pixels else {}),
        "actions": a.actions,
        "state_velocity": a.state_velocity,
        "hand_state": a.hand_state,
        "object_relative": a.object_relative,
        "hand_noise": a.hand_noise,
        "smooth_actions": a.smooth_actions,
        "source": a.source,
        # which person made the demos: the operator model changes between rounds
        "operator_models": operator_models(recording.raw),
        "success_hold_s": a.success_hold,
        "demos": a.demos,
        "train_seeds": train_seeds,
        "eval_seeds": eval_seeds,
        "eval_on": "training seeds (fit check)" if a.fit_check else "held-out seeds",
        "train_steps": steps,
        "batch_size": a.batch_size,
        "train_wall_s": train_info["train_wall_s"],
        "final_loss": train_info["loss"],
        "eval_episodes": len(eval_seeds),
        "eval_steps": a.eval_steps or "task time limit",
        "eval_wall_s": round(eval_wall, 1),
        "pc_success": float(info["overall"]["pc_success"]),
        "successes": successes,
        "policy_args": {k: overrides[k] for k in sorted(overrides)},
        "lr_schedule": a.lr_schedule,
        "eval_policy_args": eval_overrides,
        "date": time.strftime("%Y-%m-%d"),
        "cpus": os.cpu_count(),
        "command": "uv run python -m benchmarks.il.run " + " ".join(argv or sys.argv[1:]),
    }
    a.results.mkdir(parents=True, exist_ok=True)
    out = a.results / f"{name}.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    wall = train_info["train_wall_s"]
    print(
        f"il: {a.task} {a.policy} {a.demos} demos, {steps} steps ({wall:.0f} s): "
        f"{result['pc_success']:.0f} % of {len(eval_seeds)} episodes -> {out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
