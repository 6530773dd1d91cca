"""Episodes -> a LeRobot v3 dataset, written with lerobot's own `LeRobotDataset`.

    env.step ──obs, action, reward, success──▶ EpisodeRecorder.add_frame ──▶ LeRobotDataset buffer
    HandFrame / WristPose (the human signal) ─┘                               │
                         save_episode() (kept) / discard_episode() (dropped) ─┘
                         finalize() on normal exit, Ctrl-C, SIGTERM and errors

The dataset is always left loadable: `finalize()` is idempotent and called from `close()`,
which the caller runs in a `finally` (or through the context manager).
"""

from __future__ import annotations

import contextlib
import functools
import json
import logging
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from oat_envs.action import rot6_from_matrix
from oat_teleop.types import HandFrame, WristPose

log = logging.getLogger(__name__)

SETTINGS_FILE = "oat_settings.json"
"""OAT settings (intrinsics, mapping, filters, interface, versions) saved beside the dataset."""

# The human signal is stored under `human.*`, not `observation.human.*`: LeRobot turns every
# `observation.*` key into a policy input, and a policy evaluated in simulation has no hand.
HUMAN_KEYS = (
    "human.landmarks_2d",
    "human.landmarks_3d",
    "human.wrist_pose",
    "human.valid",
)
# With several arms each arm's hand has its own keys, `human.<arm>.<key>` (`human.arm0.valid`),
# plus its clutch state `human.<arm>.engaged` (each hand engages on its own).
ARM_HUMAN_KEYS = ("landmarks_2d", "landmarks_3d", "wrist_pose", "valid", "engaged")


def recording_sessions(root: Path) -> list[dict]:
    """The settings of every recording session of the dataset at `root`, oldest first (its
    `oat_settings.json`); [] where there is none or it does not read."""
    try:
        data = json.loads((Path(root) / SETTINGS_FILE).read_text())
    except (OSError, ValueError):
        return []
    sessions = data.get("sessions", []) if isinstance(data, dict) else []
    return sessions if isinstance(sessions, list) else []


def human_keys(arms: tuple[str, ...] = ()) -> tuple[str, ...]:
    """The dataset's human-signal keys: `HUMAN_KEYS` for one arm, else per arm in `arms`."""
    if not arms:
        return HUMAN_KEYS
    return tuple(f"human.{arm}.{k}" for arm in arms for k in ARM_HUMAN_KEYS)


# SVT-AV1 prints a banner per video stream; keep the terminal readable.
os.environ.setdefault("SVT_LOG", "1")


@dataclass(frozen=True)
class VideoEncoding:
    """How the cameras are encoded while recording: LeRobot's own settings (its
    `RGBEncoderConfig` codec, preset and crf, and the `encoder_threads` of its streaming encoder;
    None = LeRobot's default, which these defaults keep). Their cost per frame, size and quality
    beside h264's: `benchmarks/bench_encoding.py` (benchmarks/README.md, issue 13)."""

    vcodec: str = "libsvtav1"
    preset: int | str | None = None
    crf: int | None = None
    threads: int | None = None

    def rgb_encoder(self):
        from lerobot.configs.video import RGBEncoderConfig

        opts = {"preset": self.preset, "crf": self.crf}
        return RGBEncoderConfig(self.vcodec, **{k: v for k, v in opts.items() if v is not None})

    def to_dict(self) -> dict:
        return {
            "vcodec": self.vcodec,
            "preset": self.preset,
            "crf": self.crf,
            "threads": self.threads,
        }


@dataclass(frozen=True)
class DatasetSpec:
    """What the dataset holds: derived from the env, never typed in twice."""

    fps: int
    robot_type: str
    task: str
    state_names: tuple[str, ...]
    env_state_names: tuple[str, ...]
    action_names: tuple[str, ...]
    cameras: dict[str, tuple[int, int]]  # name -> (height, width)
    arms: tuple[str, ...] = ()  # several arms: their names, each with its own human signal

    @classmethod
    def from_env(cls, env: Any, fps: int) -> DatasetSpec:
        u = env.unwrapped
        obs_space = env.observation_space
        cams: dict[str, tuple[int, int]] = {}
        if "pixels" in obs_space.spaces:
            for name, space in obs_space["pixels"].spaces.items():
                cams[name] = (int(space.shape[0]), int(space.shape[1]))
        several = len(u.layout.arms) > 1
        return cls(
            fps=fps,
            robot_type=u.bimanual.name if several else u.robot.name,
            task=u.task_description,
            state_names=tuple(u.agent_pos_names),
            env_state_names=tuple(u.environment_state_names),
            action_names=tuple(u.layout.names),
            cameras=cams,
            arms=tuple(u.layout.arm_names) if several else (),
        )

    def features(self) -> dict[str, dict]:
        """LeRobot feature schema `{name: {dtype, shape, names}}` (DESIGN: dataset contract)."""

        def vec(names: tuple[str, ...] | list[str], dtype: str = "float32") -> dict:
            return {"dtype": dtype, "shape": (len(names),), "names": list(names)}

        lm2 = [f"lm{i}_{a}" for i in range(21) for a in ("u", "v")]
        lm3 = [f"lm{i}_{a}" for i in range(21) for a in ("x", "y", "z")]
        pose = ["x", "y", "z"] + [f"r{row}{col}" for col in range(2) for row in range(3)]
        flag = {"dtype": "bool", "shape": (1,), "names": None}
        feats: dict[str, dict] = {
            "observation.state": vec(self.state_names),
            "observation.environment_state": vec(self.env_state_names),
            "action": vec(self.action_names),
            "next.reward": {"dtype": "float32", "shape": (1,), "names": None},
            "next.done": dict(flag),
            "next.success": dict(flag),
        }
        hand = {"landmarks_2d": vec(lm2), "landmarks_3d": vec(lm3), "wrist_pose": vec(pose)}
        if not self.arms:
            feats |= {f"human.{k}": v for k, v in hand.items()} | {"human.valid": dict(flag)}
        for arm in self.arms:
            feats |= {f"human.{arm}.{k}": dict(v) for k, v in hand.items()}
            feats |= {f"human.{arm}.valid": dict(flag), f"human.{arm}.engaged": dict(flag)}
        for cam, (h, w) in self.cameras.items():
            feats[f"observation.images.{cam}"] = {
                "dtype": "video",
                "shape": (h, w, 3),
                "names": ["height", "width", "channels"],
            }
        return feats


def human_signal(frame: HandFrame | None, wrist: WristPose | None) -> dict[str, NDArray]:
    """The human signal that produced an action; zeros and valid=False when there was none."""
    valid = frame is not None and wrist is not None and wrist.valid
    out = {
        "human.landmarks_2d": np.zeros(42, np.float32),
        "human.landmarks_3d": np.zeros(63, np.float32),
        "human.wrist_pose": np.zeros(9, np.float32),
        "human.valid": np.array([valid]),
    }
    if frame is not None:
        out["human.landmarks_2d"] = frame.landmarks_2d.reshape(-1).astype(np.float32)
        out["human.landmarks_3d"] = frame.landmarks_3d.reshape(-1).astype(np.float32)
    if wrist is not None and wrist.valid:
        out["human.wrist_pose"] = np.concatenate(
            [wrist.position, rot6_from_matrix(wrist.rotation)]
        ).astype(np.float32)
    return out


def step_human_signal(step: Any, arm_names: tuple[str, ...] = ()) -> dict[str, NDArray]:
    """The human signal of an interface's `Step` (`collect.interfaces`): `human_signal` of
    its frame and wrist for one arm; with per-arm `step.hands`, `human.<arm>.*` for each arm of
    `arm_names` (the env layout's `arm_names`, in action order) and its clutch state."""
    if not step.hands:
        return human_signal(step.frame, step.wrist)
    if len(step.hands) != len(arm_names):
        raise ValueError(
            f"the step has {len(step.hands)} hands' signals for the arms {list(arm_names)}"
        )
    out: dict[str, NDArray] = {}
    for arm, hand in zip(arm_names, step.hands, strict=True):
        sig = human_signal(hand.frame, hand.wrist)
        out |= {f"human.{arm}.{k.removeprefix('human.')}": v for k, v in sig.items()}
        out[f"human.{arm}.engaged"] = np.array([bool(hand.engaged)])
    return out


def check_root(root: Path, resume: bool) -> None:
    """Fail before any recording starts when `root` cannot be used."""
    root = Path(root)
    if root.exists() and not root.is_dir():
        raise NotADirectoryError(
            f"dataset root {root} is a file, not a folder; choose another --root"
        )
    if root.exists() and not resume:
        raise FileExistsError(
            f"dataset root {root} already exists. Pass --resume to append episodes to it, "
            "or choose another --root / --repo-id."
        )
    from collect.repair import INFO_BACKUP

    if resume and not any((root / p).exists() for p in ("meta/info.json", INFO_BACKUP)):
        raise FileNotFoundError(
            f"--resume given but {root} holds no LeRobot dataset (no meta/info.json); "
            "drop --resume to create a new one."
        )
    parent = root if root.exists() else root.parent
    while not parent.exists():
        parent = parent.parent
    probe = parent / f".oat_write_probe_{os.getpid()}"
    try:
        if not parent.is_dir():
            raise NotADirectoryError(f"{parent} is not a directory")
        probe.mkdir()
        probe.rmdir()
    except OSError as e:
        raise PermissionError(
            f"cannot write under {parent} (for dataset root {root}): {e.strerror or e}; "
            "choose another --root"
        ) from e


@functools.cache
def _glibc():
    """glibc's C library, or None elsewhere (musl, macOS, Windows); looked up once."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return libc if hasattr(libc, "mallopt") and hasattr(libc, "malloc_trim") else None
    except OSError:
        return None


_M_ARENA_MAX = -8  # glibc malloc.h


def limit_malloc_arenas(n: int = 2) -> None:
    """Cap glibc's per-thread malloc arenas. Each episode's finalize + resume starts new video
    encoder and writer threads; with glibc's default (8 arenas per core) every new thread can
    get a fresh arena whose freed pages stay mapped, and a long session's RSS creeps up by
    ~4-18 MB per episode without any Python object leaking (benchmarks/soak.py; the same
    LeRobot finalize/resume loop plateaus after ~7 episodes with 2 arenas)."""
    libc = _glibc()
    if libc is not None:
        libc.mallopt(_M_ARENA_MAX, n)


def release_free_memory() -> None:
    """Give freed heap pages back to the OS (glibc malloc_trim)."""
    libc = _glibc()
    if libc is not None:
        libc.malloc_trim(0)


# What `LeRobotDataset.resume` loads (the episode metadata, ~12 KB per episode) is held in
# memory up to this size instead of memory-mapped from the datasets cache.
_RESUME_IN_MEMORY_MAX = 512 * 2**20  # bytes


@contextlib.contextmanager
def transient_datasets_cache():
    """Hugging Face `datasets` writes an Arrow copy of every parquet file it loads into its
    cache (~/.cache/huggingface/datasets), one new copy per load. The recorder reopens the
    dataset after each kept episode, and each reopen loads all the episode metadata so far:
    a long session would leave a cache that grows with the square of its episodes (~100 KB
    + 12 KB per episode already recorded, per episode). Inside this block loads go to a
    private temporary cache, are read into memory, and the cache is removed on exit."""
    import datasets

    cache, limit = datasets.config.HF_DATASETS_CACHE, datasets.config.IN_MEMORY_MAX_SIZE
    tmp = tempfile.mkdtemp(prefix="oat-datasets-cache-")
    datasets.config.HF_DATASETS_CACHE = Path(tmp)
    datasets.config.IN_MEMORY_MAX_SIZE = max(limit or 0, _RESUME_IN_MEMORY_MAX)
    try:
        yield
    finally:
        datasets.config.HF_DATASETS_CACHE, datasets.config.IN_MEMORY_MAX_SIZE = cache, limit
        shutil.rmtree(tmp, ignore_errors=True)


class EpisodeRecorder:
    """Buffers one episode at a time; keeps or drops it; always leaves a loadable dataset."""

    def __init__(
        self,
        root: Path,
        repo_id: str,
        spec: DatasetSpec,
        resume: bool = False,
        streaming_encoding: bool = True,
        settings: dict | None = None,
        video: VideoEncoding | None = None,
    ) -> None:
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        limit_malloc_arenas()
        self.root = Path(root)
        self.spec = spec
        check_root(self.root, resume)
        self.repo_id = repo_id
        self.streaming_encoding = streaming_encoding
        self.video = video or VideoEncoding()
        self._rgb_encoder = self.video.rgb_encoder()
        self._resume_encoder = None  # the dataset's own encoder, once read (`_reopen`)
        if resume:
            from collect.repair import repair

            report = repair(self.root)  # a hard kill may have torn the last session's episode
            if report.changed:
                log.warning("%s", report.summary(self.root))
            resume = report.episodes > 0  # nothing finished survived: start a new dataset
        if resume:
            self.dataset = self._reopen()
            have = self.dataset.meta.features
            want = spec.features()
            missing = sorted(set(want) - set(have))
            if missing or self.dataset.meta.fps != spec.fps:
                self.dataset.finalize()
                raise ValueError(
                    f"cannot resume {self.root}: it was recorded with other settings "
                    f"(fps {self.dataset.meta.fps} vs {spec.fps}; missing features {missing}). "
                    "Use the same --task/--robot/camera options or a new --root."
                )
        if not resume:
            self.dataset = LeRobotDataset.create(
                repo_id,
                fps=spec.fps,
                features=spec.features(),
                root=self.root,
                robot_type=spec.robot_type,
                use_videos=True,
                video_backend="pyav",
                streaming_encoding=streaming_encoding,
                rgb_encoder=self._rgb_encoder,
                encoder_threads=self.video.threads,
            )
        self.frames_in_episode = 0
        self.episodes_saved = 0
        self._created = not resume
        self._finalized = False
        self._open = True  # False between a kept episode's finalize and the next frame
        self._torn = False  # a save_episode failed part-way
        if settings is not None:
            self.write_settings(settings)

    # ------------------------------------------------------------------ per frame
    def add_frame(
        self,
        obs: dict,
        action: NDArray,
        reward: float,
        done: bool,
        success: bool,
        human: dict[str, NDArray],
    ) -> None:
        frame: dict[str, Any] = {
            "observation.state": np.asarray(obs["agent_pos"], np.float32),
            "observation.environment_state": np.asarray(obs["environment_state"], np.float32),
            "action": np.asarray(action, np.float32),
            "next.reward": np.array([reward], np.float32),
            "next.done": np.array([done]),
            "next.success": np.array([success]),
            "task": self.spec.task,
            **human,
        }
        for cam in self.spec.cameras:
            frame[f"observation.images.{cam}"] = obs["pixels"][cam]
        if not self._open:
            self.dataset = self._reopen()
            self._open = True
        self.dataset.add_frame(frame)
        self.frames_in_episode += 1

    # ------------------------------------------------------------------ per episode
    def save_episode(self) -> None:
        if self.frames_in_episode == 0:
            return
        try:
            self.dataset.save_episode()
        except BaseException:
            self._torn = True  # e.g. ENOSPC half-way: close() cuts the episode off again
            raise
        # Durability: LeRobot keeps the data and episode-metadata parquet writers open (their
        # footers are written on close) and counts the episode in info.json before that; only
        # finalize() makes the files readable. So finalize after every kept episode and reopen
        # with LeRobotDataset.resume() at the next frame (each episode gets its own files).
        self.dataset.finalize()
        self._open = False
        self._backup_info()
        release_free_memory()
        self.frames_in_episode = 0
        self.episodes_saved += 1

    def discard_episode(self) -> None:
        if self.frames_in_episode == 0:
            return
        self.dataset.clear_episode_buffer()
        self.frames_in_episode = 0

    # ------------------------------------------------------------------ lifetime
    def _reopen(self):
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        with transient_datasets_cache():
            return LeRobotDataset.resume(
                self.repo_id,
                root=self.root,
                video_backend="pyav",
                streaming_encoding=self.streaming_encoding,
                rgb_encoder=self._recorded_encoder(),
                encoder_threads=self.video.threads,
            )

    def _recorded_encoder(self):
        """The encoder the dataset's videos were made with: its info.json holds one codec per
        camera (written with the first episode), which readers and `aggregate_datasets` trust,
        so a resumed session encodes alike; this session's `video` settings for a dataset
        with no video yet."""
        if self._resume_encoder is not None:
            return self._resume_encoder
        from lerobot.configs.video import RGBEncoderConfig

        features = json.loads((self.root / "meta" / "info.json").read_text())["features"]
        infos = [f.get("info") or {} for f in features.values() if f.get("dtype") == "video"]
        info = next((i for i in infos if "video.codec" in i), None)
        enc = self._rgb_encoder if info is None else RGBEncoderConfig.from_video_info(info)
        if enc.vcodec != self._rgb_encoder.vcodec:
            log.warning(
                "%s was recorded with %s: appending with it, not %s",
                self.root,
                enc.vcodec,
                self._rgb_encoder.vcodec,
            )
        self._resume_encoder = enc
        return enc

    def _backup_info(self) -> None:
        """Copy meta/info.json (written in place by LeRobot) for `collect repair`."""
        from collect.repair import INFO_BACKUP

        tmp = self.root / (INFO_BACKUP + ".tmp")
        shutil.copyfile(self.root / "meta" / "info.json", tmp)
        tmp.replace(self.root / INFO_BACKUP)

    def write_settings(self, settings: dict, replace_last: bool = False) -> None:
        """Append this session's settings to oat_settings.json; `replace_last` rewrites the
        session's entry instead (settings that changed during it: a self-calibration)."""
        path = self.root / SETTINGS_FILE
        history = []
        if path.is_file():
            history = json.loads(path.read_text()).get("sessions", [])
        stamp = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        if replace_last and history:
            stamp = history.pop()["time"]
        history.append({"time": stamp, **settings})
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"sessions": history}, indent=2, default=_jsonable))
        tmp.replace(path)

    def close(self) -> None:
        """Drop an unfinished episode and finalize; safe to call more than once."""
        if self._finalized:
            return
        self._finalized = True
        try:
            if self._open and not self._torn:
                self.discard_episode()
        finally:
            try:
                self.dataset.finalize()
            finally:
                if self._torn and self.episodes_saved:
                    from collect.repair import repair

                    log.warning("%s", repair(self.root).summary(self.root))
        if self._created and self.episodes_saved == 0:
            log.info("no episode was saved; removing the empty dataset at %s", self.root)
            shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> EpisodeRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    if hasattr(x, "to_dict"):
        return x.to_dict()
    return str(x)


def push_to_hub(repo_id: str, root: Path) -> None:
    """Upload the dataset at `root` with LeRobot's own `push_to_hub`; a failure is one line
    (the local dataset is intact)."""
    try:
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        LeRobotDataset(repo_id, root=root).push_to_hub()
    except Exception as e:  # network, auth, or Hub errors: the local dataset is intact
        raise SystemExit(
            f"--push-to-hub failed ({type(e).__name__}: {e}). The dataset is saved locally at "
            f"{root}; check your network and `huggingface-cli login`, then push it "
            "with LeRobotDataset(repo_id, root=...).push_to_hub()."
        ) from e
