"""`collect repair ROOT`: cut a torn dataset back to its last fully written episode.

What a hard kill (SIGKILL, OOM, power cut) can leave, and what repair does with it:

    <root>/tmpXXXX/<cam>_streaming.mp4   the streaming encoder's episode in progress -> removed
    meta/episodes/.../file-N.parquet    without a footer (writer still open)     -> removed
    data/.../file-N.parquet, videos/.../file-N.mp4 of an episode not in the meta  -> removed
    meta/info.json, stats.json, tasks.parquet torn or counting the lost episode   -> rebuilt
    oat_episodes.jsonl with a half-written last line                              -> cut

The recorder (collect/recorder.py) finalizes the dataset after every kept episode, so each
episode lives in its own parquet/mp4 files, whose footers are written before `collect` reports
the episode kept; repair only ever has to drop whole files of the one unfinished episode.
An episode is kept when its meta row, its data rows and its video frames all read back.
"""

from __future__ import annotations

import json
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

INFO_BACKUP = "oat_info.json"
"""A copy of meta/info.json taken after every finalize: LeRobot writes info.json in place, so a
kill during that write tears it; the schema (features, video info) is then taken from here."""

EPISODES_LOG = "oat_episodes.jsonl"


class RepairError(RuntimeError):
    """The folder is not a LeRobot dataset repair can work on."""


@dataclass
class RepairReport:
    episodes: int  # fully written episodes left in the dataset
    frames: int
    removed: list[str] = field(default_factory=list)  # paths relative to the root
    rewritten: list[str] = field(default_factory=list)

    @property
    def changed(self) -> bool:
        return bool(self.removed or self.rewritten)

    def summary(self, root: Path) -> str:
        what = "nothing to repair" if not self.changed else "repaired"
        details = ""
        if self.removed:
            details += f"; removed {len(self.removed)} partial file(s)"
        if self.rewritten:
            details += f"; rebuilt {', '.join(self.rewritten)}"
        return f"{root}: {what}: {self.episodes} episodes, {self.frames} frames{details}"


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def _parquet_table(path: Path):
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path)
    except (OSError, ValueError, Exception):  # pyarrow raises ArrowInvalid for a missing footer
        return None


def _video_ok(path: Path, to_timestamp: float, fps: int) -> bool:
    from lerobot.datasets.video_utils import get_video_duration_in_s

    if not path.is_file():
        return False
    try:
        return get_video_duration_in_s(path) >= to_timestamp - 1.5 / fps
    except Exception:  # a torn mp4 (no moov atom) does not open
        return False


def _episode_stats(row: dict) -> dict[str, dict[str, np.ndarray]]:
    stats: dict[str, dict[str, np.ndarray]] = {}
    for key, value in row.items():
        if key.startswith("stats/") and value is not None:
            _, feature, stat = key.split("/", 2)
            stats.setdefault(feature, {})[stat] = np.asarray(value)
    return stats


def repair(root: Path) -> RepairReport:
    """Make `root` a loadable dataset holding exactly its fully written episodes.

    Returns what was done; with no fully written episode left, the dataset's files are removed
    (episodes=0). Raises RepairError when `root` is not a LeRobot dataset at all.
    """
    root = Path(root)
    if not root.is_dir():
        raise RepairError(f"{root} is not a directory")
    info = _read_json(root / "meta" / "info.json")
    info_torn = info is None or "features" not in info
    if info_torn:
        info = _read_json(root / INFO_BACKUP)
    if info is None or "features" not in info:
        if not (root / "meta").is_dir() and not (root / INFO_BACKUP).exists():
            raise RepairError(f"{root} holds no LeRobot dataset (no meta/info.json)")
        info = None
    removed: list[str] = []
    rewritten: list[str] = []

    def rm(path: Path) -> None:
        removed.append(str(path.relative_to(root)))
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)

    # 1. the streaming encoder's temporary episode videos, and our own temp files
    for tmp in sorted(root.glob("tmp*")):
        if tmp.is_dir():
            rm(tmp)
    for tmp in sorted(root.rglob("*.tmp")):
        rm(tmp)

    # 2. episode metadata: the longest prefix 0..k-1 whose rows, data and videos read back
    rows: list[dict] = []
    meta_files = sorted((root / "meta" / "episodes").glob("chunk-*/file-*.parquet"))
    good_meta: list[Path] = []
    broken = info is None
    for path in meta_files:
        table = None if broken else _parquet_table(path)
        if table is None:
            broken = True
            rm(path)
            continue
        good_meta.append(path)
        rows.extend(table.to_pylist())
    fps = int(info["fps"]) if info else 30
    video_keys = [k for k, f in (info or {}).get("features", {}).items() if f["dtype"] == "video"]
    data_tables: dict[Path, object] = {}
    kept: list[dict] = []
    for row in rows:
        if row["episode_index"] != len(kept):
            break
        dpath = root / _data_path(info, row)
        if dpath not in data_tables:
            data_tables[dpath] = _parquet_table(dpath) if dpath.is_file() else None
        table = data_tables[dpath]
        if table is None or table.num_rows == 0:
            break
        index = np.asarray(table.column("index"))
        if not np.isin(np.arange(row["dataset_from_index"], row["dataset_to_index"]), index).all():
            break
        videos_ok = all(
            _video_ok(
                root
                / info["video_path"].format(
                    video_key=key,
                    chunk_index=row[f"videos/{key}/chunk_index"],
                    file_index=row[f"videos/{key}/file_index"],
                ),
                row[f"videos/{key}/to_timestamp"],
                fps,
            )
            for key in video_keys
        )
        if not videos_ok:
            break
        kept.append(row)

    if not kept:
        for name in ("meta", "data", "videos", INFO_BACKUP, EPISODES_LOG, "oat_settings.json"):
            if (root / name).exists():
                rm(root / name)
        if not any(root.iterdir()):
            root.rmdir()
        return RepairReport(0, 0, removed, rewritten)

    # 3. drop the meta rows, data files and videos of anything after the last kept episode
    n = len(kept)
    total_frames = int(kept[-1]["dataset_to_index"])
    for path in good_meta:
        table = _parquet_table(path)
        assert table is not None
        mask = np.asarray(table.column("episode_index")) < n
        if not mask.any():
            rm(path)
        elif not mask.all():
            _rewrite_parquet(path, table.filter(mask))
            rewritten.append(str(path.relative_to(root)))
    data_used = {root / _data_path(info, r) for r in kept}
    for path in sorted((root / "data").glob("chunk-*/file-*.parquet")):
        if path not in data_used:
            rm(path)
            continue
        table = data_tables.get(path) or _parquet_table(path)
        mask = np.asarray(table.column("index")) < total_frames
        if not mask.all():
            _rewrite_parquet(path, table.filter(mask))
            rewritten.append(str(path.relative_to(root)))
    for key in video_keys:
        used = {
            root
            / info["video_path"].format(
                video_key=key,
                chunk_index=r[f"videos/{key}/chunk_index"],
                file_index=r[f"videos/{key}/file_index"],
            )
            for r in kept
        }
        # frames past the last kept episode's to_timestamp are never read; whole files are dropped
        for path in sorted((root / "videos" / key).glob("chunk-*/file-*.mp4")):
            if path not in used:
                rm(path)

    # 4. info, tasks and stats consistent with the kept episodes
    tasks = sorted({t for r in kept for t in r["tasks"]})
    new_info = dict(info)
    new_info.update(
        total_episodes=n,
        total_frames=total_frames,
        total_tasks=len(tasks),
        splits={"train": f"0:{n}"},
    )
    if info_torn or new_info != info:
        _write_atomic(root / "meta" / "info.json", json.dumps(new_info, indent=4))
        rewritten.append("meta/info.json")
    _repair_tasks(root, tasks, rewritten)
    _repair_stats(root, kept, info_changed=bool(removed), rewritten=rewritten)
    _repair_log(root, rewritten)
    _write_atomic(root / INFO_BACKUP, json.dumps(new_info, indent=4))
    return RepairReport(n, total_frames, removed, rewritten)


def _data_path(info: dict, row: dict) -> str:
    return info["data_path"].format(
        chunk_index=row["data/chunk_index"], file_index=row["data/file_index"]
    )


def _rewrite_parquet(path: Path, table) -> None:
    import pyarrow.parquet as pq

    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp, compression="snappy")
    tmp.replace(path)


def _repair_tasks(root: Path, tasks: list[str], rewritten: list[str]) -> None:
    import pandas as pd

    path = root / "meta" / "tasks.parquet"
    table = _parquet_table(path) if path.is_file() else None
    if table is not None:
        have = set(table.to_pandas().index if "task" not in table.column_names else [])
        have |= set(table.column("task").to_pylist()) if "task" in table.column_names else set()
        if set(tasks) <= have:
            return
    df = pd.DataFrame({"task_index": range(len(tasks))}, index=pd.Index(tasks, name="task"))
    tmp = path.with_name(path.name + ".tmp")
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_parquet(tmp)
    tmp.replace(path)
    rewritten.append("meta/tasks.parquet")


def _repair_stats(root: Path, kept: list[dict], info_changed: bool, rewritten: list[str]) -> None:
    from lerobot.datasets.compute_stats import aggregate_stats
    from lerobot.datasets.utils import serialize_dict

    path = root / "meta" / "stats.json"
    if _read_json(path) is not None and not info_changed:
        return
    stats = aggregate_stats([_episode_stats(r) for r in kept])
    _write_atomic(path, json.dumps(serialize_dict(stats), indent=4))
    rewritten.append("meta/stats.json")


def _repair_log(root: Path, rewritten: list[str]) -> None:
    path = root / EPISODES_LOG
    if not path.is_file():
        return
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    good = []
    for line in lines:
        if not line.endswith("\n") or _loads(line) is None:
            break
        good.append(line)
    if len(good) != len(lines):
        _write_atomic(path, "".join(good))
        rewritten.append(EPISODES_LOG)


def _loads(line: str) -> dict | None:
    try:
        return json.loads(line)
    except ValueError:
        return None


def main(argv: list[str]) -> int:
    import argparse

    p = argparse.ArgumentParser(
        prog="collect repair",
        description="Cut a dataset torn by a hard kill back to its last fully written episode "
        "(`collect --resume` runs this first).",
    )
    p.add_argument("root", type=Path, help="dataset folder")
    args = p.parse_args(argv)
    try:
        report = repair(args.root)
    except RepairError as e:
        print(f"collect repair: error: {e}", file=sys.stderr)
        return 2
    print(f"collect repair: {report.summary(args.root)}")
    return 0
