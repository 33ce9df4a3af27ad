"""What ``posecast view`` shows: models' predictions on a protocol's windows, or files, as a :class:`ViewSet`.

This sits in the evaluation layer because checkpoints predict on protocol windows here; the page
itself (positions → HTML) is :mod:`posecast.viz.view`, and predictions or motion files are read
by :func:`posecast.viz.view.files_view_set` through :mod:`posecast.viz.inputs`.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
import torch

from posecast.data.rows import fits_rotation_rows
from posecast.errors import InputError
from posecast.evaluation.family_stochastic import drawn_positions
from posecast.evaluation.futures import drawn_futures, window_futures
from posecast.evaluation.protocols import PROTOCOLS, Protocol, get_protocol
from posecast.evaluation.resolve import default_protocol, family_of
from posecast.evaluation.runner import baseline_forecaster, predict_samples
from posecast.evaluation.samples import ProtocolSamples, protocol_samples
from posecast.fileio import load_npz
from posecast.forecaster import Forecaster
from posecast.metrics import complete_positions
from posecast.runs import RunFolder
from posecast.skeleton import get_skeleton
from posecast.viz.inputs import is_predictions_file
from posecast.viz.view import (
    ViewSet,
    ViewWindow,
    bind_view_server,
    files_view_set,
    serve_view,
    up_rotation,
    view_url,
    write_view,
)

__all__ = [
    "view",
    "collect_view",
    "checkpoint_view_set",
    "positions_view_set",
    "forecasters_view_set",
    "futures_files_view_set",
    "pick_windows",
    "is_checkpoint",
    "DEFAULT_WINDOWS",
    "DEFAULT_FUTURE_WINDOWS",
]

#: at most this many windows of a protocol go into one page (h36m-256 has 3840): 256 H3.6M windows
#: with three models make a page of about 10 MB
DEFAULT_WINDOWS = 256
#: with K futures a window (a stochastic protocol) a window weighs K predictions: 16 HumanEva-I windows of
#: K = 50 futures make a page of about 5 MB a model
DEFAULT_FUTURE_WINDOWS = 16


def is_checkpoint(path: str | Path) -> bool:
    """A run folder or a ``.pt`` checkpoint (what :meth:`Forecaster.load` reads)."""
    path = Path(path)
    return path.is_dir() or path.suffix == ".pt"


def pick_windows(count: int, limit: int | None) -> np.ndarray:
    """Indices of at most ``limit`` of ``count`` windows (None: all), spread evenly so every action keeps some."""
    if limit is not None and limit < 1:
        raise InputError(f"--windows must be at least 1, got {limit}")
    if limit is None or limit >= count:
        return np.arange(count)
    return np.unique(np.linspace(0, count - 1, limit).round().astype(int))


def forecasters_view_set(
    forecasters: Mapping[str, Forecaster],
    samples: ProtocolSamples,
    *,
    data: str = "",
    windows: int | None = None,
    num_samples: int | None = None,
) -> ViewSet:
    """Each forecaster's prediction of the windows of ``samples`` (at most ``windows`` of them; None:
    :data:`DEFAULT_WINDOWS`, :data:`DEFAULT_FUTURE_WINDOWS` on a stochastic protocol).

    As the protocol's metric family shows them (``resolve.family_of(protocol).view``): rotation protocols:
    positions by forward kinematics in thigh units, the joints the models do not predict (SMPL: the
    root) at rest in all tracks; MPJPE protocols: positions in mm as they are scored, the joints a
    model does not predict taken from the ground truth (scored as exact); stochastic protocols: each model's
    K futures (``num_samples``, default the protocol's) as ``evaluate`` draws them, its best by ADE in front.
    """
    count = len(samples.seed)
    if family_of(samples.protocol).sampled:
        pick = pick_windows(count, DEFAULT_FUTURE_WINDOWS if windows is None else windows)
        return _futures_view_set(forecasters, samples, pick, data=data, num_samples=num_samples)
    if num_samples is not None:
        raise InputError(f"--samples: protocol {samples.protocol.name} predicts one future a window")
    skel = samples.scoring_skeleton()
    pick = pick_windows(count, DEFAULT_WINDOWS if windows is None else windows)
    actions = samples.actions[pick] if samples.actions is not None else None
    sub = dataclasses.replace(samples, seed=samples.seed[pick], target=samples.target[pick], actions=actions)
    view = family_of(samples.protocol).view
    seed_pos, truth_pos = view.truth(sub.seed, skel), view.truth(sub.target, skel)
    preds = {label: view.prediction(predict_samples(f, sub), truth_pos, skel) for label, f in forecasters.items()}
    view_windows = [
        ViewWindow(
            str(actions[n]) if actions is not None else samples.split,
            _index_in_action(samples, int(pick[n])),
            seed_pos[n],
            truth_pos[n],
            {label: p[n] for label, p in preds.items()},
        )
        for n in range(len(pick))
    ]
    note = f"{len(pick)} of the {count} windows" if len(pick) < count else ""
    return ViewSet(
        skel,
        samples.protocol.fps,
        view_windows,
        tuple(forecasters),
        protocol=samples.protocol.name,
        data=data,
        note=note,
        units=view.units,
        metric=view.metric,
        error_joints=view.error_joints(skel),
    )


def _futures_view_set(forecasters, samples: ProtocolSamples, pick, *, data: str, num_samples: int | None) -> ViewSet:
    """The K futures of the windows ``pick`` (``evaluation.futures.window_futures``): the windows table's error is the
    ADE of each model's best future, the number ``evaluate`` scores for that window."""
    found = window_futures(forecasters, samples, windows=pick, num_samples=num_samples)
    names = [
        (str(found.actions[n]) if samples.actions is not None else found.subjects[n], _index_in_action(samples, int(w)))
        for n, w in enumerate(pick)
    ]
    return _futures_set(
        found.observation,
        found.truth,
        found.futures,
        found.best,
        found.ade,
        names=names,
        protocol=samples.protocol,
        fps=found.fps,
        data=data,
        count=len(samples.seed),
        up="auto",
        window_error="the ADE of the model's best future (m), as evaluate scores the window",
    )


def _futures_set(seed, truth, futures, best, errors, *, names, protocol, fps, data, count, up, window_error) -> ViewSet:
    """The view of K futures a model (positions (n, K, T, J, 3) m, root at the origin), each model's best (n,) in
    front, ``errors`` (n,) its table's values, everything turned upright (``up``: the data's up axis, or ``"auto"``:
    where the spine and head stand, ``viz.render.positions_up``)."""
    from posecast.viz.render import positions_up  # matplotlib is imported there

    family, skel = family_of(protocol), get_skeleton(protocol.skeleton)
    turn = up_rotation(positions_up(truth, skel) if up == "auto" else up).T
    seed, truth = seed @ turn, truth @ turn
    futures = {label: f @ turn for label, f in futures.items()}
    view_windows = [
        ViewWindow(
            action,
            index,
            seed[n],
            truth[n],
            {label: f[n, best[label][n]] for label, f in futures.items()},
            futures={label: f[n] for label, f in futures.items() if f.shape[1] > 1},
            errors={label: float(errors[label][n]) for label in futures},
        )
        for n, (action, index) in enumerate(names)
    ]
    return ViewSet(
        skel,
        fps,
        view_windows,
        tuple(futures),
        protocol=protocol.name,
        data=data,
        note=f"{len(names)} of the {count} windows" if len(names) < count else "",
        units=family.view.units,
        metric=family.view.metric,
        error_joints=family.view.error_joints(skel),
        window_error=window_error,
    )


def _index_in_action(samples: ProtocolSamples, n: int) -> int:
    """Window ``n``'s index among the windows of its action (its index in the protocol where there are no actions)."""
    if samples.actions is None:
        return n
    return int((samples.actions[:n] == samples.actions[n]).sum())


def checkpoint_view_set(
    checkpoints: Sequence[str | Path],
    *,
    data: str | Path,
    protocol: str | None = None,
    windows: int | None = None,
    baselines: Sequence[str] = (),
    num_samples: int | None = None,
) -> ViewSet:
    """Predictions of each checkpoint (or run folder), and of the named baselines, on the windows of
    ``protocol`` from ``data`` (``windows``, ``num_samples``: as :func:`forecasters_view_set` takes them)."""
    forecasters = {label: Forecaster.load(path) for label, path in zip(_labels(checkpoints), checkpoints)}
    if protocol is None:
        if not forecasters:
            raise InputError(f"{data}: name the --protocol whose windows the baselines predict")
        protocol = default_protocol(next(iter(forecasters.values())).skeleton.name)
    proto = get_protocol(protocol)
    for label, forecaster in forecasters.items():
        if not proto.accepts_skeleton(forecaster.skeleton.name):
            raise InputError(
                f"{label}: model skeleton {forecaster.skeleton.name!r} does not match protocol "
                f"{proto.name} ({proto.skeleton})"
            )
    samples = protocol_samples(data, proto)
    for name in baselines:
        label = name if name not in forecasters else f"{name} (baseline)"
        forecasters[label] = baseline_forecaster(name, skeleton=samples.scoring_skeleton(), protocol=proto)
    return forecasters_view_set(forecasters, samples, data=str(data), windows=windows, num_samples=num_samples)


def _labels(paths: Sequence[str | Path]) -> list[str]:
    """A label per checkpoint: the run folder's name (``RUN/checkpoints/best.pt`` → ``RUN``), made unique."""
    labels = []
    for path in paths:
        path = Path(path)
        run = RunFolder.of_checkpoint(path)
        base = run.path.name if run else path.stem if path.suffix else path.name
        label, k = base or str(path), 2
        while label in labels:
            label, k = f"{base}-{k}", k + 1
        labels.append(label)
    return labels


def collect_view(
    sources: Sequence[str | Path],
    *,
    data: str | Path | None = None,
    protocol: str | None = None,
    skeleton: str | None = None,
    rep: str | None = None,
    fps: float | None = None,
    windows: int | None = None,
    up: str = "auto",
    baselines: Sequence[str] = (),
    samples: int | None = None,
) -> ViewSet:
    """The :class:`ViewSet` of ``sources``: checkpoints and ``baselines`` (with ``data``),
    predictions files or motion files. ``windows``: at most that many (None: :data:`DEFAULT_WINDOWS`,
    :data:`DEFAULT_FUTURE_WINDOWS` on a stochastic protocol); ``samples``: K futures a window of a stochastic
    protocol (default: the protocol's).
    """
    if not sources and not baselines:
        raise InputError(
            "view: give at least one SOURCE (a run folder or checkpoint, a predictions .npz or a motion file)"
        )
    for source in sources:
        if not Path(source).exists():
            raise InputError(f"{source}: no such file or folder")
    kinds = {is_checkpoint(s) for s in sources}
    if len(kinds) > 1:
        raise InputError(f"{sources[0]}: give checkpoints or files, not both in one view")
    if kinds != {False}:
        if data is None:
            raise InputError(
                f"{(list(sources) or ['--baseline'])[0]}: models predict on a protocol's windows; give --data STORE "
                f"(and --protocol)"
            )
        return checkpoint_view_set(
            sources, data=data, protocol=protocol, windows=windows, baselines=baselines, num_samples=samples
        )
    if samples is not None:
        raise InputError(f"{sources[0]}: --samples draws K futures of models; files hold their own")
    if baselines:
        raise InputError(
            f"{sources[0]}: --baseline predicts on a protocol's windows; it goes with checkpoints and --data, not files"
        )
    if protocol is not None:
        proto = get_protocol(protocol)
        skeleton = skeleton or proto.skeleton
        fps = fps or proto.fps
    positions = _positions_protocol(sources, protocol=protocol, skeleton=skeleton)
    if positions is not None and family_of(positions).sampled:
        limit = DEFAULT_FUTURE_WINDOWS if windows is None else windows
        return futures_files_view_set(list(sources), protocol=positions, fps=fps, up=up, windows=limit)
    if positions is not None:
        view_set = positions_view_set(list(sources), protocol=positions, fps=fps, up=up)
    else:
        view_set = files_view_set(list(sources), skeleton=skeleton, rep=rep, fps=fps, protocol=protocol, up=up)
    pick = pick_windows(len(view_set.windows), DEFAULT_WINDOWS if windows is None else windows)
    if len(pick) < len(view_set.windows):
        view_set.note = f"{len(pick)} of the {len(view_set.windows)} windows"
        view_set.windows = [view_set.windows[i] for i in pick]
    return view_set


def _positions_protocol(sources, *, protocol, skeleton) -> Protocol | None:
    """The protocol whose family reads the predictions files as positions in mm, or None: rotations.

    ``protocol`` decides where given; else the first file's ``target``: (N, T, P or J, 3), or flat rows
    of 3P or 3J values that are no rotation rows of ``skeleton`` or hold values no exp-map does (mm).
    """
    if protocol is not None:
        proto = get_protocol(protocol)
        return proto if family_of(proto).representation == "xyz" else None
    first = sources[0] if sources else None
    if skeleton is None or first is None or not is_predictions_file(first):
        return None
    target = load_npz(first).get("target")
    skel = get_skeleton(skeleton)
    sizes = {3 * len(skel.position_joints), 3 * skel.num_joints}
    if target is None or target.dtype.kind != "f":
        return None
    if target.ndim == 4:
        looks = target.shape[-1] == 3
    elif target.ndim == 3 and target.shape[-1] in sizes:
        looks = not fits_rotation_rows(target.shape[-1], skeleton=skel) or bool(
            np.abs(target).max(initial=0.0) > _EXPMAP_LIMIT
        )
    else:
        looks = False
    if not looks:
        return None
    return next(
        (p for p in PROTOCOLS.values() if p.skeleton == skel.name and family_of(p).representation == "xyz"), None
    )


_EXPMAP_LIMIT = 4 * np.pi  # exp-map angles stay near [0, π]; joint positions in mm run to hundreds


def positions_view_set(paths: Sequence[str | Path], *, protocol: Protocol, fps: float | None, up: str) -> ViewSet:
    """Predictions files of joint positions in mm (what ``posecast score`` takes for ``protocol``): parsed by
    the protocol's family, the joints a file does not give completed as scored (``complete_positions``)."""
    family, skel = family_of(protocol), get_skeleton(protocol.skeleton)
    turn = np.eye(3) if up == "auto" else up_rotation(up).T  # FK positions in mm are drawn as they are scored

    def read(path, key, arrays):
        try:
            return family.parse(arrays[key], skeleton=skel, rep=None, name=key)
        except InputError as err:
            raise InputError(f"{path}: {err}") from None

    files = []
    for path in paths:
        arrays = load_npz(path)
        if "target" not in arrays:
            raise InputError(f"{path}: no 'target' array: the view compares predictions with the ground truth")
        files.append((path, arrays, read(path, "target", arrays)))
    first_path, first, target = files[0]
    truth = complete_positions(target, target, skel)  # a P-joint truth: the others at the origin, as scored
    for path, _, other in files[1:]:
        if other.shape != target.shape or not torch.allclose(other, target, atol=1e-3):
            raise InputError(
                f"{path}: another target than {first_path}'s; a view compares predictions of the same windows"
            )
    labels = _labels(paths)
    preds = {}
    for label, (path, arrays, _) in zip(labels, files):
        pred = read(path, "pred", arrays)
        if pred.shape[:2] != target.shape[:2]:
            raise InputError(
                f"{path}: pred {tuple(pred.shape)} and target {tuple(target.shape)} differ in windows or frames"
            )
        preds[label] = family.view.prediction(pred, truth.numpy(), skel) @ turn
    seed = read(first_path, "seed", first) if "seed" in first else truth[:, :0]
    seed = complete_positions(seed, seed, skel).numpy() @ turn
    truth = truth.numpy() @ turn
    actions = first.get("actions")
    windows, seen = [], {}
    for n in range(len(truth)):
        action = str(actions[n]) if actions is not None and n < len(actions) else "window"
        seen[action] = seen.get(action, -1) + 1
        windows.append(ViewWindow(action, seen[action], seed[n], truth[n], {label: p[n] for label, p in preds.items()}))
    return ViewSet(
        skel,
        fps or protocol.fps,
        windows,
        tuple(labels),
        protocol=protocol.name,
        data=", ".join(str(p) for p in paths),
        units=family.view.units,
        metric=family.view.metric,
        error_joints=family.view.error_joints(skel),
    )


def futures_files_view_set(
    paths: Sequence[str | Path], *, protocol: Protocol, fps: float | None, up: str, windows: int
) -> ViewSet:
    """Predictions files of K futures a window (what ``posecast score`` takes for a stochastic ``protocol``: pred
    (N, K, T, P or J, 3) metres beside target (N, T, P or J, 3)), ``windows`` of them spread over the set: each
    file's futures faint, its best by ADE in front (``evaluation.futures.drawn_futures``), as ``score`` picks it."""
    family, skel = family_of(protocol), get_skeleton(protocol.skeleton)

    def read(path, key, arrays):
        try:
            return family.parse(arrays[key], skeleton=skel, rep=None, name=key)
        except InputError as err:
            raise InputError(f"{path}: {err}") from None

    files = [(path, load_npz(path)) for path in paths]
    for path, arrays in files:
        if "target" not in arrays or "pred" not in arrays:
            raise InputError(f"{path}: a view of K futures needs 'pred' and 'target' arrays")
    first_path, first = files[0]
    target = read(first_path, "target", first)  # (N, T, P·3) root-relative metres
    pick = pick_windows(target.shape[0], windows)
    futures, best, errors = {}, {}, {}
    for label, (path, arrays) in zip(_labels(paths), files):
        other, pred = read(path, "target", arrays), read(path, "pred", arrays)
        if other.shape != target.shape or not torch.allclose(other, target, atol=1e-6):
            raise InputError(f"{path}: another target than {first_path}'s; a view compares futures of the same windows")
        if pred.shape[0] != target.shape[0] or pred.shape[2] != target.shape[1]:
            raise InputError(f"{path}: pred {pred.shape} and target {tuple(target.shape)} differ in windows or frames")
        try:
            drawn = pred.windows(pick)  # the picked windows alone are read: NaN is found there
        except InputError as err:
            raise InputError(f"{path}: {err}") from None
        futures[label], best[label], errors[label] = drawn_futures(drawn, target[pick], skel)
    truth = drawn_positions(target[pick], skel)
    seed = drawn_positions(read(first_path, "seed", first)[pick], skel) if "seed" in first else truth[:, :0]
    return _futures_set(
        seed,
        truth,
        futures,
        best,
        errors,
        names=[("window", int(w)) for w in pick],
        protocol=protocol,
        fps=fps or protocol.fps,
        data=", ".join(str(p) for p in paths),
        count=target.shape[0],
        up=up,
        window_error="the ADE of the file's best future (m), as score scores the window",
    )


def view(
    sources: Sequence[str | Path],
    *,
    out: str | Path = "view.html",
    serve: bool = False,
    port: int = 0,
    title: str | None = None,
    echo: Callable[[str], None] = print,
    **options,
) -> Path:
    """Write the page of ``sources`` to ``out`` (options as :func:`collect_view`);
    ``serve``: serve it on localhost (``port``; 0: any free one) until interrupted.
    """
    out = Path(out)
    fps = options.get("fps")
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        raise InputError(f"--fps {fps}: the frame rate must be a positive finite number")
    if out.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"{out}: the view is an HTML page; give --out a .html name")  # before any prediction runs
    server = bind_view_server(out, port=port or 0) if serve else None  # a busy port: refused before the work
    try:
        path = write_view(out, collect_view(sources, **options), title=title)
    except BaseException:
        if server is not None:
            server.server_close()
        raise
    echo(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    if server is not None:
        server = serve_view(path, server=server)
        echo(f"serving {view_url(server, path)} (Ctrl-C stops)")
        try:
            threading.Event().wait()  # the server runs in its own thread; this one waits for Ctrl-C
        finally:
            server.shutdown()
    return path
