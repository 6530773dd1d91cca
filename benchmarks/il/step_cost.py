"""The CPU cost of one ACT training update (LeRobot's ACTPolicy, state-only inputs of the stack
dataset's shapes), for sizing the model before a long `lerobot-train`:

    OMP_NUM_THREADS=1 uv run python -m benchmarks.il.step_cost [--batch 64] [--steps 6]

Prints one row per configuration (interleaved, so that the ratios hold under load). The data
loader's share of a real step is in lerobot-train's own log (`data_s` next to `updt_s`), and

    OMP_NUM_THREADS=1 uv run python -m benchmarks.il.step_cost --dataset ROOT [--chunks 20,40,80]

prints what LeRobot's reader costs per sample of the dataset at ROOT (`LeRobotDataset[i]` with
the action chunk's `delta_timestamps`, as `lerobot-train` asks for it), per chunk size: the
other half of a training step's CPU, done by the data-loader workers.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

CONFIGS = {  # name -> ACTConfig overrides
    "act dim128 vae chunk20": {"use_vae": True, "chunk_size": 20},
    "act dim128 no-vae chunk20": {"use_vae": False, "chunk_size": 20},
    "act dim128 no-vae chunk10": {"use_vae": False, "chunk_size": 10},
}
STATE, ENV, ACTION = 15, 14, 10  # ur5e_2f85 stack: agent_pos, environment_state, action


def _policy(overrides: dict):
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy

    cfg = ACTConfig(
        dim_model=128,
        n_heads=8,
        dim_feedforward=512,
        n_encoder_layers=2,
        n_decoder_layers=1,
        n_action_steps=min(10, overrides["chunk_size"]),
        pretrained_backbone_weights=None,
        device="cpu",
        input_features={
            "observation.state": PolicyFeature(FeatureType.STATE, (STATE,)),
            "observation.environment_state": PolicyFeature(FeatureType.ENV, (ENV,)),
        },
        output_features={"action": PolicyFeature(FeatureType.ACTION, (ACTION,))},
        **overrides,
    )
    return ACTPolicy(cfg), cfg


def loader_cost(root: Path, chunks: list[int], samples: int, rounds: int, batch: int) -> int:
    """Print the CPU ms per sample of LeRobot's reader on the dataset at `root`, per chunk."""
    import numpy as np
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    if not (root / "meta" / "info.json").is_file():
        raise SystemExit(f"step_cost: no LeRobot dataset at {root} (no meta/info.json)")
    info = json.loads((root / "meta" / "info.json").read_text())
    fps = info["fps"]
    readers = {
        c: LeRobotDataset(
            "local/step_cost",
            root=root,
            delta_timestamps={"action": [i / fps for i in range(c)]},
            video_backend="pyav",
        )
        for c in chunks
    }
    n = len(next(iter(readers.values())))
    rng = np.random.default_rng(0)
    times: dict[int, list[float]] = {c: [] for c in chunks}
    for _ in range(rounds):  # interleaved: the same random frames for every chunk size
        idx = [int(i) for i in rng.integers(0, n, samples)]
        for c, ds in readers.items():
            t0 = time.process_time()
            for i in idx:
                ds[i]
            times[c].append((time.process_time() - t0) / samples)
    columns = len(info["features"])
    print(f"| chunk ({n} frames, {columns} columns) | CPU ms / sample | x {batch} (a batch) [s] |")
    print("| ---: | ---: | ---: |")
    for c, t in times.items():
        print(f"| {c} | {1e3 * min(t):.2f} | {batch * min(t):.3f} |")
    return 0


def main(argv: list[str] | None = None) -> int:
    import torch

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--steps", type=int, default=6, help="timed updates per configuration")
    p.add_argument("--rounds", type=int, default=2, help="interleaved rounds")
    p.add_argument(
        "--dataset",
        type=Path,
        default=None,
        metavar="ROOT",
        help="time LeRobot's reader on this dataset instead of the model's update",
    )
    p.add_argument("--chunks", default="20,40,80", help="with --dataset: action chunk sizes")
    p.add_argument("--samples", type=int, default=64, help="with --dataset: samples per round")
    a = p.parse_args(argv)
    if a.batch < 1 or a.steps < 1 or a.rounds < 1 or a.samples < 1:
        raise SystemExit("step_cost: --batch, --steps, --rounds and --samples must be >= 1")
    if a.dataset is not None:
        try:
            chunks = [int(c) for c in a.chunks.split(",")]
        except ValueError:
            msg = f"step_cost: --chunks wants sizes like 20,40,80, got {a.chunks!r}"
            raise SystemExit(msg) from None
        return loader_cost(a.dataset, chunks, a.samples, a.rounds, a.batch)
    torch.manual_seed(0)
    models = {}
    for name, over in CONFIGS.items():
        policy, cfg = _policy(over)
        opt = torch.optim.AdamW(policy.parameters(), lr=1e-4)
        c = cfg.chunk_size
        batch = {
            "observation.state": torch.randn(a.batch, STATE),
            "observation.environment_state": torch.randn(a.batch, ENV),
            "action": torch.randn(a.batch, c, ACTION),
            "action_is_pad": torch.zeros(a.batch, c, dtype=torch.bool),
        }
        n_params = sum(x.numel() for x in policy.parameters())
        models[name] = (policy, opt, batch, n_params, [])

    def update(policy, opt, batch) -> None:
        loss, _ = policy.forward(batch)
        opt.zero_grad()
        loss.backward()
        opt.step()

    for policy, opt, batch, _, _ in models.values():  # warm-up
        update(policy, opt, batch)
    for _ in range(a.rounds):
        for policy, opt, batch, _, times in models.values():
            t0 = time.process_time()
            for _ in range(a.steps):
                update(policy, opt, batch)
            times.append((time.process_time() - t0) / a.steps)
    base = min(models["act dim128 vae chunk20"][4])
    print(f"| config (batch {a.batch}) | params | CPU s / update | vs vae chunk20 |")
    print("| --- | ---: | ---: | ---: |")
    for name, (_, _, _, n, times) in models.items():
        t = min(times)
        print(f"| {name} | {n / 1e6:.2f} M | {t:.3f} | {t / base:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
