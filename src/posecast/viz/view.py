"""The page of ``posecast view``: one self-contained HTML file with an interactive 3D skeleton viewer.

A :class:`ViewSet` holds joint *positions* of a set of windows — seed, ground truth and one or more
predictions — with the names the page shows (protocol, data, metric). :func:`build_page` turns it
into HTML that works offline from ``file://``: three.js (MIT, bundled in ``assets/vendor/``) is inlined
through an import map of ``data:`` URLs, and the positions travel as one gzip'd, base64'd buffer
of int16 values, delta-coded along time (motion is smooth, so the deltas compress well). The page
decodes it with the browser's ``DecompressionStream``.

Buffer layout: window after window, each ``[seed (Ts), truth (T), pred_1 (T), ..., futures of model 1
(K_1 × T), futures of model 2 (K_2 × T), ...]`` blocks of ``(frames, J, 3)`` int16 in units of ``step``, every
block delta-coded along its frames with 16-bit wrap-around (the page sums them back in an ``Int16Array``, which
wraps the same way). A model of a stochastic protocol has K futures a window (``futures``), drawn faint, and its
prediction is the best of them; a model of one future a window has none (K = 0).
"""

from __future__ import annotations

import base64
import functools
import gzip
import http.server
import json
import os
import sys
import threading
import webbrowser
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import torch

from posecast.errors import InputError
from posecast.fileio import atomic_write_text, load_npz
from posecast.skeleton import Skeleton
from posecast.viz.colors import FUTURE_ALPHA, GROUND_TRUTH_COLOR, SEED_COLOR, side_shades, track_colors

__all__ = [
    "ViewWindow",
    "ViewSet",
    "up_rotation",
    "positions_of",
    "window_errors",
    "files_view_set",
    "page_data",
    "build_page",
    "write_view",
    "bind_view_server",
    "serve_view",
    "view_url",
    "POSITIONAL_METRIC",
]

#: what the window errors and joint colours measure (the ``positional`` metric of
#: docs/protocols/rotation.md#the-metrics, per frame)
POSITIONAL_METRIC = "positional error: joint distance after forward kinematics, root at the origin"
#: largest int16 value of the quantization (positions beyond it are clipped)
_QMAX = 32000
#: the colour scale of the per-joint errors ends at this quantile of all of them, so that one
#: outlier does not wash out every other window
_ERROR_SCALE_QUANTILE = 0.99


@dataclass
class ViewWindow:
    """One window: ``seed`` (Ts, J, 3) (Ts may be 0), ``truth`` (T, J, 3), ``predictions`` ``{label: (T, J, 3)}``;
    ``futures`` ``{label: (K, T, J, 3)}``: a model's K futures where it draws several (its prediction is then the
    best of them); ``errors`` ``{label: error}``: the window's errors where the family defines them (default:
    :func:`window_errors`)."""

    action: str
    index: int
    seed: np.ndarray
    truth: np.ndarray
    predictions: dict[str, np.ndarray] = field(default_factory=dict)
    futures: dict[str, np.ndarray] = field(default_factory=dict)
    errors: dict[str, float] | None = None


@dataclass
class ViewSet:
    """Everything the page shows: windows of positions (y up) on ``skeleton`` at ``fps``, and their names.

    ``error_joints``: the joints a window's error averages over (default: the major joints, as the
    positional metric of docs/protocols/rotation.md#the-metrics; the position joints for MPJPE);
    ``window_error``: what the windows table's error is.
    """

    skeleton: Skeleton
    fps: float
    windows: list[ViewWindow]
    models: tuple[str, ...]
    protocol: str | None = None
    data: str = ""
    units: str = "thigh units"
    note: str = ""
    metric: str = POSITIONAL_METRIC
    error_joints: tuple[int, ...] | None = None
    window_error: str = "its mean over the major joints and predicted frames"

    def future_counts(self) -> list[int]:
        """K of each model: its futures a window (0: one prediction a window), from the first window."""
        first = self.windows[0].futures if self.windows else {}
        return [len(first[m]) if m in first else 0 for m in self.models]


# --------------------------------------------------------------------------------------- positions


def up_rotation(up: str) -> np.ndarray:
    """(3, 3) rotation taking the signed data axis ``up`` to +y (three.js's up), keeping a y-up body's front at +z."""
    rows = {
        "+y": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
        "-y": ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
        "+z": ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
        "-z": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
        "+x": ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
        "-x": ((0, 1, 0), (-1, 0, 0), (0, 0, 1)),
    }
    if up not in rows:
        raise InputError(f"up axis must be one of {sorted(rows)}, got {up!r}")
    return np.asarray(rows[up], dtype=np.float64)


def positions_of(local: torch.Tensor, skeleton: Skeleton, *, up: str = "+y") -> np.ndarray:
    """Local rotations (..., J, 3, 3) of every joint → positions (..., J, 3), turned so that ``up`` is +y."""
    positions = skeleton.forward_kinematics(torch.as_tensor(local, dtype=torch.float64)).numpy()
    return positions @ up_rotation(up).T


def window_errors(window: ViewWindow, joints: list[int]) -> dict[str, float]:
    """``{model: error}``: the mean joint distance over ``joints`` and the predicted frames."""
    return {
        label: float(np.linalg.norm(pred[:, joints] - window.truth[:, joints], axis=-1).mean())
        for label, pred in window.predictions.items()
    }


def _joint_distances(view: ViewSet) -> np.ndarray:
    parts = [np.linalg.norm(p - w.truth, axis=-1).ravel() for w in view.windows for p in w.predictions.values()]
    return np.concatenate(parts) if parts else np.zeros(0)


# --------------------------------------------------------------------------------------- sources


def files_view_set(
    paths: list[str | Path],
    *,
    skeleton: str | None = None,
    rep: str = "rotmat",
    fps: float | None = None,
    protocol: str | None = None,
    up: str = "auto",
) -> ViewSet:
    """Predictions files of ``posecast score`` (one model each, same targets) or motion files (one window each)."""
    from posecast.viz.inputs import is_predictions_file  # here: the file readers only where files are read

    if not paths:
        raise InputError("view: give at least one SOURCE")
    kinds = {is_predictions_file(p) for p in paths}
    if len(kinds) > 1:
        raise InputError(f"{paths[0]}: give predictions files or motion files, not both in one view")
    if kinds == {True}:
        return _predictions_view_set(paths, skeleton=skeleton, rep=rep, fps=fps, protocol=protocol, up=up)
    return _motions_view_set(paths, up=up)


def _detect_up(root: torch.Tensor, skeleton: Skeleton) -> str:
    from posecast.viz.render import detect_up  # matplotlib is imported there

    return detect_up(root.numpy(), composition=skeleton.composition)


def _predictions_view_set(paths, *, skeleton, rep, fps, protocol, up) -> ViewSet:
    if skeleton is None:
        raise InputError(f"{paths[0]}: a predictions file needs --skeleton (smpl or h36m)")
    labels = _unique_labels(paths)
    files = [_read_predictions(path, skeleton=skeleton, rep=rep, fps=fps) for path in paths]
    clip, first = files[0]
    skel = clip.skeleton
    for path, (_, arrays) in zip(paths, files):
        if "target" not in arrays:
            raise InputError(f"{path}: no 'target' array: the view compares predictions with the ground truth")
        other = arrays["target"]
        if other.shape != first["target"].shape or not torch.allclose(other, first["target"], atol=1e-4):
            raise InputError(
                f"{path}: another target than {paths[0]}'s; a view compares predictions of the same windows"
            )
    if up == "auto":
        up = _detect_up((clip.seed if clip.seed is not None else clip.tracks["ground truth"])[:, 0], skel)
    truth = positions_of(first["target"], skel, up=up)  # (N, T, J, 3)
    seed = positions_of(first["seed"], skel, up=up) if "seed" in first else truth[:, :0]
    preds = {label: positions_of(arrays["pred"], skel, up=up) for label, (_, arrays) in zip(labels, files)}
    actions = load_npz(paths[0]).get("actions")
    windows, seen = [], {}
    for n in range(len(truth)):
        action = str(actions[n]) if actions is not None and n < len(actions) else "window"
        seen[action] = seen.get(action, -1) + 1
        windows.append(ViewWindow(action, seen[action], seed[n], truth[n], {label: p[n] for label, p in preds.items()}))
    return ViewSet(skel, clip.fps, windows, tuple(labels), protocol=protocol, data=", ".join(str(p) for p in paths))


def _read_predictions(path, *, skeleton: str, rep: str, fps: float | None):
    """A predictions file → (its first sample's clip, ``{pred, target, seed}``: (N, T, J, 3, 3) local rotations).

    The first sample goes through ``prediction_clip``, which checks the file as ``render`` does;
    all samples are then converted in one batch (a clip per sample would read the file N times).
    """
    from posecast.viz.inputs import drawn_rotations, prediction_clip  # one conversion for render, export and view

    clip = prediction_clip(path, skeleton=skeleton, rep=rep, sample=0, fps=fps)
    arrays = {}
    for key, value in load_npz(path).items():
        if key in ("pred", "target", "seed"):
            arrays[key] = drawn_rotations(value, skeleton=clip.skeleton, rep=rep, name=key, where=str(path))
    return clip, arrays


def _motions_view_set(paths, *, up) -> ViewSet:
    from posecast.viz.inputs import motion_clip  # here: the file readers only where files are read

    windows, skel, fps = [], None, None
    for path in paths:
        clip = motion_clip(path)
        if skel is not None and not clip.skeleton.same_joints(skel):
            raise InputError(f"{path}: its skeleton has other joints than {paths[0]}'s")
        if fps is not None and abs(clip.fps - fps) > 1e-6:
            raise InputError(f"{path}: {clip.fps:g} fps, {paths[0]} has {fps:g} fps")
        skel, fps = clip.skeleton, clip.fps
        local = clip.tracks["sequence"]
        axis = _detect_up(local[:, 0], skel) if up == "auto" else up
        positions = positions_of(local, skel, up=axis)
        windows.append(ViewWindow(Path(path).stem, 0, positions[:0], positions))
    return ViewSet(skel, fps, windows, (), data=", ".join(str(p) for p in paths))


def _unique_labels(paths) -> list[str]:
    labels = []
    for path in paths:
        stem, label, k = Path(path).stem, Path(path).stem, 2
        while label in labels:
            label, k = f"{stem}-{k}", k + 1
        labels.append(label)
    return labels


# --------------------------------------------------------------------------------------- the page


def _check(view: ViewSet) -> None:
    if not view.windows:
        raise InputError(f"{view.data or 'view'}: no windows to show")
    j = view.skeleton.num_joints
    for w in view.windows:
        arrays = {"seed": w.seed, "ground truth": w.truth, **w.predictions}
        for name, arr in arrays.items():
            if arr.ndim != 3 or arr.shape[1:] != (j, 3):
                raise InputError(
                    f"{view.data}: {name} of window {w.action} {w.index} has shape {arr.shape}, expected (T, {j}, 3)"
                )
            if not np.isfinite(arr).all():
                raise InputError(f"{view.data}: {name} of window {w.action} {w.index} holds NaN or Inf")
        if set(w.predictions) != set(view.models) or any(p.shape != w.truth.shape for p in w.predictions.values()):
            raise InputError(
                f"{view.data}: window {w.action} {w.index} lacks a prediction of {list(view.models)} of its length"
            )
        if len(w.truth) == 0:
            raise InputError(f"{view.data}: window {w.action} {w.index} has no frames")
    counts = view.future_counts()
    for w in view.windows:
        if sorted(w.futures) != sorted(m for m, k in zip(view.models, counts) if k):
            raise InputError(f"{view.data}: window {w.action} {w.index} has futures of other models than the first")
        for m, k in zip(view.models, counts):
            arr = w.futures.get(m)
            if arr is not None and (arr.shape != (k, *w.truth.shape) or not np.isfinite(arr).all()):
                raise InputError(
                    f"{view.data}: the futures of {m} in window {w.action} {w.index} have shape {arr.shape} or hold "
                    f"NaN, expected {k} finite futures of shape {w.truth.shape}"
                )


def _encode(view: ViewSet) -> tuple[str, float]:
    """All positions → (base64 of the gzip'd delta-coded int16 buffer, step)."""
    reach = max(float(np.abs(a).max(initial=0.0)) for w in view.windows for a in (w.seed, w.truth))
    # predictions may fly off (an untrained model): they are clipped at 4× the data's reach
    step = max(4.0 * reach, 1e-6) / _QMAX
    blocks = []
    for w in view.windows:
        futures = [f for m in view.models if m in w.futures for f in w.futures[m]]
        for arr in (w.seed, w.truth, *(w.predictions[m] for m in view.models), *futures):
            q = np.clip(np.rint(arr / step), -_QMAX, _QMAX).astype("<i2")  # (T, J, 3)
            if len(q):
                q[1:] = np.diff(q, axis=0)  # int16 arithmetic wraps, as the page's Int16Array does
            blocks.append(q.tobytes())
    packed = gzip.compress(b"".join(blocks), compresslevel=9, mtime=0)
    return base64.b64encode(packed).decode("ascii"), step


def page_data(view: ViewSet, *, title: str | None = None) -> dict:
    """The JSON the page reads: names, skeleton, windows (with their errors) and the encoded positions."""
    _check(view)
    skel = view.skeleton
    payload, step = _encode(view)
    distances = _joint_distances(view)
    scale = float(np.quantile(distances, _ERROR_SCALE_QUANTILE)) if distances.size else 0.0
    joints = list(view.error_joints if view.error_joints is not None else skel.major_joints)
    windows = [
        {
            "action": w.action,
            "index": w.index,
            "seed_frames": len(w.seed),
            "frames": len(w.truth),
            "errors": w.errors if w.errors is not None else window_errors(w, joints),
        }
        for w in view.windows
    ]
    return {
        "format": 1,
        "title": title or f"posecast view · {view.protocol or view.data}",
        "protocol": view.protocol,
        "data": view.data,
        "metric": view.metric,
        "units": view.units,
        "window_error": view.window_error,
        "note": view.note,
        "fps": view.fps,
        "skeleton": {
            "name": skel.name,
            "joints": list(skel.joint_names),
            "parents": list(skel.parents),
            "sides": list(skel.sides),
            "error_joints": joints,
        },
        "models": list(view.models),
        "futures": view.future_counts(),
        "future_alpha": FUTURE_ALPHA,  # one future's opacity, the renders' too
        # the palette's (left, right, centre) shades: each model in its colour of the report's curves and the renders
        "colors": {
            "seed": side_shades(SEED_COLOR),
            "truth": side_shades(GROUND_TRUTH_COLOR),
            "models": [side_shades(color) for color in track_colors(list(view.models)).values()],
        },
        "windows": windows,
        "error_scale": scale,
        "step": step,
        "positions": payload,
    }


@functools.cache
def _asset(name: str) -> str:
    """A file of ``viz/assets`` (``vendor/``: the third-party three.js files, unchanged)."""
    return resources.files("posecast.viz").joinpath("assets", *name.split("/")).read_text(encoding="utf-8")


def _data_url(source: str) -> str:
    return "data:text/javascript;base64," + base64.b64encode(source.encode()).decode("ascii")


def _script_json(obj) -> str:
    # "<" escaped so that no string (a file name) can close the <script> element
    # allow_nan=False: Infinity and NaN are no JSON a browser parses (the inputs are checked before this)
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")


def build_page(view: ViewSet, *, title: str | None = None) -> str:
    """The whole HTML page for ``view``, with three.js, the viewer script and the data inlined."""
    data = page_data(view, title=title)
    imports = {
        "three": _data_url(_asset("vendor/three.module.min.js")),
        "three/addons/controls/OrbitControls.js": _data_url(_asset("vendor/OrbitControls.js")),
    }
    html = _asset("view.html")
    for key, value in (
        ("/*IMPORTMAP*/", _script_json({"imports": imports})),
        ("/*DATA*/", _script_json(data)),
        ("/*VIEWJS*/", _asset("view.js")),
        ("<!--TITLE-->", _escape(data["title"])),
    ):
        html = html.replace(key, value, 1)
    return html


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def write_view(path: str | Path, view: ViewSet, *, title: str | None = None) -> Path:
    """Write the page of ``view`` to ``path`` (.html) atomically: an existing file stays whole if anything fails."""
    path = Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"{path}: the view is an HTML page; give --out a .html name")
    if path.is_dir():
        raise InputError(f"{path}: is a folder; give --out a .html file name")
    html = build_page(view, title=title)
    try:
        atomic_write_text(path, html)
    except OSError as err:
        raise InputError(f"{path}: cannot write the view ({err.strerror or err})") from None
    return path


def bind_view_server(path: str | Path, *, port: int = 0) -> http.server.ThreadingHTTPServer:
    """A server of the page ``path`` (which may not exist yet) bound to 127.0.0.1:``port``, not yet serving:
    bound before the page is built, so that a busy port is refused before any work."""
    try:
        return _QuietServer(("127.0.0.1", port), functools.partial(_PageHandler, page=Path(path).resolve()))
    except OSError as err:
        raise InputError(
            f"--port {port}: cannot serve on 127.0.0.1:{port} ({err.strerror or err}); "
            "choose another --port (0: any free one)"
        ) from None


def serve_view(
    path: str | Path, *, port: int = 0, open_browser: bool = True, server: http.server.ThreadingHTTPServer | None = None
) -> http.server.ThreadingHTTPServer:
    """Serve the page ``path`` on 127.0.0.1 (``port`` 0: any free one; or on ``server`` of
    :func:`bind_view_server`) in a background thread; open it.

    Returns the server; call ``shutdown()`` to stop it. Only localhost can reach it, and only the
    page itself is served (nothing else of its folder).
    """
    path = Path(path).resolve()
    if not path.is_file():
        raise InputError(f"{path}: no such view file")
    server = server or bind_view_server(path, port=port)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    if open_browser and os.environ.get("POSECAST_NO_BROWSER") is None:
        webbrowser.open(view_url(server, path))
    return server


def view_url(server: http.server.HTTPServer, path: Path) -> str:
    return f"http://127.0.0.1:{server.server_address[1]}/{Path(path).name}"


class _QuietServer(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request, client_address):
        # a browser that closes a tab mid-download is no error worth a traceback
        if not isinstance(sys.exc_info()[1], (ConnectionError, TimeoutError)):
            super().handle_error(request, client_address)


class _PageHandler(http.server.BaseHTTPRequestHandler):
    """GET ``/`` or ``/NAME`` of the page: its bytes; anything else: 404."""

    def __init__(self, *args, page: Path, **kwargs):
        self.page = page
        super().__init__(*args, **kwargs)

    def do_GET(self):
        if self.path.split("?", 1)[0] not in ("/", f"/{self.page.name}"):
            self.send_error(404)
            return
        body = self.page.read_bytes()  # read per request: a rewritten page is served fresh
        self.send_response(200)
        self.send_header("Content-Type", "text/html; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, format, *args):  # the base class's signature; no log lines on the terminal
        pass
