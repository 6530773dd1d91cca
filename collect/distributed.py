"""`collect --workers N` / `--ray-address ADDR`: synthetic demonstrations in parallel on Ray.

What a run records does not depend on N: it is what one `collect` process would record.

* Episodes are identified by their seed. A run attempts seeds in order from --seed (default 0)
  and keeps the first --episodes successful ones, the same set one process keeps. It goes in
  rounds: a round attempts exactly as many next seeds as episodes are still missing (split into
  contiguous chunks, one Ray task each), so no seed past the last one needed is ever recorded;
  the next round makes up for the failures. --max-attempts bounds the seeds attempted.
* Each chunk is a normal collect run (`collect.cli.run` with an explicit seed list) writing its
  own dataset, a shard, under ROOT.shards/. A shard is durable: collect finalizes it after every
  kept episode.
* A worker that dies (killed, OOM, a node lost) has its task retried by Ray on any worker; the
  retry repairs the shard (`collect repair`), keeps the episodes it finished and attempts only
  the chunk's seeds not yet in its log.
* At the end the shards, in seed order, are merged into ROOT by LeRobot's own
  `aggregate_datasets` (collect/merge.py), and their logs into ROOT/oat_episodes.jsonl, so
  ROOT holds the kept episodes in seed order: the tabular data equal, value for value, to a
  one-process run with the same seeds. The shards are removed after a successful merge.
* A run that stops (a full disk, a chunk's error, Ctrl-C) shuts its workers down, repairs every
  shard (`collect repair`), removes those left empty and says how many fully written
  episodes ROOT.shards/ holds: `collect merge OUT ROOT.shards/seeds-*` makes them one dataset.

A person cannot operate N stations at once: --workers works with the synthetic operator only.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import os
import shutil
import socket
import sys
import tempfile
import time
from pathlib import Path

from collect.repair import EPISODES_LOG

TASK_RETRIES = 3
"""How often Ray re-runs a chunk whose worker died before the run gives up (keeping shards)."""


def _fail(msg: str) -> int:
    print(f"collect: error: {msg}", file=sys.stderr)
    return 2


def check_args(args: argparse.Namespace) -> str | None:
    """The reason this run cannot be distributed, or None."""
    workers = args.workers if args.workers is not None else 1
    if workers < 1:
        return f"--workers must be at least 1, got {workers}"
    if person_operated(args):
        what = f"--interface {args.interface}" if args.interface != "oat" else args.source
        return (
            f"{what} is operated by a person, who can run one station, not --workers "
            f"{workers}: record at each desk with --operator NAME and combine the datasets "
            "with `collect merge OUT ROOT...`"
        )
    if args.source != "auto" and not args.source.startswith("synthetic"):
        return (
            f"--workers needs the synthetic operator, not --source {args.source} (a recorded "
            "stream is one operator's sequence and cannot be split by seed)"
        )
    if args.resume:
        return "--workers does not --resume; record into a new --root and `collect merge` them"
    return None


def person_operated(args: argparse.Namespace) -> bool:
    """What the interface or the source declares (`operated_by_person`), without opening it."""
    if args.interface == "expert":  # the scripted expert: no one at the controls
        return False
    if args.interface != "oat":
        if args.source == "synthetic":  # the simulated operator on the device (no person)
            return False
        from collect.devices import KeyboardDevice, SpaceMouseDevice

        device = {"keyboard": KeyboardDevice, "spacemouse": SpaceMouseDevice}[args.interface]
        return bool(device.operated_by_person)
    if args.source == "auto":  # becomes the synthetic operator under --workers (said so)
        return False
    from oat_teleop.sources import source_kind

    try:
        return source_kind(args.source).operated_by_person
    except ValueError:
        return False  # an unknown source: validate_args names it


def worker_argv(argv: list[str]) -> list[str]:
    """The user's arguments minus what only the driver handles."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        name = a.split("=", 1)[0]
        if name in ("--workers", "--ray-address", "--root", "--seed", "--episodes"):
            skip = "=" not in a
            continue
        if name in ("--max-attempts", "--screenshot", "--record-stream", "--view"):
            skip = "=" not in a
            continue
        if name in ("--push-to-hub", "--resume", "--quiet"):
            continue
        out.append(a)
    return [*out, "--source", "synthetic", "--view", "none", "--quiet"]


def collect_chunk(argv: list[str], seeds: list[int], shard: str, pid_file: str) -> dict:
    """One Ray task: attempt `seeds` into the dataset `shard`, continuing it after a worker loss."""
    from collect import cli
    from collect.repair import RepairError, repair

    Path(pid_file).write_text(str(os.getpid()))
    cli._choose_gl_backend()
    cli._silence_libraries()
    root = Path(shard)
    resumed = root.exists()
    recovered = 0
    if resumed:
        try:
            episodes = repair(root).episodes
        except RepairError:  # killed before the dataset was first written
            episodes = 0
        if episodes == 0:  # nothing finished survived: the chunk starts over
            kept_logged = sum(e["kept"] for e in _log(root))
            if kept_logged == 0:
                shutil.rmtree(root)
        else:
            recovered = _reconcile_log(root, seeds, episodes)
    done = {e["seed"] for e in _log(root)}
    todo = [s for s in seeds if s not in done]
    if todo:
        args = cli.build_parser().parse_args(argv)
        args.root, args.resume = root, root.exists()
        args.episodes = args.max_attempts = len(todo)
        sys.argv = ["collect", *argv]  # what oat_settings.json records as the command
        cli.run(args, seeds=todo)
    entries = [e for e in _log(root) if e["seed"] in set(seeds)]
    kept_before = sum(e["kept"] for e in _log(root) if e["seed"] in done)
    return {
        "shard": shard,
        "entries": entries,
        "resumed": resumed,
        "kept_before": kept_before,
        "recovered": recovered,
    }


def _log(root: Path) -> list[dict]:
    path = root / EPISODES_LOG
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _reconcile_log(root: Path, seeds: list[int], episodes: int) -> int:
    """A kill between an episode's finalize and its log line leaves one episode the log does not
    list: it is the chunk's next seed (seeds run in order). Log it rather than record it twice."""
    entries = _log(root)
    kept = sum(e["kept"] for e in entries)
    if episodes != kept + 1:
        return 0
    done = {e["seed"] for e in entries}
    seed = next(s for s in seeds if s not in done)
    import pandas as pd

    files = sorted((root / "meta" / "episodes").rglob("*.parquet"))
    last = pd.concat([pd.read_parquet(f) for f in files]).iloc[-1]
    entry = {
        "index": len(entries),
        "seed": seed,
        "success": True,
        "kept": True,
        "frames": int(last["length"]),
        "duration_s": None,
        "reason": "success (logged after a worker loss)",
        "extra": {},
        "operator": None,
    }
    with (root / EPISODES_LOG).open("a") as f:
        f.write(json.dumps(entry) + "\n")
    return 1


def chunks(seeds: list[int], workers: int) -> list[list[int]]:
    """Contiguous chunks, two per worker (a fast worker takes another while a slow one ends)."""
    size = max(1, math.ceil(len(seeds) / (2 * workers)))
    return [seeds[i : i + size] for i in range(0, len(seeds), size)]


def main(args: argparse.Namespace, user_argv: list[str]) -> int:
    from collect.cli import dataset_name, dataset_root, validate_args
    from collect.merge import MergeError, merge
    from collect.recorder import check_root

    reason = check_args(args)
    if reason:
        return _fail(reason)
    validate_args(args)
    if args.source == "auto":
        print("collect: --workers: --source auto -> synthetic", file=sys.stderr)
    # Under `uv run`, Ray would start its workers with `uv run` too (its uv hook: the job's
    # working directory shipped to the cluster and synced there), which syncs an environment
    # without the `distributed` extra (no Ray in it). Locally the driver's interpreter is the
    # right one; a cluster's nodes run the environment they were started with, which must have
    # this project (see README). Set RAY_ENABLE_UV_RUN_RUNTIME_ENV=1 to have the hook anyway.
    # (Read when Ray is imported.)
    os.environ.setdefault("RAY_ENABLE_UV_RUN_RUNTIME_ENV", "0")
    try:
        import ray
    except ImportError:
        return _fail(
            "--workers needs Ray: install the extra with `uv sync --extra distributed` "
            "(or `pip install 'oat-teleop[distributed]'`)"
        )
    root = dataset_root(args).absolute()
    repo_id = args.repo_id or f"local/{dataset_name(args)}"
    try:
        check_root(root, False)
    except (ValueError, RuntimeError, OSError) as e:
        return _fail(str(e))
    shards = root.with_name(root.name + ".shards")
    if shards.exists():
        return _fail(
            f"{shards} exists (an unfinished --workers run): merge what it holds with "
            f"`collect merge OUT {shards}/*` or remove it"
        )
    try:
        workers = _start_ray(ray, args)
    except RuntimeError as e:
        return _fail(str(e))
    shards.mkdir(parents=True)
    task = ray.remote(num_cpus=1, max_retries=TASK_RETRIES)(collect_chunk)
    argv = worker_argv(user_argv)
    first = args.seed or 0
    max_attempts = args.max_attempts or 3 * args.episodes
    bar = _bar(args)
    t0 = time.perf_counter()
    results: list[dict] = []
    next_seed, kept = first, 0
    try:
        while kept < args.episodes and next_seed < first + max_attempts:
            n = min(args.episodes - kept, first + max_attempts - next_seed)
            round_seeds = list(range(next_seed, next_seed + n))
            next_seed += n
            refs = {}
            for c in chunks(round_seeds, workers):
                shard = shards / f"seeds-{c[0]:07d}-{c[-1]:07d}"
                pid_file = str(shard) + ".pid"
                refs[task.remote(argv, c, str(shard), pid_file)] = shard
            pending = list(refs)
            while pending:
                _, pending = ray.wait(pending, num_returns=len(pending), timeout=0.5)
                if bar is not None:
                    bar.n = kept + sum(_kept(refs[r]) for r in refs)
                    bar.refresh()
            for r in refs:
                res = ray.get(r)
                results.append(res)
                kept += sum(e["kept"] for e in res["entries"])
                if res["resumed"]:
                    print(
                        f"collect: a worker died in chunk {Path(res['shard']).name}; its "
                        f"{res['kept_before']} finished episode(s) kept, the rest of its seeds "
                        "redone",
                        file=sys.stderr,
                    )
    except (ray.exceptions.RayError, KeyboardInterrupt) as e:
        stopped = e
    else:
        stopped = None
    finally:
        if bar is not None:
            bar.close()
        ray.shutdown()
    if stopped is not None:  # the workers are gone: no shard is being written now
        return _stopped(stopped, shards)
    elapsed = time.perf_counter() - t0
    results.sort(key=lambda r: r["entries"][0]["seed"] if r["entries"] else 1 << 62)
    with_eps = [r for r in results if any(e["kept"] for e in r["entries"])]
    if not with_eps:
        print(f"collect: no episode kept in {len(results)} chunks", file=sys.stderr)
        return 1
    try:
        n = merge(
            root,
            [Path(r["shard"]) for r in with_eps],
            repo_id=repo_id,
            stations=[args.operator or Path(r["shard"]).name for r in with_eps],
            log_entries=[r["entries"] for r in with_eps],
        )
    except MergeError as e:
        return _fail(f"{e}; the shards are kept in {shards}")
    _renumber_log(root, results)
    shutil.rmtree(shards)
    attempts = sum(len(r["entries"]) for r in results)
    print(
        f"collect: kept {n}/{attempts} episodes of {args.task} in {root} with {workers} "
        f"workers in {elapsed:.1f} s ({3600 * n / elapsed:.0f} demos/hour)",
        file=sys.stderr,
    )
    if args.push_to_hub:
        from collect.recorder import push_to_hub

        push_to_hub(repo_id, root)
    return 0 if n >= args.episodes else 1


def _stopped(e: BaseException, shards: Path) -> int:
    """The run stopped (a chunk failed, a full disk, Ctrl-C): every shard cut back to its fully
    written episodes (`collect repair`'s work; a chunk stopped mid-write is as after a kill),
    then one line: why, what is kept, what to do."""
    from collect.cli import _disk_full
    from collect.repair import RepairError, repair

    cause = getattr(e, "cause", None) or e  # a chunk's own exception, not Ray's wrapper
    kept = 0
    for pid_file in shards.glob("seeds-*.pid"):
        pid_file.unlink(missing_ok=True)
    todo = sorted(p for p in shards.glob("seeds-*") if p.is_dir())
    for _ in range(2):  # on a full disk a repair that must rewrite a file can fail; the
        failed: list[tuple[Path, Exception]] = []  # others' removals free space for a retry
        for shard in todo:
            try:
                n = repair(shard).episodes
            except RepairError:  # stopped before its first episode was written
                n = 0
            except (OSError, ValueError) as err:
                failed.append((shard, err))
                continue
            if n == 0:  # nothing finished in it: not a dataset to merge
                shutil.rmtree(shard, ignore_errors=True)
                continue
            first, last = (int(x) for x in shard.name.split("-")[1:3])
            _reconcile_log(shard, list(range(first, last + 1)), n)  # finalized, not logged
            kept += n
        todo = [shard for shard, _ in failed]
    torn = [f"{shard.name} ({err})" for shard, err in failed]
    full = _disk_full(cause)
    what = "disk full" if full else f"{type(cause).__name__}: {cause}".splitlines()[0]
    held = f"{shards} holds {kept} fully written episode" + ("" if kept == 1 else "s")
    if torn:
        held += f" and could not repair {', '.join(torn)} (`collect repair` each)"
    free = "free some space, then " if full else ""
    print(
        f"collect: error: the --workers run stopped ({what}); {held}: {free}"
        f"`collect merge OUT {shards}/seeds-*`",
        file=sys.stderr,
    )
    return 1


def _start_ray(ray, args: argparse.Namespace) -> int:
    """Connect to --ray-address or start a local instance; returns the number of workers."""
    if args.ray_address:
        _probe_address(args.ray_address)
        try:
            with _native_stderr_quiet():
                ray.init(
                    address=args.ray_address, log_to_driver=False, logging_level=logging.WARNING
                )
        except ray.exceptions.AuthenticationError as e:
            raise RuntimeError(
                f"--ray-address {args.ray_address}: the cluster refused this client's token ({e})"
            ) from e
        except Exception as e:  # ConnectionError, a bad address form, a version mismatch
            raise RuntimeError(
                f"--ray-address {args.ray_address}: could not connect ({type(e).__name__}: {e}); "
                "is the cluster up (`ray status` on its head node)?"
            ) from e
        return args.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
    tries = 4  # a loaded machine can miss the raylet's fixed start-up timeouts (15 s, 30 s)
    for attempt in range(1, tries + 1):
        try:
            ray.init(
                num_cpus=args.workers,
                include_dashboard=False,
                log_to_driver=False,
                logging_level=logging.WARNING,
                object_store_memory=80 * 2**20,
            )
            return args.workers
        except Exception as e:
            if attempt == tries:
                raise RuntimeError(
                    f"could not start a local Ray instance in {tries} tries ({e}); "
                    "on a heavily loaded machine try again later"
                ) from e
            print(f"collect: Ray did not start ({e}); trying again", file=sys.stderr)
            ray.shutdown()
    raise AssertionError("unreachable")


@contextlib.contextmanager
def _native_stderr_quiet():
    """Ray's C++ GCS client writes its connect warnings (a refused token, retries) straight to
    file descriptor 2, before any of Ray's log settings apply; while connecting they go to a
    temporary file instead, and the caller reports the outcome in one line."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                yield
            finally:
                sys.stderr.flush()
                os.dup2(saved, 2)
    finally:
        os.close(saved)


RAY_DEFAULT_PORT = 6379
PROBE_TIMEOUT_S = 5.0


def _probe_address(address: str) -> None:
    """Fail at once when nothing listens at --ray-address.

    Ray's own connect retries a dead address for many minutes (20 tries of about 40 s, with two
    warnings each), so a typo or a cluster that is down would look like a hang. A TCP connect to
    the head's port answers in milliseconds. `auto` and `local` are left to Ray (it reads the
    address of the cluster started on this machine, or fails at once when there is none)."""
    if address in ("auto", "local"):
        return
    hostport = address.removeprefix("ray://")
    host, sep, port_text = hostport.rpartition(":")
    if not sep:
        host, port_text = hostport, str(RAY_DEFAULT_PORT)
    host = host.strip("[]")  # [::1]:6379
    try:
        port = int(port_text)
        if not host or not 0 < port < 65536:
            raise ValueError
    except ValueError:
        raise RuntimeError(
            f"--ray-address {address}: not an address; give HOST:PORT of the head node (as "
            "`ray start --head` prints it) or auto"
        ) from None
    try:
        with socket.create_connection((host, port), timeout=PROBE_TIMEOUT_S):
            pass
    except OSError as e:
        raise RuntimeError(
            f"--ray-address {address}: nothing answers at {host}:{port} "
            f"({e.strerror or type(e).__name__}); is the cluster up (`ray status` on its head "
            "node) and the port open from here?"
        ) from None


def _renumber_log(root: Path, results: list[dict]) -> None:
    """ROOT/oat_episodes.jsonl: every attempt (kept or not) in seed order, as one process logs."""
    kept_info = {e["seed"]: e for e in _log(root)}
    entries = sorted((e for r in results for e in r["entries"]), key=lambda e: e["seed"])
    with (root / EPISODES_LOG).open("w") as f:
        for i, e in enumerate(entries):
            f.write(json.dumps({**kept_info.get(e["seed"], e), "index": i}) + "\n")


def _kept(shard: Path) -> int:
    try:
        return sum(e["kept"] for e in _log(shard))
    except (OSError, ValueError):
        return 0


def _bar(args: argparse.Namespace):
    if args.quiet:
        return None
    from tqdm import tqdm

    desc = f"collect {args.task} x{args.workers or 'cluster'}"
    return tqdm(total=args.episodes, desc=desc, unit="ep", dynamic_ncols=True)
