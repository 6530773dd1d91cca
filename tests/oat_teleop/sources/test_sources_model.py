"""Every path of the hand-model resolution: explicit, cache, download, wheel build, failure."""

from __future__ import annotations

import http.server
import threading
import zipfile
from collections.abc import Iterator
from pathlib import Path

import cv2
import pytest

from oat_teleop.sources import model as M
from oat_teleop.sources.detector import HandDetector

UNREACHABLE = "http://127.0.0.1:9/hand_landmarker.task"  # the discard port: refused at once


@pytest.fixture(scope="module")
def real_model() -> Path:
    """The real model as the user's set-up leaves it (built offline if needed)."""
    return M.resolve_model()


@pytest.fixture(scope="module")
def wheel_dir(tmp_path_factory: pytest.TempPathFactory, real_model: Path) -> Path:
    """A local folder holding a mediapipe-0.10.14 wheel with the real tflite files at the wheel's
    paths (repacked from the model: the tests must not need the 35 MB download)."""
    d = tmp_path_factory.mktemp("wheels")
    with zipfile.ZipFile(real_model) as src:
        members = {M.WHEEL_MEMBERS[name]: src.read(name) for name in M.WHEEL_MEMBERS}
    info = f"mediapipe-{M.WHEEL_VERSION}.dist-info"
    members[f"{info}/METADATA"] = (
        f"Metadata-Version: 2.1\nName: mediapipe\nVersion: {M.WHEEL_VERSION}\n"
    )
    members[f"{info}/WHEEL"] = "Wheel-Version: 1.0\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
    members[f"{info}/RECORD"] = ""
    with zipfile.ZipFile(d / f"mediapipe-{M.WHEEL_VERSION}-py3-none-any.whl", "w") as whl:
        for path, data in members.items():
            whl.writestr(path, data, compress_type=zipfile.ZIP_DEFLATED)
    return d


@pytest.fixture(scope="module")
def hand_image(human_hand_video: Path):
    cap = cv2.VideoCapture(str(human_hand_video))
    ok, bgr = cap.read()
    cap.release()
    assert ok
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


@pytest.fixture
def http_server(real_model: Path) -> Iterator[str]:
    """A local HTTP server: /hand_landmarker.task is the real model, /broken.task is garbage."""
    body = {"/hand_landmarker.task": real_model.read_bytes(), "/broken.task": b"<html>404</html>"}

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802 - the stdlib's name
            data = body.get(self.path)
            if data is None:
                self.send_error(404)
                return
            self.send_response(200)
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)

        def log_message(self, *args: object) -> None:
            pass

    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()


@pytest.fixture(autouse=True)
def _clean_env(monkeypatch: pytest.MonkeyPatch) -> None:
    for var in ("OAT_HAND_MODEL", "OAT_MEDIAPIPE_WHEEL_DIR", "OAT_OFFLINE"):
        monkeypatch.delenv(var, raising=False)


def test_offline_build_from_wheel_loads_and_detects(tmp_path, wheel_dir, hand_image) -> None:
    # no network: the download goes to a closed port, pip is not allowed
    out = M.resolve_model(cache=tmp_path, url=UNREACHABLE, wheel_dirs=[wheel_dir], allow_pip=False)
    assert out == tmp_path / M.MODEL_FILENAME
    with zipfile.ZipFile(out) as zf:
        infos = zf.infolist()
        assert sorted(i.filename for i in infos) == sorted(M.WHEEL_MEMBERS)
        for i in infos:
            assert i.compress_type == zipfile.ZIP_STORED
            start = i.header_offset + 30 + len(i.filename) + len(i.extra)
            assert start % 64 == 0, f"{i.filename} data at {start} is not 64-byte aligned"
    with HandDetector(model_path=str(out), mode="image") as det:
        frame = det.detect(hand_image)
    assert frame is not None and frame.handedness == "right"
    # a second call finds the cache, even with the wheel gone and no network at all
    assert M.resolve_model(cache=tmp_path, url=None, wheel_dirs=[], allow_pip=False) == out


def test_explicit_path_and_env_var(tmp_path, real_model, monkeypatch) -> None:
    assert M.resolve_model(real_model, cache=tmp_path) == real_model
    monkeypatch.setenv("OAT_HAND_MODEL", str(real_model))
    assert M.resolve_model(cache=tmp_path) == real_model
    assert not (tmp_path / M.MODEL_FILENAME).exists()  # nothing built or copied


def test_explicit_missing_or_corrupt_model_is_a_clear_error(tmp_path, monkeypatch) -> None:
    with pytest.raises(ValueError, match="does not exist.*path argument"):
        M.resolve_model(tmp_path / "nope.task", cache=tmp_path)
    bad = tmp_path / "bad.task"
    bad.write_bytes(b"not a zip at all")
    monkeypatch.setenv("OAT_HAND_MODEL", str(bad))
    with pytest.raises(ValueError, match="corrupt.*OAT_HAND_MODEL"):
        M.resolve_model(cache=tmp_path)
    monkeypatch.delenv("OAT_HAND_MODEL")
    wrong = tmp_path / "wrong.task"
    with zipfile.ZipFile(wrong, "w") as zf:
        zf.writestr("face_detector.tflite", b"\0\0\0\0TFL3")
    with pytest.raises(ValueError, match=r"lacks \['hand_detector.tflite'"):
        M.resolve_model(wrong)


def test_broken_tflite_inside_a_valid_bundle_fails_clearly_in_mediapipe(tmp_path) -> None:
    garbage = {name: b"\0\0\0\0TFL3" + b"x" * 512 for name in M.WHEEL_MEMBERS}
    path = M.build_task(garbage, tmp_path / "garbage.task")
    with pytest.raises(RuntimeError, match="could not load the hand model.*--build"):
        HandDetector(model_path=str(path))


def test_corrupt_cache_is_rebuilt(tmp_path, wheel_dir) -> None:
    (tmp_path / M.MODEL_FILENAME).write_bytes(b"truncated")
    out = M.resolve_model(cache=tmp_path, url=None, wheel_dirs=[wheel_dir], allow_pip=False)
    assert M.validate_model(out) == out


def test_download_path(tmp_path, http_server) -> None:
    out = M.resolve_model(cache=tmp_path, url=f"{http_server}/hand_landmarker.task")
    assert out.read_bytes()[:2] == b"PK" and M.validate_model(out) == out
    assert not list(tmp_path.glob(".tmp-*")), "the temporary download was not cleaned up"


@pytest.mark.parametrize("url", [UNREACHABLE, "http://nonexistent.invalid/x.task", "/broken.task"])
def test_failing_download_falls_through_to_the_wheel(tmp_path, wheel_dir, http_server, url) -> None:
    if url.startswith("/"):
        url = http_server + url  # reachable, but serves something that is not a model
    out = M.resolve_model(
        cache=tmp_path, url=url, wheel_dirs=[wheel_dir], allow_pip=False, timeout=2.0
    )
    assert M.validate_model(out) == out
    assert not (tmp_path / "broken.task").exists()


def test_all_paths_failing_lists_what_was_tried(tmp_path) -> None:
    with pytest.raises(M.ModelNotFoundError) as info:
        M.resolve_model(cache=tmp_path, url=UNREACHABLE, wheel_dirs=[tmp_path], allow_pip=False)
    msg = str(info.value)
    for needle in ("cache", "download http://127.0.0.1:9", "local wheel", "pip download", "Fix:"):
        assert needle in msg, f"{needle!r} missing from:\n{msg}"
    assert "OAT_HAND_MODEL" in msg and "OAT_MEDIAPIPE_WHEEL_DIR" in msg


@pytest.mark.skipif(M._pip_command() is None, reason="neither pip nor uv is available")
def test_pip_download_path(tmp_path, wheel_dir) -> None:
    # pip itself, pointed at a local folder instead of PyPI (no network in tests)
    out = M.resolve_model(
        cache=tmp_path,
        url=None,
        wheel_dirs=[],
        pip_args=["--no-index", "--find-links", str(wheel_dir)],
    )
    assert M.validate_model(out) == out
    assert list((tmp_path / "wheels").glob("mediapipe-0.10.14-*.whl"))
    # and a pip that cannot reach its index is reported, not hidden
    with pytest.raises(M.ModelNotFoundError, match="pip download mediapipe==0.10.14: pip"):
        M.resolve_model(
            cache=tmp_path / "other",
            url=None,
            wheel_dirs=[],
            pip_args=["--no-index", "--find-links", str(tmp_path / "empty")],
        )


def test_xdg_cache_home_is_honoured(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert M.cache_dir() == tmp_path / "oat_teleop"


def test_cli_build(tmp_path, wheel_dir, monkeypatch, capsys) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv("OAT_OFFLINE", "1")
    assert M.main(["--ensure", "--wheel-dir", str(wheel_dir)]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "oat_teleop" / M.MODEL_FILENAME)
    monkeypatch.setenv("OAT_HAND_MODEL", str(tmp_path / "missing.task"))
    assert M.main(["--build"]) == 1
