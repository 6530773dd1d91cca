"""`collect merge OUT ROOT...`: one LeRobot dataset from datasets recorded at several stations.

The datasets must agree on what an episode is: the task, the robot, the rate and the recorded
features (the cameras and their sizes); otherwise the merge is refused with one line naming the
first difference. The data, videos and metadata are merged by LeRobot's own
`lerobot.datasets.aggregate.aggregate_datasets` (what `lerobot-edit-dataset --operation.type
merge` runs), in the order the roots are given. What collect adds is provenance: OUT's
`oat_episodes.jsonl` lists every merged episode with the station (the source folder), the
operator id given at record time (`collect --operator NAME`) and its index in the source, and
the same three columns are added to LeRobot's episode metadata (meta/episodes/*.parquet), which
LeRobot loads with the other per-episode columns (`LeRobotDataset(...).meta.episodes`).

`collect --workers N` merges its per-worker shards through the same function.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from collect.recorder import SETTINGS_FILE, recording_sessions
from collect.repair import EPISODES_LOG

PROVENANCE = ("oat/station", "oat/operator", "oat/source_episode_index")


class MergeError(ValueError):
    """The datasets cannot be merged into one (the message names the difference)."""


def _info(root: Path) -> dict:
    path = root / "meta" / "info.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise MergeError(f"{root} is not a LeRobot dataset (no readable meta/info.json)") from e


def _settings(root: Path) -> dict:
    """The last recording session's settings (oat_settings.json lists every session)."""
    sessions = recording_sessions(root)
    return sessions[-1] if sessions else {}


def _log(root: Path) -> list[dict]:
    path = root / EPISODES_LOG
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _schema(features: dict) -> dict:
    """What must match: names, dtypes and shapes (not the video encoder's details)."""
    return {
        k: (v.get("dtype"), tuple(v.get("shape") or ()), v.get("names"))
        for k, v in features.items()
    }


def check_compatible(roots: list[Path]) -> None:
    """Raise MergeError naming the first difference between roots[0] and another root."""
    if len(roots) < 1:
        raise MergeError("give at least one dataset to merge")
    ref, ref_info, ref_set = roots[0], _info(roots[0]), _settings(roots[0])
    for root in roots[1:]:
        info, settings = _info(root), _settings(root)
        for key, a, b in (
            ("task", ref_set.get("task"), settings.get("task")),
            ("robot", ref_set.get("robot"), settings.get("robot")),
            ("robot_type", ref_info.get("robot_type"), info.get("robot_type")),
            ("fps", ref_info.get("fps"), info.get("fps")),
        ):
            if a != b:
                raise MergeError(f"{root} has {key} {b!r} but {ref} has {a!r}")
        fa, fb = _schema(ref_info["features"]), _schema(info["features"])
        if fa != fb:
            only_a, only_b = sorted(set(fa) - set(fb)), sorted(set(fb) - set(fa))
            if only_a or only_b:
                what = f"features only in {ref}: {only_a}; only in {root}: {only_b}"
            else:
                k = next(k for k in fa if fa[k] != fb[k])
                what = f"feature {k!r} is {fb[k][:2]} in {root} but {fa[k][:2]} in {ref}"
            raise MergeError(f"the datasets record different features ({what})")


def merge(
    out: Path,
    roots: list[Path],
    repo_id: str | None = None,
    stations: list[str] | None = None,
    log_entries: list[list[dict]] | None = None,
) -> int:
    """Merge `roots` (in that order) into a new dataset at `out`; returns the episode count.

    `stations` names each root in the provenance (default: the folder names); `log_entries`
    replaces each root's oat_episodes.jsonl (collect --workers passes its shards' logs)."""
    from lerobot.datasets.aggregate import aggregate_datasets

    out, roots = Path(out), [Path(r) for r in roots]
    if out.exists() and any(out.iterdir()):
        raise MergeError(f"{out} already exists; give a new folder for the merged dataset")
    check_compatible(roots)
    stations = stations or [r.name for r in roots]
    logs = log_entries or [_log(r) for r in roots]
    merged: list[dict] = []
    for root, station, entries in zip(roots, stations, logs, strict=True):
        n = _info(root)["total_episodes"]
        kept = [e for e in entries if e.get("kept")]
        if entries and len(kept) != n:
            raise MergeError(
                f"{root}: oat_episodes.jsonl lists {len(kept)} kept episodes but the dataset "
                f"holds {n}; run `collect repair {root}` first"
            )
        if not entries:  # recorded without collect's log: provenance from the dataset alone
            kept = [{"index": i, "operator": None} for i in range(n)]
        for source_index, e in enumerate(kept):
            merged.append(
                {
                    **e,
                    "index": len(merged),
                    "station": station,
                    "operator": e.get("operator"),
                    "source_root": str(root),
                    "source_episode_index": source_index,
                }
            )
    repo_id = repo_id or f"local/{out.name}"
    names = [_info(r).get("repo_id") or f"local/{r.name}" for r in roots]
    aggregate_datasets(names, repo_id, roots=roots, aggr_root=out)
    _add_provenance(out, merged)
    with (out / EPISODES_LOG).open("w") as f:
        for e in merged:
            f.write(json.dumps(e) + "\n")
    sessions = [{**_settings(r), "station": s} for r, s in zip(roots, stations, strict=True)]
    (out / SETTINGS_FILE).write_text(json.dumps({"sessions": sessions, "merged_from": stations}))
    return len(merged)


def _add_provenance(out: Path, merged: list[dict]) -> None:
    """Station, operator and source index as columns of LeRobot's episode metadata."""
    import pandas as pd

    files = sorted((out / "meta" / "episodes").rglob("*.parquet"))
    for path in files:
        df = pd.read_parquet(path)
        rows = [merged[i] for i in df["episode_index"]]
        df["oat/station"] = [r["station"] for r in rows]
        df["oat/operator"] = [r["operator"] or "" for r in rows]
        df["oat/source_episode_index"] = [r["source_episode_index"] for r in rows]
        tmp = path.with_name(path.name + ".tmp")
        df.to_parquet(tmp, index=False)
        tmp.replace(path)


def main(argv: list[str]) -> int:
    import argparse

    p = argparse.ArgumentParser(
        prog="collect merge",
        description="Merge datasets recorded at several stations (same task, robot, fps and "
        "features) into one LeRobot dataset, keeping each episode's station and operator.",
    )
    p.add_argument("out", type=Path, help="the merged dataset's folder (must not exist)")
    p.add_argument("roots", type=Path, nargs="+", help="the datasets to merge, in this order")
    p.add_argument("--repo-id", default=None, help="the merged dataset's repo id")
    p.add_argument("--push-to-hub", action="store_true", help="push the merged dataset")
    args = p.parse_args(argv)
    try:
        n = merge(args.out, args.roots, repo_id=args.repo_id)
    except MergeError as e:
        print(f"collect merge: error: {e}", file=sys.stderr)
        return 2
    print(f"collect merge: {n} episodes from {len(args.roots)} datasets in {args.out}")
    if args.push_to_hub:
        from collect.recorder import push_to_hub  # lazily: it loads the env stack

        push_to_hub(args.repo_id or f"local/{args.out.name}", args.out)
    return 0
