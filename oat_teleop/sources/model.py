"""Find or build MediaPipe's `hand_landmarker.task` model, online or offline.

mediapipe 1.2.x ships no model. Resolution order (first that works wins):

1. an explicit path (the `path` argument / a CLI option), else the `OAT_HAND_MODEL` env var;
   an explicit path that is missing or corrupt is an error, never silently replaced;
2. the user cache, `$XDG_CACHE_HOME/oat_teleop/hand_landmarker.task` (default `~/.cache/...`);
3. the official download, `OFFICIAL_MODEL_URL` (short timeout; skipped when `OAT_OFFLINE=1`);
4. an offline build from the `mediapipe==0.10.14` wheel on PyPI: its `palm_detection_full.tflite`
   and `hand_landmark_full.tflite` stored (ZIP_STORED, data 64-byte aligned) as
   `hand_detector.tflite` and `hand_landmarks_detector.tflite`. The wheel is taken from a local
   folder (`wheel_dirs`, `OAT_MEDIAPIPE_WHEEL_DIR`, the cache's `wheels/`) or fetched with
   `pip download` (pip in this interpreter, else `uv run --with pip`).

Whatever step 3 or 4 produces is written to the cache (atomically), so it is built once.

Set-up step for a fresh checkout: ``uv run python -m oat_teleop.sources.model --build``.
"""

from __future__ import annotations

import argparse
import http.client
import importlib.util
import logging
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import urllib.error
import urllib.request
import zipfile
from collections.abc import Sequence
from pathlib import Path

log = logging.getLogger(__name__)

OFFICIAL_MODEL_URL = (
    "https://storage.googleapis.com/mediapipe-models/hand_landmarker/hand_landmarker/"
    "float16/latest/hand_landmarker.task"
)
MODEL_FILENAME = "hand_landmarker.task"
WHEEL_VERSION = "0.10.14"
# task member name -> path inside the 0.10.14 wheel
WHEEL_MEMBERS = {
    "hand_detector.tflite": "mediapipe/modules/palm_detection/palm_detection_full.tflite",
    "hand_landmarks_detector.tflite": "mediapipe/modules/hand_landmark/hand_landmark_full.tflite",
}
# `variant="lite"`: the same wheel's lite landmark network with the full palm detector (the
# wheel's palm_detection_lite.tflite lacks the NormalizationOptions metadata the Tasks API needs:
# MediaPipe refuses to load it). In tracking mode the palm detector runs only to (re)acquire.
WHEEL_MEMBERS_LITE = {
    "hand_detector.tflite": "mediapipe/modules/palm_detection/palm_detection_full.tflite",
    "hand_landmarks_detector.tflite": "mediapipe/modules/hand_landmark/hand_landmark_lite.tflite",
}
VARIANTS = {
    "full": (MODEL_FILENAME, WHEEL_MEMBERS),
    "lite": ("hand_landmarker_lite.task", WHEEL_MEMBERS_LITE),
}
ALIGNMENT = 64  # bytes; MediaPipe memory-maps the stored members
_FIX_HINT = (
    "Fix: run `uv run python -m oat_teleop.sources.model --build` with access to PyPI, or put "
    f"mediapipe-{WHEEL_VERSION}-*.whl in a folder and set OAT_MEDIAPIPE_WHEEL_DIR to it, or "
    f"download {OFFICIAL_MODEL_URL} yourself and set OAT_HAND_MODEL to its path."
)


class ModelNotFoundError(RuntimeError):
    """No hand model could be found or built; the message lists every attempt."""


def cache_dir() -> Path:
    """The user cache folder, `$XDG_CACHE_HOME/oat_teleop` (default `~/.cache/oat_teleop`)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "oat_teleop"


def validate_model(path: str | os.PathLike) -> Path:
    """Check that `path` is a hand_landmarker.task bundle; ValueError says what is wrong."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"hand model {p} does not exist (or is not a file)")
    try:
        with zipfile.ZipFile(p) as zf:
            names = set(zf.namelist())
            missing = sorted(set(WHEEL_MEMBERS) - names)
            if missing:
                raise ValueError(
                    f"hand model {p} is a zip but lacks {missing} (has {sorted(names)}); "
                    "it is not a hand_landmarker.task bundle"
                )
            for name in WHEEL_MEMBERS:
                with zf.open(name) as f:
                    head = f.read(8)
                if head[4:8] != b"TFL3":
                    raise ValueError(f"hand model {p}: member {name} is not a TFLite flatbuffer")
    except zipfile.BadZipFile as e:
        raise ValueError(
            f"hand model {p} is corrupt (not a zip / .task bundle: {e}); delete it and rebuild"
        ) from e
    return p


def _aligned_extra(offset: int, name: str) -> bytes:
    """A zip 'extra' field that pads a local header at `offset` so its data is aligned."""
    base = offset + 30 + len(name.encode())
    pad = (-(base + 4)) % ALIGNMENT  # 4 bytes for the extra field's own header
    return struct.pack("<HH", 0xD935, pad) + b"\0" * pad  # 0xD935: Android zipalign's id


def build_task(members: dict[str, bytes], out: str | os.PathLike) -> Path:
    """Write `members` as an uncompressed, 64-byte aligned zip at `out` (atomically)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=".tmp-", suffix=".task")
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_STORED) as zf:
            for name, data in members.items():
                info = zipfile.ZipInfo(name, date_time=(2024, 5, 8, 0, 0, 0))
                info.compress_type = zipfile.ZIP_STORED
                info.extra = _aligned_extra(zf.fp.tell(), name)
                zf.writestr(info, data)
        with zipfile.ZipFile(tmp) as zf:  # check the alignment we promise
            for info in zf.infolist():
                start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
                if start % ALIGNMENT:
                    raise RuntimeError(f"internal error: {info.filename} data not aligned")
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a model is not a secret
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out


def build_from_wheel(
    wheel: str | os.PathLike, out: str | os.PathLike, variant: str = "full"
) -> Path:
    """Build hand_landmarker.task (the `variant`'s models, "full" or "lite") from a mediapipe
    0.10.x wheel (any platform's) at `out`."""
    wheel = Path(wheel)
    try:
        with zipfile.ZipFile(wheel) as zf:
            members = {task: zf.read(src) for task, src in VARIANTS[variant][1].items()}
    except (zipfile.BadZipFile, KeyError, OSError) as e:
        raise ValueError(f"{wheel} is not a usable mediapipe {WHEEL_VERSION} wheel: {e}") from e
    return validate_model(build_task(members, out))


def find_local_wheel(dirs: Sequence[str | os.PathLike]) -> Path | None:
    """The first `mediapipe-0.10.14-*.whl` in `dirs` (sorted name order), or None."""
    for d in dirs:
        hits = sorted(Path(d).glob(f"mediapipe-{WHEEL_VERSION}-*.whl"))
        if hits:
            return hits[0]
    return None


def _pip_command() -> list[str] | None:
    if importlib.util.find_spec("pip") is not None:
        return [sys.executable, "-m", "pip"]
    uv = shutil.which("uv")
    if uv is not None:
        return [uv, "run", "--no-project", "--with", "pip", "python", "-m", "pip"]
    return None


def download_wheel(
    dest: str | os.PathLike, *, pip_args: Sequence[str] = (), timeout: float = 300.0
) -> Path:
    """`pip download` the mediapipe 0.10.14 wheel (no deps, binary) into `dest`.

    `pip_args` are passed on (e.g. `["--index-url", URL]` or `["--no-index", "--find-links", D]`).
    RuntimeError with pip's message when it fails.
    """
    cmd = _pip_command()
    if cmd is None:
        raise RuntimeError("neither pip (in this interpreter) nor uv (on PATH) is available")
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    full = [
        *cmd,
        "download",
        "--no-deps",
        "--only-binary=:all:",
        f"mediapipe=={WHEEL_VERSION}",
        "--python-version",
        "3.12",
        "--platform",
        "manylinux_2_17_x86_64",  # the tflite files are the same in every platform's wheel
        "--disable-pip-version-check",
        "-d",
        str(dest),
        *pip_args,
    ]
    try:
        proc = subprocess.run(full, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired as e:
        raise RuntimeError(f"pip download timed out after {timeout:.0f} s") from e
    wheel = find_local_wheel([dest])
    if proc.returncode != 0 or wheel is None:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        raise RuntimeError(f"pip download failed (exit {proc.returncode}): {' | '.join(tail)}")
    return wheel


def download_model(url: str, out: str | os.PathLike, timeout: float = 5.0) -> Path:
    """Download the official model from `url` to `out` (atomically) and validate it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=".tmp-", suffix=".task")
    try:
        with os.fdopen(fd, "wb") as f, urllib.request.urlopen(url, timeout=timeout) as r:
            shutil.copyfileobj(r, f)
        validate_model(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out


def resolve_model(
    path: str | os.PathLike | None = None,
    *,
    cache: str | os.PathLike | None = None,
    url: str | None = OFFICIAL_MODEL_URL,
    wheel_dirs: Sequence[str | os.PathLike] | None = None,
    allow_pip: bool = True,
    pip_args: Sequence[str] = (),
    timeout: float = 5.0,
    variant: str = "full",
) -> Path:
    """Return the path of a usable hand_landmarker.task (see the module docstring for the order).

    Args:
        path: explicit model file; wins over everything, errors if missing/corrupt.
        cache: cache folder (default `cache_dir()`), holding `hand_landmarker.task`.
        url: official download URL; None (or env `OAT_OFFLINE=1`) skips the download.
        wheel_dirs: extra folders to look for `mediapipe-0.10.14-*.whl` in.
        allow_pip: whether `pip download` of the wheel from PyPI may be tried.
        pip_args: extra arguments for pip (index URL, find-links).
        timeout: download timeout [s].
        variant: "full" (default) or "lite" (the wheel's lite landmark model, cached as
            hand_landmarker_lite.task; there is no official download of it).
    Raises:
        ValueError: an explicit model path is missing or corrupt.
        ModelNotFoundError: every step failed; the message lists each attempt and the fixes.
    """
    explicit = path if path is not None else os.environ.get("OAT_HAND_MODEL") or None
    if explicit is not None:
        src = "path argument" if path is not None else "OAT_HAND_MODEL"
        try:
            return validate_model(explicit)
        except ValueError as e:
            msg = f"{e} (given by {src}). Unset it to use the cache/offline build."
            raise ValueError(msg) from e

    if variant not in VARIANTS:
        raise ValueError(f"model variant must be one of {sorted(VARIANTS)}, got {variant!r}")
    cache = Path(cache) if cache is not None else cache_dir()
    target = cache / VARIANTS[variant][0]
    tried: list[str] = []
    if variant != "full":
        url = None  # the official download is the full model

    if target.exists():
        try:
            return validate_model(target)
        except ValueError as e:
            tried.append(f"cache {target}: {e}")
            log.warning("cached hand model is corrupt, rebuilding: %s", e)
    else:
        tried.append(f"cache {target}: not there")

    if url is None or os.environ.get("OAT_OFFLINE") == "1":
        tried.append("download: skipped (offline)")
    else:
        try:
            out = download_model(url, target, timeout=timeout)
            log.info("downloaded hand model from %s to %s", url, out)
            return out
        except (OSError, urllib.error.URLError, ValueError, http.client.HTTPException) as e:
            tried.append(f"download {url}: {e}")

    dirs = [*(wheel_dirs or [])]
    if os.environ.get("OAT_MEDIAPIPE_WHEEL_DIR"):
        dirs.append(os.environ["OAT_MEDIAPIPE_WHEEL_DIR"])
    dirs.append(cache / "wheels")
    wheel = find_local_wheel(dirs)
    if wheel is None:
        where = [str(d) for d in dirs]
        tried.append(f"local wheel mediapipe-{WHEEL_VERSION}-*.whl in {where}: none")
        if allow_pip:
            try:
                wheel = download_wheel(cache / "wheels", pip_args=pip_args)
            except RuntimeError as e:
                tried.append(f"pip download mediapipe=={WHEEL_VERSION}: {e}")
        else:
            tried.append("pip download: not allowed")
    if wheel is not None:
        try:
            out = build_from_wheel(wheel, target, variant)
            log.info("built hand model from %s into %s", wheel, out)
            return out
        except (ValueError, OSError) as e:
            tried.append(f"build from {wheel}: {e}")

    lines = "\n".join(f"  - {t}" for t in tried)
    msg = f"no MediaPipe hand model found or built. Tried:\n{lines}\n{_FIX_HINT}"
    raise ModelNotFoundError(msg)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: `python -m oat_teleop.sources.model [--build] [--model PATH] [--wheel-dir D]`."""
    ap = argparse.ArgumentParser(prog="python -m oat_teleop.sources.model", description=__doc__)
    ap.add_argument(
        "--build", "--ensure", action="store_true", help="find or build the model into the cache"
    )
    ap.add_argument("--model", help="explicit model path to validate (else OAT_HAND_MODEL)")
    ap.add_argument("--wheel-dir", action="append", default=[], help="folder with the wheel")
    ap.add_argument("--offline", action="store_true", help="skip the official download")
    ap.add_argument("--variant", choices=sorted(VARIANTS), default="full", help="model size")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        p = resolve_model(
            args.model,
            url=None if args.offline else OFFICIAL_MODEL_URL,
            wheel_dirs=args.wheel_dir,
            variant=args.variant,
        )
    except (ValueError, ModelNotFoundError) as e:
        print(e, file=sys.stderr)
        return 1
    print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
