"""The imitation-learning recipe at toy size, run as a user runs it: `python -m benchmarks.il.run`
records 2 demos with `collect`, drops the cameras with `lerobot-edit-dataset`, trains ACT for a
few steps with `lerobot-train`, evaluates 2 episodes with `lerobot-eval`, and writes the JSON."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
KEYS = {
    "task",
    "robot",
    "policy",
    "obs",
    "source",
    "demos",
    "train_seeds",
    "eval_seeds",
    "train_steps",
    "train_wall_s",
    "pc_success",
}


# The toy demos end half a second into their success (`--success-hold 0.5`, collect's default
# 1/3 s), which names their folders.
STEM = "stack_synthetic_hold0.5"


def _il(*args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "benchmarks.il.run", *args]
    return subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory) -> tuple[Path, Path, dict]:
    work = tmp_path_factory.mktemp("il")
    results = work / "results"
    r = _il(
        *("--task", "stack", "--demos", "2", "--steps", "4", "--batch-size", "4"),
        *("--eval-episodes", "2", "--eval-seed", "1"),  # 1 is a training seed: refused
        *("--success-hold", "0.5"),
        *("--policy-arg", "dim_model=32", "--policy-arg", "dim_feedforward=64"),
        *("--work", str(work), "--results", str(results), "--name", "toy"),
    )
    return work, results, {"returncode": r.returncode, "stderr": r.stderr}


# Both share the module fixture's recording: one xdist worker (`make test` runs --dist
# loadgroup), so the demos are recorded once, not once per worker.
@pytest.mark.xdist_group("il_toy_run")
def test_overlapping_eval_seeds_are_refused_after_recording(toy_run):
    work, results, r = toy_run
    assert r["returncode"] != 0
    assert "overlap the training seeds" in r["stderr"].splitlines()[-1]
    assert not results.exists() or not list(results.glob("*.json"))
    # The demos survive the refused run: they are reused by the next one.
    info = json.loads((work / f"{STEM}_state" / "meta" / "info.json").read_text())
    assert info["total_episodes"] >= 2


@pytest.mark.xdist_group("il_toy_run")
def test_toy_run_writes_the_result(toy_run, capsys):
    work, results, _ = toy_run
    r = _il(
        *("--task", "stack", "--demos", "2", "--steps", "4", "--batch-size", "4"),
        *("--eval-episodes", "2", "--eval-steps", "30", "--save-freq", "2"),
        *("--actions", "relative", "--num-workers", "0"),  # no data-loader processes to start
        *("--success-hold", "0.5", "--lr-schedule", "cosine"),
        *("--policy-arg", "dim_model=32", "--policy-arg", "dim_feedforward=64"),
        *("--work", str(work), "--results", str(results), "--name", "toy"),
    )
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads((results / "toy.json").read_text())
    assert set(out) >= KEYS
    # cosine annealing from the recipe's 3e-4 to 0 over the 4 steps after a 1-step warm-up:
    # the learning rate LeRobot's scheduler had reached at the step-2 checkpoint
    assert out["lr_schedule"] == "cosine"
    ckpt = work / "runs" / "toy" / "train" / "checkpoints" / "000002" / "training_state"
    last_lr = json.loads((ckpt / "scheduler_state.json").read_text())["_last_lr"][0]
    assert last_lr == pytest.approx(3e-4 * 0.5 * (1 + np.cos(np.pi * (2 - 1) / (4 - 1))))
    assert out["task"] == "stack" and out["obs"] == "state" and out["policy"] == "act"
    assert out["demos"] == 2 and out["train_steps"] == 4
    # the settings as values (`--policy-arg dim_model=32` is the number), the recipe's beside
    assert (out["policy_args"]["dim_model"], out["policy_args"]["use_vae"]) == (32, False)
    # The training seeds are the ones collect logged for the kept episodes.
    log = work / f"{STEM}_raw" / "oat_episodes.jsonl"
    kept = [json.loads(x)["seed"] for x in log.read_text().splitlines() if json.loads(x)["kept"]]
    assert out["train_seeds"] == kept[:2]
    # ... each of them recorded to half a second (15 frames at 30 fps) into its success
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    raw = LeRobotDataset("local/raw", root=work / f"{STEM}_raw").hf_dataset.with_format("numpy")
    ep, ok = np.asarray(raw["episode_index"]), np.asarray(raw["next.success"]).reshape(-1)
    for e in np.unique(ep):
        tail = ok[ep == e][::-1]  # the episode backwards: its success frames come first
        n_tail = len(tail) if tail.all() else int(np.argmin(tail))
        assert 15 <= n_tail <= 20, f"episode {e}: {n_tail} success frames at its end"
    assert out["success_hold_s"] == 0.5
    # the demos' person: collect's default operator model (the synthetic source's)
    from collect.operators import OperatorModel

    assert out["operator_models"] == [OperatorModel().to_dict()]
    assert len(out["eval_seeds"]) == 2 and not set(out["eval_seeds"]) & set(out["train_seeds"])
    assert 0.0 <= out["pc_success"] <= 100.0 and len(out["successes"]) == 2
    assert out["pc_success"] == 100.0 * sum(out["successes"]) / 2
    # The policy trained on a state-only copy: no camera features left.
    info = json.loads((work / f"{STEM}_state" / "meta" / "info.json").read_text())
    assert not any(k.startswith("observation.images") for k in info["features"])
    assert {"observation.state", "observation.environment_state"} <= set(info["features"])
    # lerobot-eval wrote its own record of the same episodes.
    ev = json.loads((work / "runs" / "toy" / "eval" / "eval_info.json").read_text())
    assert ev["overall"]["n_episodes"] == 2
    assert ev["overall"]["pc_success"] == out["pc_success"]
    # It trained on the relative copy (asked for): same frames, the wrist position minus the
    # ee position of the frame's own state; and the std floor reached its stats.

    rel_root = work / f"{STEM}_state_rel_nohand"
    absolute = LeRobotDataset("local/a", root=work / f"{STEM}_state").hf_dataset
    relative = LeRobotDataset("local/r", root=rel_root).hf_dataset
    assert len(relative) == len(absolute)
    state = np.stack(absolute.with_format("numpy")["observation.state"])
    a_abs = np.stack(absolute.with_format("numpy")["action"])
    a_rel = np.stack(relative.with_format("numpy")["action"])
    names = info["features"]["observation.state"]["names"]
    ee = state[:, [names.index(n) for n in ("ee.x", "ee.y", "ee.z")]]
    np.testing.assert_allclose(a_rel[:, :3], a_abs[:, :3] - ee, atol=1e-6)
    np.testing.assert_array_equal(a_rel[:, 3:], a_abs[:, 3:])
    stats = json.loads((rel_root / "meta" / "stats.json").read_text())
    env_stats = stats["observation.environment_state"]
    assert min(env_stats["std"]) >= 1e-2
    # ... and widened every [min, max] to 2 cm / 0.02 at least (Diffusion's min-max inputs);
    # cube B rests on the table, so its height's range in the recorded data was narrower.
    span = np.subtract(env_stats["max"], env_stats["min"])
    assert span.min() >= 2e-2 * (1 - 1e-6)
    env_names = info["features"]["observation.environment_state"]["names"]
    b_z = np.stack(raw["observation.environment_state"])[:, env_names.index("cube_b.z")]
    assert np.ptp(b_z) < 2e-2
    assert out["actions"] == "relative"
    # ... without the gripper's joints in its state (the default): the same columns less those.
    assert out["hand_state"] is False
    rel_names = json.loads((rel_root / "meta" / "info.json").read_text())["features"][
        "observation.state"
    ]["names"]
    assert rel_names == [x for x in names if not x.startswith("gripper/")]
    cols = [names.index(x) for x in rel_names]
    np.testing.assert_array_equal(
        np.stack(relative.with_format("numpy")["observation.state"]), state[:, cols]
    )

    # benchmarks.il.failures classifies the toy policy's rollout (one row, a known stage) and
    # agrees with the run's own recipe (task, relative actions, no hand state) without being
    # told; run in process (its argument list as a user gives it) to spare a torch start-up.
    from benchmarks.il.failures import main as failures

    run = str(work / "runs" / "toy")
    assert failures([run, "--episodes", "1", "--seed", "200000"]) == 0
    rows = capsys.readouterr().out.splitlines()
    # the recipe's chunk (40) is run whole: n_action_steps follows chunk_size
    assert "Stack-v0, checkpoint last, seeds 200000..200000, 40 actions run per chunk" in rows
    row = [x for x in rows if x.startswith("| 200000 |")]
    assert len(row) == 1 and row[0].split("|")[2].strip() in (
        "reach", "grasp", "carry", "place", "success"
    )  # fmt: skip
    # ... and with --training-seeds on the seeds its demos were recorded with (collect's log)
    assert failures([run, "--episodes", "1", "--training-seeds"]) == 0
    seeds = [
        int(x.split("|")[1])
        for x in capsys.readouterr().out.splitlines()
        if x.startswith("| ") and x[2:3].isdigit()
    ]
    assert seeds == out["train_seeds"][:1]
    # A --from-run that would overwrite its own source is refused before anything runs.
    r = _il("--from-run", "toy", "--name", "toy", "--work", str(work))
    assert r.returncode != 0 and "would overwrite" in r.stderr.strip().splitlines()[-1]
    assert (work / "runs" / "toy" / "train" / "checkpoints" / "000004").is_dir()

    # --resume trains the run on with LeRobot's own resume (step 4 -> 6, in the run's own
    # folder) and evaluates the new checkpoint; its training time is both processes' sum.
    resume = ("--task", "stack", "--demos", "2", "--resume", "toy", "--steps")
    common = ("--eval-episodes", "1", "--eval-steps", "5", "--eval-seed", "200000")
    common += ("--work", str(work), "--results", str(results))
    r = _il(*resume, "4", "--name", "toy_to4", *common)  # nothing to go on to: refused
    assert r.returncode != 0 and "--steps > 4" in r.stderr.strip().splitlines()[-1]
    r = _il(*resume, "6", "--name", "toy_to6", *common)
    assert r.returncode == 0, r.stderr[-3000:]
    on = json.loads((results / "toy_to6.json").read_text())
    ckpts = work / "runs" / "toy" / "train" / "checkpoints"
    assert on["train_steps"] == 6 and (ckpts / "000006").is_dir()
    # evaluated as the run trained (the command asks for neither its layout nor its model)
    assert (on["actions"], on["hand_state"], on["batch_size"]) == ("relative", False, 4)
    assert on["policy_args"]["dim_model"] == 32 and on["eval_seeds"] == [200000]
    assert (
        f"--policy.path={ckpts / '000006'}" in (work / "runs" / "toy_to6" / "eval.log").read_text()
    )
    resumed_log = (work / "runs" / "toy" / "train_resume_6.log").read_text()
    assert "--resume=true" in resumed_log.splitlines()[0]
    # the weights at step 4 are the toy run's own: the resume went on from them
    from safetensors.numpy import load_file

    before, after = (
        load_file(ckpts / s / "pretrained_model" / "model.safetensors")
        for s in ("000004", "000006")
    )
    assert before.keys() == after.keys() and any(
        not np.array_equal(before[k], after[k]) for k in before
    )
    segments = json.loads((work / "runs" / "toy" / "train_info.json").read_text())["segments"]
    assert [(s["from"], s["to"]) for s in segments] == [(0, 4), (4, 6)]
    assert on["train_wall_s"] == pytest.approx(
        out["train_wall_s"] + segments[1]["wall_s"], abs=0.11
    )
    # ... and the checkpoint at 4 still reads as the first process left it (what --from-run
    # toy:4 would report; its evaluation is tested above)
    from benchmarks.il.run import checkpoint_info

    step, at4 = checkpoint_info(work / "runs" / "toy", ckpts / "000004" / "pretrained_model")
    assert (step, at4["train_wall_s"]) == (4, out["train_wall_s"])


def test_bad_arguments_give_one_line(tmp_path):
    r = _il("--demos", "0", "--work", str(tmp_path))
    assert r.returncode != 0
    assert r.stderr.strip().splitlines()[-1].startswith("il: ")


def test_pixel_recipe_trains_and_evaluates_on_the_cameras(tmp_path):
    """`--obs pixels` (the image-based recipe) at toy size: the front + wrist cameras are
    recorded, kept through the copy, seen by the policy in training and by the env in eval."""
    results = tmp_path / "results"
    r = _il(
        *("--obs", "pixels", "--camera-size", "32x32", "--source", "expert"),
        *("--task", "stack", "--demos", "2", "--steps", "2", "--batch-size", "2"),
        *("--eval-episodes", "1", "--eval-steps", "5", "--num-workers", "0"),
        *("--policy-arg", "dim_model=32", "--policy-arg", "dim_feedforward=64"),
        *("--work", str(tmp_path), "--results", str(results), "--name", "pix"),
    )
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads((results / "pix.json").read_text())
    assert (out["obs"], out["actions"], out["hand_state"]) == ("pixels", "absolute", True)
    assert (out["cameras"], out["camera_size"]) == ("front,wrist", "32x32")
    # the dataset the policy trained on: both cameras at the recorded size, no human signal
    copy = tmp_path / "stack_expert_pix32x32_pixels"
    info = json.loads((copy / "meta" / "info.json").read_text())
    for cam in ("front", "wrist"):
        assert info["features"][f"observation.images.{cam}"]["shape"][:2] == [32, 32]
    assert not any(k.startswith("human.") for k in info["features"])
    ckpt = tmp_path / "runs" / "pix" / "train" / "checkpoints" / "last" / "pretrained_model"
    config = json.loads((ckpt / "config.json").read_text())
    assert {"observation.images.front", "observation.images.wrist"} <= set(config["input_features"])
    assert config["pretrained_backbone_weights"] is None  # offline: the backbone from scratch
    ev = (tmp_path / "runs" / "pix" / "eval.log").read_text()
    assert "--env.obs_type=pixels_agent_pos" in ev and "--env.camera_height=32" in ev
    # a pixel run that asks for what the image recipe does not do is one line, before recording
    r = _il("--obs", "pixels", "--actions", "relative", "--work", str(tmp_path / "bad"))
    assert r.returncode != 0 and "--obs pixels" in r.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "bad").exists()
