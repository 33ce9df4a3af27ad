"""Skeleton renders in the style of the paper's Fig. 7: PNG strips, GIF and MP4 animations.

Every function here draws joint *positions* ``(T, J, 3)`` (from :func:`positions_from_rotations`)
with the skeleton's ``parents``. A figure shows *tracks* — ``{label: positions}``, e.g.
``{"prediction": ..., "ground truth": ...}`` — either one row each (``layout="side"``) or all in
one row in their colours (``layout="overlay"``), the colours of :mod:`posecast.viz.colors` (each model
in its place's colour, the ground truth green, the seed near black). The first column of a strip (the
first frames of an animation) is the seed. Given the ``joint_names``, left limbs are drawn in the
track's full colour, the centre and right limbs in lighter tints of it, the sides read by
:func:`posecast.skeleton.joint_sides`, as the page reads
them (the figure's legend says so). A grey grid marks the ground (the lowest point of the motion),
and unless ``azim`` is given the camera looks across the main direction of motion
(:func:`motion_azimuth`), so a stride or an arm swing is seen from the side.

Axes: ``up`` names the data axis that points up, with its sign (``"+y"`` for SMPL, H3.6M and BVH
rest poses, whose bodies face +z). :func:`detect_up` finds it from the root's rotation, so data
whose root orientation lives in a z-up world (raw AMASS) stands upright too. Limits are fixed over
the whole sequence and equal on the three axes. Figures use the Agg canvas, never pyplot.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
import torch
from matplotlib import animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex, to_rgb
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from posecast.data.frames import ms_at_frame
from posecast.errors import InputError
from posecast.skeleton import CENTRE, LEFT, RIGHT, Skeleton, joint_sides
from posecast.viz.colors import FUTURE_ALPHA, GROUND_TRUTH, SEED_COLOR, tint, track_colors

__all__ = [
    "RenderStyle",
    "positions_from_rotations",
    "detect_up",
    "positions_up",
    "view_rotation",
    "prediction_tracks",
    "motion_azimuth",
    "render_strip",
    "render_animation",
    "render",
    "ffmpeg_path",
]

SIDE_LEGEND = "left limbs: full colour · centre: lighter · right limbs: light"
_DEFAULT_AZIM = -70.0  # matplotlib degrees: the body's front, a little from its left

# Rotations taking a signed data axis to the plot's z (up), keeping the body's front (+z for a y-up
# rest pose) towards matplotlib's default camera (which looks from −y). Rows are the plot axes.
_VIEWS = {
    "+y": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    "-y": ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
    "+z": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    "-z": ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
    "+x": ((0, 1, 0), (0, 0, 1), (1, 0, 0)),
    "-x": ((0, 1, 0), (0, 0, -1), (-1, 0, 0)),
}


def positions_from_rotations(
    local: torch.Tensor | np.ndarray,
    skeleton: Skeleton,
    *,
    trans: np.ndarray | torch.Tensor | None = None,
) -> np.ndarray:
    """Local rotations (..., J, 3, 3) of every joint, or (..., K, 3, 3) of the major joints → positions (..., J, 3).

    ``trans`` (..., 3) is added to every joint (root positions, in the skeleton's units); without
    it the root stays at the origin.
    """
    local = torch.as_tensor(np.asarray(local) if not torch.is_tensor(local) else local, dtype=torch.float64)
    if local.shape[-3] == skeleton.num_major and skeleton.num_major != skeleton.num_joints:
        local = skeleton.full_from_major(local)
    positions = skeleton.forward_kinematics(local).numpy()
    if trans is not None:
        positions = positions + np.asarray(trans, dtype=np.float64)[..., None, :]
    return positions


def detect_up(root_rotation: torch.Tensor | np.ndarray, *, composition: str = "right", rest_up: str = "+y") -> str:
    """The signed data axis that points up most of the time, from root rotations (T, 3, 3).

    The rest pose stands along ``rest_up``; each frame's root rotation turns that vector (column
    vectors for ``"right"``, row vectors for ``"left"``); the axis nearest to the mean wins.
    """
    rot = np.asarray(root_rotation, dtype=np.float64).reshape(-1, 3, 3)
    up = np.zeros(3)
    up["xyz".index(rest_up[1])] = 1.0 if rest_up[0] == "+" else -1.0
    turned = rot @ up if composition == "right" else up @ rot  # (T, 3)
    mean = turned.mean(axis=0)
    k = int(np.argmax(np.abs(mean)))
    return ("+" if mean[k] >= 0 else "-") + "xyz"[k]


def positions_up(positions: np.ndarray, skeleton: Skeleton) -> str:
    """The signed data axis that points up, from joint positions (..., J, 3): the mean direction from the root to
    the skeleton's other centre joints (spine, thorax, neck, head), which stand above it (a positions file has no
    root rotation to ask, and HumanEva-I's and Human3.6M's positions stand along +z)."""
    sides = joint_sides(skeleton.joint_names)
    centre = [j for j, side in enumerate(sides) if side == CENTRE and skeleton.parents[j] >= 0]
    root = [j for j, p in enumerate(skeleton.parents) if p < 0][0]
    arr = np.asarray(positions, dtype=np.float64).reshape(-1, skeleton.num_joints, 3)
    mean = (arr[:, centre] - arr[:, root : root + 1]).reshape(-1, 3).mean(axis=0) if centre else np.array([0, 1, 0])
    k = int(np.argmax(np.abs(mean)))
    return ("+" if mean[k] >= 0 else "-") + "xyz"[k]


def view_rotation(up: str) -> np.ndarray:
    """(3, 3) rotation from data coordinates to plot coordinates (plot z up) for the signed axis ``up``."""
    if up not in _VIEWS:
        raise InputError(f"up axis must be one of {sorted(_VIEWS)}, got {up!r}")
    return np.asarray(_VIEWS[up], dtype=np.float64)


def motion_azimuth(tracks: Mapping[str, np.ndarray], *, up: str = "+y", default: float = _DEFAULT_AZIM) -> float:
    """Camera azimuth (matplotlib degrees) that looks across the main horizontal direction of motion.

    The direction is the first principal axis of every joint's ground-plane displacement from its
    mean; of the two views across it, the one nearer the front view (``default``) is taken, then
    turned up to 25° towards it, so the body keeps some depth. Motion too small to tell: ``default``.
    """
    rot = view_rotation(up)
    moves = [(np.asarray(v, np.float64) @ rot.T)[..., :2] for v in tracks.values()]
    moves = np.concatenate([m - m.mean(axis=0, keepdims=True) for m in moves]).reshape(-1, 2)
    if not len(moves) or float(np.abs(moves).max()) < 1e-6:
        return default
    values, vectors = np.linalg.eigh(moves.T @ moves)
    theta = math.degrees(math.atan2(vectors[1, -1], vectors[0, -1]))
    candidates = [theta + 90.0, theta - 90.0]
    nearest = min(candidates, key=lambda a: abs((a - default + 180.0) % 360.0 - 180.0))
    gap = (default - nearest + 180.0) % 360.0 - 180.0
    return nearest + max(-25.0, min(25.0, gap))


def _tint(color, side: int) -> tuple[float, float, float]:
    """The track colour (any matplotlib colour) for a bone of ``side``: the palette's one rule of shades."""
    return to_rgb(tint(to_hex(color), side))


def prediction_tracks(pred: np.ndarray, target: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """``{"prediction": pred, "ground truth": target}`` (positions (T, J, 3)); target may be None."""
    tracks = {"prediction": pred}
    if target is not None:
        tracks[GROUND_TRUTH] = target
    return tracks


# --------------------------------------------------------------------------------------- drawing


@dataclass(frozen=True)
class RenderStyle:
    """How a strip or an animation looks: the keyword options of :func:`render_strip` and :func:`render_animation`.

    ``layout``: ``"side"`` (a row of panels, one a track) or ``"overlay"`` (all tracks in one panel);
    ``up``: the signed data axis that points up; ``panel_px``: a square panel's pixels (None: 300 for
    a strip, 320 for an animation); ``elev``, ``azim``: camera angles in degrees (``azim=None``: across
    the motion); ``colors``: ``{label: colour}`` over :meth:`track_colors`; ``joint_names``: left limbs in
    the full colour, centre and right ones lighter.
    """

    layout: str = "side"
    up: str = "+y"
    panel_px: int | None = None
    dpi: int = 100
    elev: float = 15.0
    azim: float | None = None
    linewidth: float = 2.0
    colors: Mapping[str, str] | None = None
    joint_names: Sequence[str] | None = None

    def track_colors(self, labels: Sequence[str]) -> dict[str, str]:
        """The colour of each track: the style's own, else the palette's (``viz.colors.track_colors``)."""
        return {**track_colors(labels), **{k: v for k, v in (self.colors or {}).items() if k in labels}}

    def figure(self, num_rows: int, num_cols: int, *, panel_px: int) -> Figure:
        """An Agg figure of ``num_rows × num_cols`` panels without margins (``panel_px`` unless the style sets it)."""
        px = self.panel_px or panel_px
        fig = Figure(figsize=(num_cols * px / self.dpi, num_rows * px / self.dpi), dpi=self.dpi)
        FigureCanvasAgg(fig)
        fig.subplots_adjust(left=0, right=1, bottom=0, top=1, wspace=0, hspace=0)
        return fig


class _Scene:
    """Tracks in plot coordinates, the panel layout, fixed limits, and one set of lines per panel."""

    def __init__(self, tracks, *, parents, seed, style: RenderStyle, futures=None):
        if not tracks:
            raise InputError("nothing to render: no tracks")
        if style.layout not in ("side", "overlay"):
            raise InputError(f"layout must be 'side' or 'overlay', got {style.layout!r}")
        self.style = style
        joint_names, up = style.joint_names, style.up
        rot = view_rotation(up)
        self.parents = tuple(parents)
        self.tracks = {k: self._check(v, k) @ rot.T for k, v in tracks.items()}
        lengths = {v.shape[0] for v in self.tracks.values()}
        if len(lengths) != 1:
            raise InputError(f"tracks differ in length: { {k: v.shape[0] for k, v in self.tracks.items()} }")
        self.num_frames = lengths.pop()
        self.seed = None if seed is None else self._check(seed, "seed") @ rot.T
        self.futures = {}
        for label, arr in (futures or {}).items():
            if label not in self.tracks:
                raise InputError(f"futures of {label!r}, which is no track ({list(self.tracks)})")
            arr = np.asarray(arr, dtype=np.float64)
            if arr.ndim != 4 or arr.shape[1:] != self.tracks[label].shape or not np.isfinite(arr).all():
                raise InputError(
                    f"futures of {label}: (K, {self.num_frames}, {len(self.parents)}, 3) finite positions expected, "
                    f"got {arr.shape}"
                )
            self.futures[label] = arr @ rot.T
        self.colors = style.track_colors(list(self.tracks))
        self.rows = [[k] for k in self.tracks] if style.layout == "side" else [list(self.tracks)]
        every = np.concatenate(
            [v.reshape(-1, 3) for v in self.tracks.values()]
            + ([self.seed.reshape(-1, 3)] if self.seed is not None else [])
        )
        lo, hi = every.min(axis=0), every.max(axis=0)
        self.center = (lo + hi) / 2
        self.half = max(float((hi - lo).max()) / 2 * 1.05, 1e-3)
        self.floor = float(lo[2])  # the ground: the lowest point of the motion
        if joint_names is not None and len(joint_names) != len(self.parents):
            raise InputError(f"joint_names has {len(joint_names)} names for {len(self.parents)} joints")
        # without names every bone is drawn untinted, as a left one
        sides = joint_sides(joint_names) if joint_names is not None else (LEFT,) * len(self.parents)
        self.bone_sides = [sides[j] for j, p in enumerate(self.parents) if p >= 0]  # a bone: its child's side
        self.bone_pairs = np.array([(p, j) for j, p in enumerate(self.parents) if p >= 0]).reshape(-1, 2)  # (B, 2)
        self.has_sides = RIGHT in self.bone_sides
        self.azim = motion_azimuth(tracks, up=up)

    def _check(self, positions, label):
        arr = np.asarray(positions, dtype=np.float64)
        if arr.ndim != 3 or arr.shape[1:] != (len(self.parents), 3):
            raise InputError(f"{label}: positions must have shape (T, {len(self.parents)}, 3), got {arr.shape}")
        if not np.isfinite(arr).all():
            raise InputError(f"{label}: positions hold NaN or Inf")
        return arr

    def setup_axes(self, ax):
        c, h = self.center, self.half
        ax.set_xlim(c[0] - h, c[0] + h)
        ax.set_ylim(c[1] - h, c[1] + h)
        ax.set_zlim(c[2] - h, c[2] + h)
        ax.set_box_aspect((1, 1, 1), zoom=1.35)
        ax.view_init(elev=self.style.elev, azim=self.azim if self.style.azim is None else self.style.azim)
        ax.set_axis_off()
        for k in np.linspace(-h, h, 7):  # the ground: a grey grid under the lowest point
            ax.plot([c[0] - h, c[0] + h], [c[1] + k, c[1] + k], [self.floor] * 2, color="0.82", linewidth=0.6)
            ax.plot([c[0] + k, c[0] + k], [c[1] - h, c[1] + h], [self.floor] * 2, color="0.82", linewidth=0.6)

    def bones(self, ax, color):
        """One Line3D per bone, to be updated with :meth:`draw`."""
        lines = [
            ax.plot([0, 0], [0, 0], [0, 0], linewidth=self.style.linewidth, solid_capstyle="round")[0]
            for j, p in enumerate(self.parents)
            if p >= 0
        ]
        self.set_color(lines, color)
        return lines

    def draw(self, lines, pose):
        """Put the bone lines of ``pose`` (J, 3) into ``lines``."""
        k = 0
        for j, p in enumerate(self.parents):
            if p < 0:
                continue
            seg = pose[[p, j]]
            lines[k].set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])
            k += 1

    def panel_label(self, labels) -> str:
        """The names of a panel's tracks, a track of K futures named as the best of them."""
        return " / ".join(
            f"{k} (best of {len(self.futures[k])}; all faint)" if k in self.futures else k for k in labels
        )

    def faint(self, ax, label):
        """The K futures of track ``label`` as one faint line collection (None without futures), to draw_faint."""
        if label not in self.futures:
            return None
        colors = [_tint(self.colors[label], side) for side in self.bone_sides] * len(self.futures[label])
        lines = Line3DCollection([], colors=colors, alpha=FUTURE_ALPHA, linewidths=0.6 * self.style.linewidth)
        ax.add_collection3d(lines, autolim=False)  # the limits are the scene's, fixed
        return lines

    def draw_faint(self, lines, label, frame):
        """Put every future's bones at ``frame`` into the collection of :meth:`faint`."""
        if lines is None:
            return
        poses = self.futures[label][:, frame]  # (K, J, 3)
        lines.set_segments(poses[:, self.bone_pairs].reshape(-1, 2, 3))  # (K · bones, 2, 3), future by future

    def set_color(self, lines, color):
        for line, side in zip(lines, self.bone_sides):
            line.set_color(_tint(color, side))

    def legend(self, fig) -> None:
        if self.has_sides:
            fig.text(0.995, 0.995, SIDE_LEGEND, ha="right", va="top", fontsize=7, color="0.3")


def render_strip(
    path: str | Path,
    tracks: Mapping[str, np.ndarray],
    *,
    parents: Sequence[int],
    seed: np.ndarray | None = None,
    every: int = 5,
    fps: float | None = None,
    futures: Mapping[str, np.ndarray] | None = None,
    **style,
) -> Path:
    """A PNG strip: the last seed pose (if ``seed`` (Ts, J, 3) is given), then every ``every``-th frame.

    ``tracks``: ``{label: positions (T, J, 3)}``. The frames shown are ``every-1, 2·every-1, ...``
    (1-based multiples of ``every``) after a seed, ``0, every, ...`` without one, plus the last frame.
    The image is exactly ``(columns · panel_px) × (rows · panel_px)`` pixels; rows = tracks for
    ``layout="side"``, 1 for ``"overlay"``. ``fps`` labels the columns in ms instead of frame numbers.
    ``futures``: ``{label: (K, T, J, 3)}`` K futures of a track, drawn faint under it.
    ``style``: the fields of :class:`RenderStyle` (``layout``, ``up``, ``colors``, ``joint_names``, ...).
    """
    path = Path(path)
    scene = _Scene(tracks, parents=parents, seed=seed, style=RenderStyle(**style), futures=futures)
    if every < 1:
        raise InputError(f"every must be at least 1, got {every}")
    first = every - 1 if scene.seed is not None else 0  # after a seed, frame 0 is already one step ahead
    frames = list(range(first, scene.num_frames, every))
    if not frames or frames[-1] != scene.num_frames - 1:
        frames.append(scene.num_frames - 1)
    columns = ([None] if scene.seed is not None else []) + frames  # None: the last seed pose
    fig = scene.style.figure(len(scene.rows), len(columns), panel_px=300)
    for r, labels in enumerate(scene.rows):
        for c, frame in enumerate(columns):
            ax = fig.add_subplot(len(scene.rows), len(columns), r * len(columns) + c + 1, projection="3d")
            scene.setup_axes(ax)
            if frame is None:
                scene.draw(scene.bones(ax, SEED_COLOR), scene.seed[-1])
                caption = "seed"
            else:
                for label in labels:
                    scene.draw_faint(scene.faint(ax, label), label, frame)
                    scene.draw(scene.bones(ax, scene.colors[label]), scene.tracks[label][frame])
                step = frame + (1 if scene.seed is not None else 0)  # time after the last seed frame, or since frame 0
                caption = f"{ms_at_frame(step, fps)} ms" if fps else f"frame {step}"
            ax.text2D(0.5, 0.02, caption, transform=ax.transAxes, ha="center", fontsize=8)
            if c == 0:
                ax.text2D(0.02, 0.95, scene.panel_label(labels), transform=ax.transAxes, fontsize=8, va="top")
    scene.legend(fig)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=scene.style.dpi)
    return path


def ffmpeg_path() -> str | None:
    """The ffmpeg executable matplotlib would use, or the one bundled with ``imageio-ffmpeg``; None if neither."""
    configured = matplotlib.rcParams["animation.ffmpeg_path"]
    found = shutil.which(configured)
    if found:
        return found
    try:
        import imageio_ffmpeg  # optional: pip install posecast[video]
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return None


def render_animation(
    path: str | Path,
    tracks: Mapping[str, np.ndarray],
    *,
    parents: Sequence[int],
    fps: float,
    seed: np.ndarray | None = None,
    futures: Mapping[str, np.ndarray] | None = None,
    **style,
) -> Path:
    """A GIF (``.gif``, Pillow) or MP4 (``.mp4``, needs ffmpeg) of the seed frames then the tracks.

    Panels are laid out side by side (one a track) or overlaid. The animation has ``Ts + T``
    frames, drawn at ``fps``: during the seed every panel shows the seed in black. Pillow merges
    consecutive identical frames of a GIF into one longer frame. ``futures``: as :func:`render_strip` takes them
    (hidden during the seed). ``style``: the fields of :class:`RenderStyle`.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InputError(f"{path}: animations are written as .gif or .mp4, got {suffix!r}")
    exe = ffmpeg_path() if suffix == ".mp4" else None
    if suffix == ".mp4" and exe is None:
        raise InputError(
            f"{path}: MP4 needs an ffmpeg encoder; install ffmpeg or `pip install imageio-ffmpeg`, or write a .gif"
        )
    scene = _Scene(tracks, parents=parents, seed=seed, style=RenderStyle(**style), futures=futures)
    num_seed = 0 if scene.seed is None else scene.seed.shape[0]
    fig = scene.style.figure(1, len(scene.rows), panel_px=320)
    panels = []
    for c, labels in enumerate(scene.rows):
        ax = fig.add_subplot(1, len(scene.rows), c + 1, projection="3d")
        scene.setup_axes(ax)
        ax.text2D(0.02, 0.95, scene.panel_label(labels), transform=ax.transAxes, fontsize=8, va="top")
        caption = ax.text2D(0.5, 0.02, "", transform=ax.transAxes, ha="center", fontsize=8)
        faint = [scene.faint(ax, k) for k in labels]
        panels.append((labels, [scene.bones(ax, scene.colors[k]) for k in labels], faint, caption))

    def update(i):
        for labels, line_sets, faint, caption in panels:
            for label, lines, futures in zip(labels, line_sets, faint):
                if futures is not None:
                    futures.set_visible(i >= num_seed)
                    if i >= num_seed:
                        scene.draw_faint(futures, label, i - num_seed)
                if i < num_seed:
                    scene.set_color(lines, SEED_COLOR)
                    scene.draw(lines, scene.seed[i])
                else:
                    scene.set_color(lines, scene.colors[label])
                    scene.draw(lines, scene.tracks[label][i - num_seed])
            t = i - num_seed + (1 if num_seed else 0)  # after a seed: ms past its last frame; else since frame 0
            caption.set_text(f"seed {i + 1}/{num_seed}" if i < num_seed else f"+{ms_at_frame(t, fps)} ms")
        return []

    scene.legend(fig)
    anim = animation.FuncAnimation(fig, update, frames=num_seed + scene.num_frames, blit=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        writer = animation.PillowWriter(fps=fps)
        anim.save(path, writer=writer, dpi=scene.style.dpi)
    else:
        with matplotlib.rc_context({"animation.ffmpeg_path": exe}):
            anim.save(
                path,
                writer=animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"]),
                dpi=scene.style.dpi,
            )
    return path


def render(
    path: str | Path, tracks: Mapping[str, np.ndarray], *, parents: Sequence[int], fps: float, **options
) -> Path:
    """Write a strip (``.png``) or an animation (``.gif``, ``.mp4``), chosen by the suffix of ``path``.

    ``options`` go to :func:`render_strip` or :func:`render_animation` (``seed``, ``layout``, ``up``, ...).
    """
    suffix = Path(path).suffix.lower()
    if suffix == ".png":
        return render_strip(path, tracks, parents=parents, fps=fps, **options)
    if suffix in (".gif", ".mp4"):
        options.pop("every", None)
        return render_animation(path, tracks, parents=parents, fps=fps, **options)
    raise InputError(f"{path}: output must be .png, .gif or .mp4, got {suffix!r}")
