"""Open-loop check of a trained policy on its own training frames: how far the action chunk it
predicts from a recorded frame is from the actions the demonstrator took next (no rollout, so
no compounding; a policy that fails here has not fitted its data).

    uv run python -m benchmarks.il.openloop_check RUN_DIR DATASET_ROOT [--episodes 0,2]

RUN_DIR is a `benchmarks.il.run` run folder (`<work>/runs/<name>`); DATASET_ROOT the dataset it
trained on (the `_rel` copy for relative actions). Prints the mean |error| of the next
`--horizon` actions, every 10th frame: wrist xyz [mm], rotation entries, hand command.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="a benchmarks.il.run run folder")
    p.add_argument("dataset", type=Path, help="the dataset it trained on")
    p.add_argument("--episodes", default="0,2")
    p.add_argument("--horizon", type=int, default=5, help="predicted actions compared")
    a = p.parse_args(argv)
    ck = a.run / "train" / "checkpoints" / "last" / "pretrained_model"
    if not ck.is_dir():
        raise SystemExit(f"openloop_check: no checkpoint at {ck}; give a run folder")
    if not (a.dataset / "meta" / "info.json").is_file():
        raise SystemExit(f"openloop_check: {a.dataset} is not a LeRobot dataset folder")
    import torch
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    from benchmarks.il.inspect_demos import load

    policy = ACTPolicy.from_pretrained(ck)
    policy.eval()
    pre, post = make_pre_post_processors(policy.config, pretrained_path=str(ck))
    d = load(a.dataset)
    h = a.horizon
    for e in [int(x) for x in a.episodes.split(",") if x.strip()]:
        m = d["episode_index"] == e
        if not m.any():
            raise SystemExit(f"openloop_check: no episode {e} in {a.dataset}")
        s, act = d["observation.state"][m], d["action"][m]
        env = d["observation.environment_state"][m]
        errs = []
        for t in range(0, len(act) - h, 10):
            batch = pre(
                {
                    "observation.state": torch.tensor(s[t : t + 1], dtype=torch.float32),
                    "observation.environment_state": torch.tensor(
                        env[t : t + 1], dtype=torch.float32
                    ),
                }
            )
            with torch.no_grad():
                chunk = post(policy.predict_action_chunk(batch))[0].numpy()
            errs.append(np.abs(chunk[:h] - act[t : t + h]).mean(0))
        err = np.array(errs)
        xyz = [round(float(x), 1) for x in err[:, :3].mean(0) * 1000]
        print(
            f"{a.run.name} episode {e}: mean |error| of the next {h} actions: "
            f"xyz {xyz} mm, rotation {err[:, 3:-1].mean():.3f}, hand {err[:, -1].mean():.1f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
