"""BioVision Hierarchy (BVH): write any posecast sequence, read any BVH file (CMU's BVH release included).

File layout, field by field
---------------------------
- ``HIERARCHY``, then one ``ROOT name { ... }`` block. A block holds ``OFFSET x y z`` (the joint's
  position in its parent's frame at rest), ``CHANNELS n c1 .. cn`` (``n`` = 3 or 6; names among
  ``Xposition Yposition Zposition Xrotation Yrotation Zrotation``, any order), then nested
  ``JOINT name { ... }`` blocks and/or one ``End Site { OFFSET x y z }`` (a leaf tip, no channels).
- ``MOTION``, ``Frames: N``, ``Frame Time: dt`` (seconds), then N lines of floats: the channels of
  every joint in the order the blocks appear in the hierarchy. Angles are in degrees.
- Rotation channels compose in the order they are listed, with column vectors:
  ``Zrotation Xrotation Yrotation`` means ``R = Rz(a) @ Rx(b) @ Ry(c)`` (intrinsic Z-X-Y, roma's
  uppercase convention ``"ZXY"``). A joint's global rotation is ``G = G_parent @ R`` and its
  position ``p = p_parent + G_parent @ offset`` (right composition).
- Root position channels hold the root's position itself (the OFFSET is its rest value; Blender
  reads them this way). posecast writes a zero root OFFSET so every reader agrees.

posecast mapping
----------------
:func:`write_bvh` writes every joint of a posecast :class:`~posecast.skeleton.Skeleton` as a
``JOINT`` with three rotation channels (the root with six) and gives each leaf an ``End Site``. A
``"left"`` skeleton (H3.6M, row vectors: ``G_j = R_j @ G_parent``) stores the transpose of each
local rotation, which is the same rotation in column-vector form. :func:`read_bvh` undoes this when
the file's joint names and parents are those of a preset, so a written file reads back as the
same :class:`~posecast.data.motion.Motion` (``skeleton="smpl"`` or ``"h36m"``); any other file
reads as ``skeleton="bvh"`` with its own hierarchy (:meth:`BvhMotion.to_skeleton`).

BVH datasets (``posecast prepare bvh``)
---------------------------------------
:func:`dataset_skeleton` turns a file's hierarchy into the skeleton a store records: offsets in
*thigh units* (divided by the length of the first leg bone, hip → knee: the OFFSET of the knee
joint, found by :func:`thigh_unit`), the root offset zeroed (metrics place the root at the origin:
docs/skeletons.md#composition-and-forward-kinematics), right composition, and as major joints every joint
but the root (each BVH joint has rotation channels; End Sites have none) or a given list.
:func:`hierarchy_difference` says where two files' hierarchies differ, so a dataset whose files do not
share one skeleton is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from posecast.data.motion import Motion, capture_fps_problem
from posecast.errors import InputError, require_file
from posecast.fileio import atomic_write_text
from posecast.skeleton import SKELETON_NAMES, Skeleton, get_skeleton

if TYPE_CHECKING:  # imported where rotations are computed: registering the dataset needs no torch
    import torch

__all__ = [
    "BvhMotion",
    "read_bvh",
    "write_bvh",
    "BVH_ROTATION_ORDERS",
    "thigh_unit",
    "dataset_skeleton",
    "hierarchy_difference",
]

_AXES = "XYZ"
#: every allowed rotation channel order (the letters in the order the channels are listed).
BVH_ROTATION_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
_POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
_ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")


@dataclass
class BvhMotion(Motion):
    """A :class:`Motion` read from a BVH file, with the file's own hierarchy.

    ``expmap`` (T, J, 3): local rotations in the composition of ``skeleton`` (``"right"`` for a
    plain BVH file, ``"left"`` for one that matched the H3.6M preset). ``trans`` (T, 3): root
    position channels (None where the root has none), in file units.
    ``joint_names``, ``parents`` (−1 for the root), ``offsets`` (J, 3) in file units, ``end_sites``
    {joint: (3,) offset of its End Site}, ``channels`` the channel names of each joint.
    """

    joint_names: tuple[str, ...] = ()
    parents: tuple[int, ...] = ()
    offsets: np.ndarray | None = None
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)
    channels: tuple[tuple[str, ...], ...] = ()

    def to_skeleton(self, *, unit: float = 1.0, name: str | None = None) -> Skeleton:
        """The file's hierarchy as a posecast :class:`Skeleton` (offsets divided by ``unit``).

        Every joint counts as a major joint; composition is that of ``expmap`` (``meta["composition"]``).
        """
        offsets = np.asarray(self.offsets, dtype=np.float64) / unit
        return Skeleton(
            name=name or self.skeleton,
            joint_names=tuple(self.joint_names),
            parents=tuple(self.parents),
            offsets=tuple(map(tuple, offsets.tolist())),
            major_joints=tuple(range(len(self.parents))),
            composition=self.meta.get("composition", "right"),
        )


# ----------------------------------------------------------------------------------------- write


def write_bvh(
    path: str | Path,
    expmap: np.ndarray | torch.Tensor,
    *,
    skeleton: Skeleton | str,
    fps: float,
    trans: np.ndarray | torch.Tensor | None = None,
    scale: float = 1.0,
    rotation_order: str = "ZYX",
) -> Path:
    """Write local rotations ``expmap`` (T, J, 3) of every joint of ``skeleton`` as a BVH file.

    ``trans`` (T, 3): root positions in the skeleton's units (thigh units for the presets), or None
    for a root fixed at the origin. ``scale`` multiplies offsets and positions (e.g. 36.556 turns
    SMPL thigh units into cm). ``rotation_order``: the order of the rotation channels, one of
    :data:`BVH_ROTATION_ORDERS`. Returns the path written.
    """
    import torch

    from posecast.rotations import expmap_to_rotmat

    path = Path(path)
    skel = get_skeleton(skeleton) if isinstance(skeleton, str) else skeleton
    order = rotation_order.upper()
    if order not in BVH_ROTATION_ORDERS:
        raise InputError(f"{path}: rotation order {rotation_order!r} is not one of {list(BVH_ROTATION_ORDERS)}")
    rot = torch.as_tensor(np.asarray(expmap), dtype=torch.float64)
    if rot.ndim != 3 or rot.shape[1:] != (skel.num_joints, 3):
        raise InputError(
            f"{path}: expmap must have shape (T, {skel.num_joints}, 3) for skeleton {skel.name!r}, "
            f"got {tuple(rot.shape)}"
        )
    if not torch.isfinite(rot).all():
        raise InputError(f"{path}: expmap holds NaN or Inf")
    num_frames = rot.shape[0]
    root_pos = np.zeros((num_frames, 3))
    if trans is not None:
        root_pos = np.asarray(trans, dtype=np.float64).reshape(-1, 3)
        if root_pos.shape != (num_frames, 3):
            raise InputError(f"{path}: trans must have shape ({num_frames}, 3), got {np.shape(trans)}")
    if not fps > 0:
        raise InputError(f"{path}: fps must be positive, got {fps}")

    local = expmap_to_rotmat(rot)  # (T, J, 3, 3)
    if skel.composition == "left":
        local = local.transpose(-1, -2)  # row-vector rotation → the same rotation for column vectors
    import roma  # here: its import costs about a second (torch._dynamo)

    euler = torch.rad2deg(roma.rotmat_to_euler(order, local)).numpy()  # (T, J, 3), listed order
    # MOTION columns follow the hierarchy's depth-first order, not posecast's joint order.
    motion = np.concatenate([root_pos * scale, euler[:, _depth_first(skel)].reshape(num_frames, -1)], axis=1)

    lines = ["HIERARCHY"]
    _write_joint(lines, skel, 0, depth=0, order=order, scale=scale)
    lines += ["MOTION", f"Frames: {num_frames}", f"Frame Time: {1.0 / fps:.8f}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in motion]
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


def _depth_first(skel: Skeleton) -> list[int]:
    """Joint indices in the order :func:`_write_joint` visits them."""
    order: list[int] = []

    def visit(j: int) -> None:
        order.append(j)
        for c, p in enumerate(skel.parents):
            if p == j:
                visit(c)

    visit(0)
    return order


def _write_joint(lines: list[str], skel: Skeleton, j: int, *, depth: int, order: str, scale: float) -> None:
    pad = "  " * depth
    rotation = [f"{axis}rotation" for axis in order]
    if skel.parents[j] < 0:
        lines += [f"{pad}ROOT {skel.joint_names[j]}", f"{pad}{{", f"{pad}  OFFSET 0.000000 0.000000 0.000000"]
        lines.append(f"{pad}  CHANNELS 6 {' '.join(_POSITION_CHANNELS + tuple(rotation))}")
    else:
        lines += [
            f"{pad}JOINT {skel.joint_names[j]}",
            f"{pad}{{",
            f"{pad}  OFFSET {_fmt(np.asarray(skel.offsets[j]) * scale)}",
        ]
        lines.append(f"{pad}  CHANNELS 3 {' '.join(rotation)}")
    children = [c for c, p in enumerate(skel.parents) if p == j]
    for c in children:
        _write_joint(lines, skel, c, depth=depth + 1, order=order, scale=scale)
    if not children:
        # A tip for the leaf: a quarter of its own bone, so viewers draw it with a length.
        tip = 0.25 * np.asarray(skel.offsets[j]) * scale
        lines += [f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {_fmt(tip)}", f"{pad}  }}"]
    lines.append(f"{pad}}}")


def _fmt(v: np.ndarray) -> str:
    return " ".join(f"{x:.6f}" for x in v)


# ------------------------------------------------------------------------------------------ read


class _Lines:
    """The file's non-empty lines with their 1-based numbers, for messages that name the line."""

    def __init__(self, path: Path, text: str):
        self.path = path
        self.items = [(n, ln.split()) for n, ln in enumerate(text.splitlines(), start=1) if ln.strip()]
        self.pos = 0

    def error(self, message: str, line: int | None = None) -> InputError:
        if line is None:
            line = self.items[min(self.pos, len(self.items) - 1)][0] if self.items else 1
        return InputError(f"{self.path}:{line}: {message}")

    def next(self, what: str) -> tuple[int, list[str]]:
        if self.pos >= len(self.items):
            raise InputError(f"{self.path}: unexpected end of file, expected {what}")
        item = self.items[self.pos]
        self.pos += 1
        return item

    def peek(self) -> list[str] | None:
        return self.items[self.pos][1] if self.pos < len(self.items) else None


@dataclass
class _Joint:
    name: str
    parent: int
    offset: np.ndarray
    channels: tuple[str, ...] = ()
    end_site: np.ndarray | None = None


def read_bvh(path: str | Path, *, match_preset: bool = True) -> BvhMotion:
    """Read a BVH file → :class:`BvhMotion`: hierarchy, local rotations (exp-map), root positions.

    Any rotation channel order; 3 or 6 channels a joint (position channels of non-root joints are
    checked and kept in ``meta["joint_positions"]`` {joint: (T, 3)} but not applied). Raises
    :class:`InputError` naming file and line for a missing file, bad syntax, a channel count that
    does not match, a wrong frame count, or NaN/Inf values.
    ``match_preset``: a file with the joints of a preset (as :func:`write_bvh` writes them) comes
    back in that preset's joint order and composition, ``skeleton`` named after it.
    """
    path = Path(path)
    require_file(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read: {err}") from None
    src = _Lines(path, text)
    line, words = src.next("HIERARCHY")
    if words != ["HIERARCHY"]:
        raise src.error(f"expected HIERARCHY, got {' '.join(words)!r}", line)
    joints: list[_Joint] = []
    line, words = src.next("ROOT")
    if len(words) != 2 or words[0] != "ROOT":
        raise src.error(f"expected 'ROOT name', got {' '.join(words)!r}", line)
    _read_block(src, joints, words[1], parent=-1)
    if src.peek() and src.peek()[0] == "ROOT":
        raise src.error("more than one ROOT is not supported")
    seen = set()
    for joint in joints:
        if joint.name in seen:
            raise InputError(f"{path}: joint name {joint.name!r} occurs twice; each joint needs its own name")
        seen.add(joint.name)
    fps, table = _read_motion(src, joints)
    return _to_motion(path, joints, fps, table, match_preset=match_preset)


_MAX_DEPTH = 256  # joints deep; a body has about 10, and Python's recursion would give out near 1000


def _read_block(src: _Lines, joints: list[_Joint], name: str, *, parent: int, depth: int = 0) -> None:
    if depth > _MAX_DEPTH:
        raise src.error(f"joint {name!r} is nested more than {_MAX_DEPTH} levels deep; not a body hierarchy")
    line, words = src.next("{")
    if words != ["{"]:
        raise src.error(f"expected '{{' after joint {name!r}, got {' '.join(words)!r}", line)
    index = len(joints)
    joint = _Joint(name=name, parent=parent, offset=np.zeros(3))
    joints.append(joint)
    line, words = src.next("OFFSET")
    joint.offset = _floats(src, words, "OFFSET", 3, line)
    while True:
        line, words = src.next("'}'")
        key = words[0]
        if key == "}":
            if len(words) != 1:
                raise src.error(f"unexpected text after '}}': {' '.join(words[1:])!r}", line)
            if not joint.channels:
                raise src.error(f"joint {name!r} has no CHANNELS line", line)
            return
        if key == "CHANNELS":
            joint.channels = _channels(src, words, line, root=parent < 0)
        elif key == "JOINT":
            if len(words) != 2:
                raise src.error(f"expected 'JOINT name', got {' '.join(words)!r}", line)
            _read_block(src, joints, words[1], parent=index, depth=depth + 1)
        elif key == "End" and words[1:] == ["Site"]:
            joint.end_site = _read_end_site(src)
        else:
            raise src.error(f"unexpected {' '.join(words)!r} in joint {name!r}", line)


def _read_end_site(src: _Lines) -> np.ndarray:
    line, words = src.next("{")
    if words != ["{"]:
        raise src.error(f"expected '{{' after End Site, got {' '.join(words)!r}", line)
    line, words = src.next("OFFSET")
    offset = _floats(src, words, "OFFSET", 3, line)
    line, words = src.next("'}'")
    if words != ["}"]:
        raise src.error(f"expected '}}' closing End Site, got {' '.join(words)!r}", line)
    return offset


def _floats(src: _Lines, words: list[str], key: str, n: int, line: int) -> np.ndarray:
    if words[0] != key or len(words) != n + 1:
        raise src.error(f"expected '{key}' and {n} numbers, got {' '.join(words)!r}", line)
    try:
        values = np.array([float(w) for w in words[1:]])
    except ValueError:
        raise src.error(f"{key} values are not numbers: {' '.join(words[1:])!r}", line) from None
    if not np.isfinite(values).all():
        raise src.error(f"{key} holds NaN or Inf", line)
    return values


def _channels(src: _Lines, words: list[str], line: int, *, root: bool) -> tuple[str, ...]:
    try:
        n = int(words[1])
    except (IndexError, ValueError):
        raise src.error(f"expected 'CHANNELS n names...', got {' '.join(words)!r}", line) from None
    names = tuple(words[2:])
    if len(names) != n:
        raise src.error(f"CHANNELS declares {n} channels but names {len(names)}", line)
    if n not in (3, 6):
        raise src.error(f"expected 3 or 6 channels, got {n}", line)
    known = set(_POSITION_CHANNELS + _ROTATION_CHANNELS)
    unknown = [c for c in names if c not in known]
    if unknown or len(set(names)) != n:
        raise src.error(f"bad channel names {' '.join(names)!r}", line)
    rotations = [c for c in names if c in _ROTATION_CHANNELS]
    if len(rotations) != 3:
        raise src.error(f"expected three rotation channels, got {' '.join(names)!r}", line)
    return names


def _read_motion(src: _Lines, joints: list[_Joint]) -> tuple[float, np.ndarray]:
    line, words = src.next("MOTION")
    if words != ["MOTION"]:
        raise src.error(f"expected MOTION, got {' '.join(words)!r}", line)
    line, words = src.next("Frames:")
    if words[0] != "Frames:" or len(words) != 2 or not words[1].isdigit():
        raise src.error(f"expected 'Frames: N', got {' '.join(words)!r}", line)
    num_frames = int(words[1])
    line, words = src.next("Frame Time:")
    if words[:2] != ["Frame", "Time:"] or len(words) != 3:
        raise src.error(f"expected 'Frame Time: seconds', got {' '.join(words)!r}", line)
    try:
        frame_time = float(words[2])
    except ValueError:
        raise src.error(f"Frame Time is not a number: {words[2]!r}", line) from None
    if not (math.isfinite(frame_time) and frame_time > 0):
        raise src.error(f"Frame Time must be positive, got {words[2]}", line)
    problem = capture_fps_problem(1.0 / frame_time)
    if problem is not None:
        raise src.error(f"Frame Time {words[2]} s: {problem}", line)
    width = sum(len(j.channels) for j in joints)
    rows = src.items[src.pos :]
    if len(rows) != num_frames:
        where = rows[-1][0] if rows else line
        raise src.error(f"'Frames: {num_frames}' but {len(rows)} frame lines follow", where)
    table = np.empty((num_frames, width))
    for t, (line, values) in enumerate(rows):
        if len(values) != width:
            raise src.error(f"frame {t} has {len(values)} values, the hierarchy has {width} channels", line)
        try:
            table[t] = [float(v) for v in values]
        except ValueError:
            raise src.error(f"frame {t} holds a value that is not a number", line) from None
        if not np.isfinite(table[t]).all():
            raise src.error(f"frame {t} holds NaN or Inf", line)
    if num_frames == 0:
        raise src.error("no frames", line)
    return 1.0 / frame_time, table


def _to_motion(path: Path, joints: list[_Joint], fps: float, table: np.ndarray, *, match_preset: bool) -> BvhMotion:
    num_frames, num_joints = table.shape[0], len(joints)
    import roma  # here: its import costs about a second (torch._dynamo)
    import torch

    from posecast.rotations import rotmat_to_expmap

    local = torch.eye(3, dtype=torch.float64).repeat(num_frames, num_joints, 1, 1)
    trans = None
    joint_positions = {}
    col = 0
    for j, joint in enumerate(joints):
        block = table[:, col : col + len(joint.channels)]
        col += len(joint.channels)
        if not joint.channels:
            continue
        rot_cols = [k for k, c in enumerate(joint.channels) if c in _ROTATION_CHANNELS]
        axes = "".join(joint.channels[k][0] for k in rot_cols)  # listed order = intrinsic order
        angles = torch.deg2rad(torch.as_tensor(block[:, rot_cols]))
        local[:, j] = roma.euler_to_rotmat(axes, angles)
        pos_cols = [k for k, c in enumerate(joint.channels) if c in _POSITION_CHANNELS]
        if pos_cols:
            pos = np.zeros((num_frames, 3))
            for k in pos_cols:
                pos[:, _AXES.index(joint.channels[k][0])] = block[:, k]
            if j == 0:
                trans = pos
            else:
                joint_positions[j] = pos
    names = tuple(j.name for j in joints)
    parents = tuple(j.parent for j in joints)
    preset, order = _matching_preset(names, parents) if match_preset else (None, [])
    composition = "right"
    if preset is not None:
        # Files keep joints in depth-first order; put them back in the preset's joint order.
        local, joints = local[:, order], [joints[k] for k in order]
        joint_positions = {order.index(k): v for k, v in joint_positions.items()}
        names, parents = get_skeleton(preset).joint_names, get_skeleton(preset).parents
        if get_skeleton(preset).composition == "left":
            local = local.transpose(-1, -2)  # back to H3.6M's row-vector convention
            composition = "left"
    meta = {
        "source": str(path),
        "source_fps": fps,
        "source_frames": len(table),
        "composition": composition,
        "joint_positions": joint_positions,
        "root_offset": joints[0].offset,
    }
    return BvhMotion(
        expmap=rotmat_to_expmap(local).numpy(),
        trans=trans,
        fps=fps,
        skeleton=preset or "bvh",
        meta=meta,
        joint_names=names,
        parents=parents,
        offsets=np.stack([j.offset for j in joints]),
        end_sites={j: jt.end_site for j, jt in enumerate(joints) if jt.end_site is not None},
        channels=tuple(j.channels for j in joints),
    )


def _matching_preset(names: tuple[str, ...], parents: tuple[int, ...]) -> tuple[str | None, list[int]]:
    """The preset whose joints have these names and the same parent of each, and the permutation
    ``order`` (preset joint k is file joint ``order[k]``); ``(None, [])`` if none matches."""
    position = {n: k for k, n in enumerate(names)}
    parent_names = {n: (names[p] if p >= 0 else None) for n, p in zip(names, parents)}
    for name in SKELETON_NAMES:
        skel = get_skeleton(name)
        if set(skel.joint_names) != set(names) or len(names) != len(set(names)):
            continue
        wanted = {n: (skel.joint_names[p] if p >= 0 else None) for n, p in zip(skel.joint_names, skel.parents)}
        if wanted == parent_names:
            return name, [position[n] for n in skel.joint_names]
    return None, []


# -------------------------------------------------------------------------------- BVH datasets

# A joint named like this sits at the hip; its first child is the knee (CMU "LeftUpLeg" → "LeftLeg").
_THIGH_NAMES = ("upleg", "up_leg", "upperleg", "upper_leg", "thigh", "femur")
_KNEE_NAMES = ("knee",)  # SMPL "l_knee", Mixamo-style "LeftKnee"


def thigh_unit(motion: BvhMotion, *, knee: str | None = None) -> tuple[str, float]:
    """(knee joint name, length of its OFFSET in file units): the first leg bone, hip → knee.

    ``knee`` names the joint; by default it is the first child of the first joint named like
    ``*UpLeg`` / ``*Thigh`` (hierarchy order), else the first joint named like ``*Knee``.
    """
    where = motion.meta.get("source", "bvh")
    names = list(motion.joint_names)
    if knee is None:
        knee = _find_knee(names, motion.parents)
        if knee is None:
            raise InputError(
                f"{where}: no joint named like *UpLeg, *Thigh or *Knee to measure the thigh with; "
                "name the knee joint (--unit-joint)"
            )
    if knee not in names:
        raise InputError(f"{where}: no joint {knee!r} to measure the thigh with (joints: {', '.join(names)})")
    length = float(np.linalg.norm(np.asarray(motion.offsets)[names.index(knee)]))
    if not length > 1e-9:
        raise InputError(f"{where}: joint {knee!r} has a zero OFFSET; name another knee joint (--unit-joint)")
    return knee, length


def _find_knee(names: list[str], parents: tuple[int, ...]) -> str | None:
    for j, name in enumerate(names):
        if any(k in name.lower() for k in _THIGH_NAMES):
            children = [c for c, p in enumerate(parents) if p == j]
            if children:
                return names[children[0]]
    return next((n for n in names if any(k in n.lower() for k in _KNEE_NAMES)), None)


def dataset_skeleton(
    motion: BvhMotion,
    *,
    major_joints: list[str] | tuple[str, ...] | None = None,
    knee: str | None = None,
    name: str = "bvh",
) -> tuple[Skeleton, dict]:
    """The skeleton a BVH store records for the hierarchy of ``motion``, and how it was measured.

    Returns ``(skeleton, {"unit_joint", "unit_length"})``: offsets divided by the thigh
    (:func:`thigh_unit`), root offset zero, major joints ``major_joints`` (names; default every
    joint but the root) in hierarchy order.
    """
    where = motion.meta.get("source", "bvh")
    if motion.meta.get("composition", "right") != "right":
        raise InputError(f"{where}: read it with match_preset=False; a BVH dataset keeps the file's own hierarchy")
    knee, unit = thigh_unit(motion, knee=knee)
    skel = motion.to_skeleton(unit=unit, name=name)
    offsets = [list(o) for o in skel.offsets]
    # protocol: docs/skeletons.md#composition-and-forward-kinematics — the root sits at the origin
    offsets[0] = [0.0, 0.0, 0.0]
    majors = _major_indices(skel, major_joints, where=where)
    skel = replace(skel, offsets=tuple(map(tuple, offsets)), major_joints=majors)
    return skel, {"unit_joint": knee, "unit_length": unit}


def _major_indices(skel: Skeleton, names: list[str] | tuple[str, ...] | None, *, where: str) -> tuple[int, ...]:
    if names is None:
        return tuple(range(1, skel.num_joints))
    unknown = [n for n in names if n not in skel.joint_names]
    if unknown:
        raise InputError(
            f"{where}: major joints {', '.join(map(repr, unknown))} are not in the hierarchy "
            f"(joints: {', '.join(skel.joint_names)})"
        )
    index = sorted({skel.joint_names.index(n) for n in names})
    if 0 in index:
        raise InputError(
            f"{where}: the root {skel.joint_names[0]!r} cannot be a major joint "
            "(every metric sets the root's rotation to the identity)"
        )
    if not index:
        raise InputError(f"{where}: no major joints given")
    return tuple(index)


def hierarchy_difference(motion: BvhMotion, reference: BvhMotion, *, atol: float = 1e-4) -> str | None:
    """Where the hierarchy of ``motion`` first differs from ``reference`` (joint names, parents,
    non-root offsets within ``atol`` file units, in hierarchy order), or None if it is the same."""
    a_names, b_names = motion.joint_names, reference.joint_names
    for j in range(max(len(a_names), len(b_names))):
        if j >= len(a_names):
            return f"joint {j} {b_names[j]!r} of the reference is missing"
        if j >= len(b_names):
            return f"joint {j} {a_names[j]!r} is not in the reference"
        if a_names[j] != b_names[j]:
            return f"joint {j} is {a_names[j]!r}, the reference has {b_names[j]!r}"
        if motion.parents[j] != reference.parents[j]:
            return f"joint {a_names[j]!r} has another parent than in the reference"
        a, b = np.asarray(motion.offsets[j]), np.asarray(reference.offsets[j])
        if j > 0 and not np.allclose(a, b, atol=atol, rtol=0):
            return f"joint {a_names[j]!r} has OFFSET {_fmt(a)}, the reference {_fmt(b)}"
    return None
