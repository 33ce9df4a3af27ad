"""The kinematic tree: parents, bone offsets, major joints, composition order, and forward kinematics."""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from posecast.errors import InputError, unknown_name
from posecast.rotations.sizes import REPRESENTATION_SIZES
from posecast.skeleton.sides import joint_sides, mirror_joints

if TYPE_CHECKING:  # torch is imported by the methods that compute: preset names and sizes need none
    import torch

__all__ = [
    "Skeleton",
    "SMPL",  # noqa: F822 — SMPL and H36M are built on first access by the module __getattr__
    "H36M",  # noqa: F822
    "get_skeleton",
    "SKELETON_NAMES",
    "skeleton_from_dict",
    "resolve_skeleton",
    "REPRESENTATIONS",
    "skeletons_from_json",
]

#: values a joint of each representation of the network vector: the rotations, and ``xyz``
#: (joint positions; the skeleton decides which joints, :meth:`Skeleton.modelled_joints`).
REPRESENTATIONS = {**REPRESENTATION_SIZES, "xyz": 3}


@dataclass(frozen=True)
class Skeleton:
    """A kinematic tree.

    ``composition`` says how a joint's global rotation is built (skeletons.json):
    ``"right"``: ``G_j = G_parent @ R_j`` and ``p_j = p_parent + G_parent @ offset_j`` (SMPL);
    ``"left"`` (row vectors): ``G_j = R_j @ G_parent`` and ``p_j = p_parent + offset_jᵀ @ G_parent`` (H3.6M).
    Offsets are in thigh units. The root sits at the origin for every metric
    (docs/skeletons.md#composition-and-forward-kinematics).

    The 3D-joint protocols (docs/protocols/mpjpe.md#predicted-joints) add: ``position_joints``, the joints a positions
    model predicts (default: every joint but the root); ``coinciding``, ``(joint, twin)`` pairs whose positions are
    copied from the twin before MPJPE; ``mm_per_unit``, millimetres in one offset unit (the thigh length; 1.0 where
    unknown, e.g. BVH stores).

    A skeleton of some joints of another preset names it: ``subset_of`` (its name) and ``subset_joints``
    (joint k is joint ``subset_joints[k]`` of it; H3.6M's 17 positions joints of the 32-joint tree).
    """

    name: str
    joint_names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: tuple[tuple[float, float, float], ...]
    major_joints: tuple[int, ...]
    composition: str
    position_joints: tuple[int, ...] = ()
    coinciding: tuple[tuple[int, int], ...] = ()
    mm_per_unit: float = 1.0
    subset_of: str | None = None
    subset_joints: tuple[int, ...] = ()
    _levels: tuple[tuple[int, ...], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        n = len(self.parents)
        if len(self.joint_names) != n or len(self.offsets) != n:
            raise ValueError(
                f"skeleton {self.name!r}: {n} parents, {len(self.joint_names)} names, {len(self.offsets)} offsets"
            )
        if self.composition not in ("left", "right"):
            raise ValueError(f"skeleton {self.name!r}: composition must be 'left' or 'right', got {self.composition!r}")
        if any(p >= j for j, p in enumerate(self.parents)):
            raise ValueError(f"skeleton {self.name!r}: every parent must come before its child")
        depth = [0] * n
        for j, p in enumerate(self.parents):
            depth[j] = 0 if p < 0 else depth[p] + 1
        levels = tuple(tuple(j for j in range(n) if depth[j] == d) for d in range(max(depth) + 1))
        object.__setattr__(self, "_levels", levels)
        if not self.position_joints:
            object.__setattr__(self, "position_joints", tuple(range(1, n)))
        for joints in (self.major_joints, self.position_joints, [j for pair in self.coinciding for j in pair]):
            if any(not 0 <= j < n for j in joints):
                raise ValueError(f"skeleton {self.name!r}: joint index out of range 0..{n - 1} in {list(joints)}")
        if (self.subset_of is None) != (not self.subset_joints) or len(self.subset_joints) not in (0, n):
            raise ValueError(
                f"skeleton {self.name!r}: subset_of needs one subset joint a joint, got {self.subset_joints}"
            )

    @property
    def num_joints(self) -> int:
        return len(self.parents)

    def same_joints(self, other: Skeleton) -> bool:
        """Same joint names, parents and major joints (offsets may differ): a model of one fits the other."""
        return (self.joint_names, self.parents, self.major_joints) == (
            other.joint_names,
            other.parents,
            other.major_joints,
        )

    def to_dict(self) -> dict:
        """The plain-JSON form :func:`skeleton_from_dict` reads (a store's ``index.json``, a checkpoint)."""
        return {
            "name": self.name,
            "joint_names": list(self.joint_names),
            "parents": list(self.parents),
            "offsets": [list(o) for o in self.offsets],
            "major_joints": list(self.major_joints),
            "composition": self.composition,
            "position_joints": list(self.position_joints),
            "coinciding": [list(pair) for pair in self.coinciding],
            "mm_per_unit": self.mm_per_unit,
            **({"subset_of": self.subset_of, "subset_joints": list(self.subset_joints)} if self.subset_of else {}),
        }

    @cached_property
    def sides(self) -> tuple[int, ...]:
        """+1 for a left joint, −1 for a right one, 0 for the centre, read from the names (:mod:`.sides`)."""
        return joint_sides(self.joint_names)

    @cached_property
    def mirror_joints(self) -> tuple[int, ...]:
        """Each joint's mirror image across the body's midplane (a centre joint is its own)."""
        return mirror_joints(self.joint_names)

    @property
    def num_major(self) -> int:
        return len(self.major_joints)

    def modelled_joints(self, rep: str) -> tuple[int, ...]:
        """The joints a network predicts in representation ``rep``: positions (``"xyz"``) or rotations."""
        return self.position_joints if rep == "xyz" else self.major_joints

    def modelled_parents(self, rep: str) -> tuple[int, ...]:
        """:attr:`position_parents` for ``"xyz"``, else :attr:`major_parents` (the SPL's tree)."""
        return self.position_parents if rep == "xyz" else self.major_parents

    @cached_property
    def position_parents(self) -> tuple[int, ...]:
        """For each position joint, the index (into ``position_joints``) of its nearest predicted ancestor,
        −1 if none.
        """
        return self._nearest_ancestors(self.position_joints)

    @property
    def levels(self) -> tuple[tuple[int, ...], ...]:
        """Joints grouped by tree depth, root level first."""
        return self._levels

    @cached_property
    def major_parents(self) -> tuple[int, ...]:
        """For each major joint, the index (into ``major_joints``) of its nearest major ancestor, −1 if none."""
        return self._nearest_ancestors(self.major_joints)

    def _nearest_ancestors(self, subset: tuple[int, ...]) -> tuple[int, ...]:
        position = {j: k for k, j in enumerate(subset)}
        result = []
        for j in subset:
            p = self.parents[j]
            while p >= 0 and p not in position:
                p = self.parents[p]
            result.append(position.get(p, -1))
        return tuple(result)

    def offsets_tensor(self, like: torch.Tensor) -> torch.Tensor:
        """(J, 3) offsets with the dtype and device of ``like``."""
        import torch

        return torch.as_tensor(np.asarray(self.offsets), dtype=like.dtype, device=like.device)

    def full_from_major(self, major: torch.Tensor) -> torch.Tensor:
        """(..., K, 3, 3) rotations of the major joints → (..., J, 3, 3), the others identity."""
        import torch

        if major.shape[-3] != self.num_major:
            raise ValueError(f"skeleton {self.name!r} has {self.num_major} major joints, got {major.shape[-3]}")
        full = torch.eye(3, dtype=major.dtype, device=major.device).expand(*major.shape[:-3], self.num_joints, 3, 3)
        full = full.clone()
        full[..., list(self.major_joints), :, :] = major
        return full

    def _compose(self, parent_global: torch.Tensor, local: torch.Tensor) -> torch.Tensor:
        return parent_global @ local if self.composition == "right" else local @ parent_global

    def local_to_global(self, local: torch.Tensor) -> torch.Tensor:
        """(..., J, 3, 3) local rotations → global rotations, one batched product per tree depth."""
        self._check_joints(local.shape[-3])
        levels = [local[..., list(self.levels[0]), :, :]]
        index = {j: (0, k) for k, j in enumerate(self.levels[0])}
        for d, joints in enumerate(self.levels[1:], start=1):
            parent_level = levels[d - 1]
            parent_pos = [index[self.parents[j]][1] for j in joints]
            parent_global = parent_level[..., parent_pos, :, :]
            levels.append(self._compose(parent_global, local[..., list(joints), :, :]))
            index.update({j: (d, k) for k, j in enumerate(joints)})
        return self._scatter(levels, axis=-3)

    def forward_kinematics(self, local: torch.Tensor) -> torch.Tensor:
        """(..., J, 3, 3) local rotations → (..., J, 3) joint positions, root at the origin."""
        self._check_joints(local.shape[-3])
        return self._chunked(local.reshape(-1, self.num_joints, 9), local.shape[:-3], self._rotmat_rows, True)

    def positions_mm(self, local: torch.Tensor) -> torch.Tensor:
        """(..., J, 3, 3) local rotations of every joint → (..., J, 3) positions in mm, root at the
        origin; the root's own rotation is not applied (root position and rotation removed:
        docs/protocols/mpjpe.md#positions)."""
        self._check_joints(local.shape[-3])
        rows = local.reshape(-1, self.num_joints, 9)
        return self._chunked(rows, local.shape[:-3], self._rotmat_rows, False) * self.mm_per_unit

    def expmap_positions_mm(self, expmap: torch.Tensor) -> torch.Tensor:
        """(..., J, 3) local exp-maps → (..., J, 3) positions in mm: the values of
        ``positions_mm(expmap_to_rotmat(expmap))``, the rotations made component-major from the start."""
        self._check_joints(expmap.shape[-2])
        rows = expmap.reshape(-1, self.num_joints, 3)
        return self._chunked(rows, expmap.shape[:-2], self._expmap_rows, False) * self.mm_per_unit

    def _rotmat_rows(self, frames: torch.Tensor) -> torch.Tensor:
        """(F, J, 9) local rotations → (J, 3, 3, F), joints in level order."""
        order = self._fk_plan.index("order", frames.device)
        return frames.index_select(1, order).permute(1, 2, 0).reshape(self.num_joints, 3, 3, -1)

    def _expmap_rows(self, frames: torch.Tensor) -> torch.Tensor:
        """(F, J, 3) local exp-maps → (J, 3, 3, F) rotations, joints in level order (Rodrigues on the
        joints' component vectors; the angles computed as ``expmap_to_rotmat`` computes them)."""
        import torch

        from posecast.rotations.conversions import rodrigues_components

        frames = frames.index_select(1, self._fk_plan.index("order", frames.device))  # (F, J, 3)
        theta = torch.norm(frames, dim=-1).T.contiguous()  # (J, F)
        ex, ey, ez = frames.permute(2, 1, 0).contiguous()  # (J, F) each
        return torch.stack(rodrigues_components(ex, ey, ez, theta), dim=1).view(self.num_joints, 3, 3, -1)

    def _chunked(self, rows: torch.Tensor, lead: tuple, to_rotations, turn_roots: bool) -> torch.Tensor:
        """Positions (..., J, 3) of ``rows`` (F, J, D), in pieces of frames whose temporaries stay in cache."""
        out = rows.new_empty(rows.shape[0], self.num_joints, 3)
        for begin in range(0, rows.shape[0], _FK_FRAMES):
            piece = rows[begin : begin + _FK_FRAMES]
            out[begin : begin + len(piece)] = self._level_positions(to_rotations(piece), turn_roots=turn_roots)
        return out.reshape(*lead, self.num_joints, 3)

    def _level_positions(self, r: torch.Tensor, *, turn_roots: bool) -> torch.Tensor:
        """Forward kinematics component-major: local rotations ``r`` (J, 3, 3, F) with the joints in level
        order (:class:`_FKPlan`) and the frames last, so a tree level is a slice of rows and its 3×3
        products one broadcast product and one sum over k (the order of a 3×3 matrix product: the
        values of :meth:`local_to_global` and :meth:`positions_from_global`, several times faster than
        batched 3×3 matmuls). Only the joints with children get a global rotation; ``turn_roots=False``
        takes the roots' rotations as the identity. → (F, J, 3) positions, joints in skeleton order.
        """
        import torch

        plan, frames = self._fk_plan, r.shape[-1]
        index = functools.partial(plan.index, device=r.device)
        glob = torch.empty_like(r)  # (J, 3, 3, F) global rotations; the leaves' rows stay unset
        roots = plan.num_roots
        if turn_roots:
            glob[:roots] = r[:roots]
        else:
            glob[:roots] = torch.eye(3, dtype=r.dtype, device=r.device)[..., None]
        for start, stop, parents in plan.turned:  # a level's joints with children: rows start:stop
            a, b = r[start:stop], glob.index_select(0, index(parents))  # (L, 3, 3, F) each
            if self.composition == "right":  # G_j = G_p @ R_j, else ("left") R_j @ G_p
                a, b = b, a
            _write(glob[start:stop], torch.sum, a[:, :, :, None] * b[:, None], dim=2)  # (L, 3, 3, 3, F) over k
        offsets = self.offsets_tensor(r).index_select(0, index("order"))[roots:, :, None, None]  # (J - R, 3, 1, 1)
        parent = glob.index_select(0, index("parents"))  # (J - R, 3, 3, F): each bone's parent rotation
        if self.composition == "right":  # bone = G_p @ offset
            bones = (parent * offsets.transpose(1, 2)).sum(2)  # (J - R, 3, F)
        else:  # bone = offsetᵀ @ G_p
            bones = (offsets * parent).sum(1)
        pos = r.new_zeros(len(plan.order), 3, frames)  # (J, 3, F) in level order; the roots at the origin
        for start, stop in plan.levels:
            parents = index(plan.parents[start - roots : stop - roots])
            _write(pos[start:stop], torch.add, pos.index_select(0, parents), bones[start - roots : stop - roots])
        return pos.index_select(0, index("inverse")).permute(2, 0, 1)

    @cached_property
    def _fk_plan(self) -> _FKPlan:
        return _FKPlan.of(self)

    def positions_from_global(self, glob: torch.Tensor) -> torch.Tensor:
        """(..., J, 3, 3) global rotations → (..., J, 3) positions, root at the origin.

        Every bone vector (parent's global rotation applied to the offset) is computed at once;
        only the cumulative sum down the tree goes level by level.
        """
        import torch

        self._check_joints(glob.shape[-3])
        offsets = self.offsets_tensor(glob)
        parents = [max(p, 0) for p in self.parents]
        parent_global = glob[..., parents, :, :]  # (..., J, 3, 3)
        if self.composition == "right":
            bones = (parent_global @ offsets.unsqueeze(-1)).squeeze(-1)
        else:
            bones = (offsets.unsqueeze(-2) @ parent_global).squeeze(-2)
        pos_levels = [torch.zeros_like(bones[..., list(self.levels[0]), :])]
        index = {j: k for k, j in enumerate(self.levels[0])}
        for d, joints in enumerate(self.levels[1:], start=1):
            parent_pos = pos_levels[d - 1][..., [index[self.parents[j]] for j in joints], :]
            pos_levels.append(parent_pos + bones[..., list(joints), :])
            index.update({j: k for k, j in enumerate(joints)})
        return self._scatter(pos_levels, axis=-2)

    def _scatter(self, levels: list[torch.Tensor], axis: int) -> torch.Tensor:
        """Concatenate per-depth blocks along the joint ``axis`` and put them back in joint order."""
        import torch

        order = torch.tensor([j for joints in self.levels for j in joints])
        inverse = torch.empty_like(order)
        inverse[order] = torch.arange(len(order))
        stacked = torch.cat(levels, dim=axis)
        return stacked.index_select(stacked.dim() + axis, inverse.to(stacked.device))

    def _check_joints(self, n: int) -> None:
        if n != self.num_joints:
            raise ValueError(f"skeleton {self.name!r} has {self.num_joints} joints, got {n}")


def _write(out: torch.Tensor, op, *args, **kwargs) -> None:
    """``out[...] = op(*args)``, straight into ``out`` where no gradient is recorded (autograd refuses ``out=``)."""
    import torch

    if torch.is_grad_enabled() and any(isinstance(a, torch.Tensor) and a.requires_grad for a in args):
        out.copy_(op(*args, **kwargs))
    else:
        op(*args, **kwargs, out=out)


_FK_FRAMES = 1024  # frames a piece of forward kinematics: its (J, 3, 3, F) float64 temporaries stay in cache


@dataclass(frozen=True)
class _FKPlan:
    """The rows of :meth:`Skeleton._level_positions`: the joints in level order, each tree level's joints
    with children first, so a level and its inner joints are slices.

    ``order``: the joint of each row; ``inverse``: the row of each joint; ``parents``: the parent's row of
    each row below the roots; ``turned``: (start, stop, parent rows) of each level's joints with children;
    ``levels``: (start, stop) of each level below the roots.
    """

    order: tuple[int, ...]
    inverse: tuple[int, ...]
    parents: tuple[int, ...]
    num_roots: int
    turned: tuple[tuple[int, int, tuple[int, ...]], ...]
    levels: tuple[tuple[int, int], ...]
    _tensors: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def of(cls, skeleton: Skeleton) -> _FKPlan:
        inner = {p for p in skeleton.parents if p >= 0}
        levels = [sorted(level, key=lambda j: j not in inner) for level in skeleton.levels]
        order = [j for level in levels for j in level]
        row = {j: k for k, j in enumerate(order)}
        turned, spans, start = [], [], len(levels[0])
        for level in levels[1:]:
            with_children = [j for j in level if j in inner]
            if with_children:
                turned.append(
                    (start, start + len(with_children), tuple(row[skeleton.parents[j]] for j in with_children))
                )
            spans.append((start, start + len(level)))
            start += len(level)
        return cls(
            order=tuple(order),
            inverse=tuple(row[j] for j in range(len(order))),
            parents=tuple(row[skeleton.parents[j]] for j in order[len(levels[0]) :]),
            num_roots=len(levels[0]),
            turned=tuple(turned),
            levels=tuple(spans),
        )

    def index(self, name: str | tuple[int, ...], device) -> torch.Tensor:
        """A field of index lists (by name), or a tuple of rows, as a long tensor on ``device``, made once."""
        import torch

        key = (name, str(device))
        if key not in self._tensors:
            values = getattr(self, name) if isinstance(name, str) else name
            self._tensors[key] = torch.tensor(values, dtype=torch.long, device=device)
        return self._tensors[key]


def skeletons_from_json(data: Mapping) -> dict[str, Skeleton]:
    """``{name: Skeleton}`` of every preset in the form of ``skeletons.json`` (its ``about`` says the
    fields); offsets are divided by the thigh bone (``units.thigh_joint``), the length unit."""
    presets = {}
    for name, spec in data.items():
        if not isinstance(spec, Mapping):
            continue  # "about"
        parents, units = list(spec["parents"]), spec["units"]
        if "joint_locations" in units:
            rest = np.asarray(spec[units["joint_locations"]], dtype=np.float64)
            offsets = rest - rest[[max(p, 0) for p in parents]]  # the root's is 0: the protocol puts it at the origin
        else:
            offsets = np.asarray(spec[units["offsets"]], dtype=np.float64)
        thigh = float(np.linalg.norm(offsets[units["thigh_joint"]]))
        presets[name] = Skeleton(
            name=name,
            joint_names=tuple(spec["joint_names"]),
            parents=tuple(parents),
            offsets=tuple(map(tuple, (offsets / thigh).tolist())),
            major_joints=tuple(spec["major_joints"]),
            composition=spec["composition"],
            # protocol: docs/protocols/mpjpe.md#predicted-joints — the joints a positions model predicts, and
            # end sites that coincide with a twin
            position_joints=tuple(spec.get("used_joints_3d", ())),
            coinciding=_pairs(spec.get("coinciding_joints", {})),
            mm_per_unit=thigh * float(units["mm_per_value"]),
            subset_of=spec["subset_of"]["skeleton"] if "subset_of" in spec else None,
            subset_joints=tuple(spec["subset_of"]["joints"]) if "subset_of" in spec else (),
        )
    return presets


def _pairs(mapping: dict) -> tuple[tuple[int, int], ...]:
    """``{"joint": twin}`` → sorted ``(joint, twin)`` pairs."""
    return tuple(sorted((int(j), int(twin)) for j, twin in mapping.items()))


@functools.cache
def _presets() -> dict[str, Skeleton]:
    return skeletons_from_json(json.loads(resources.files("posecast.skeleton").joinpath("skeletons.json").read_text()))


class _PresetNames(Sequence):
    """The preset names in ``skeletons.json``'s order, a tuple read on first use (importing posecast reads no file)."""

    def __getitem__(self, index):
        return tuple(_presets())[index]

    def __len__(self) -> int:
        return len(_presets())

    def __eq__(self, other) -> bool:
        return isinstance(other, Sequence) and tuple(self) == tuple(other)

    __hash__ = None

    def __repr__(self) -> str:
        return repr(tuple(self))


#: the preset skeletons (``smpl``, ``h36m``, ``cmu``, ...): every entry of ``skeletons.json``
SKELETON_NAMES: Sequence[str] = _PresetNames()


def get_skeleton(name: str) -> Skeleton:
    """A preset skeleton of :data:`SKELETON_NAMES` (read from the package on first use)."""
    if name not in _presets():
        raise unknown_name("skeleton", name, SKELETON_NAMES)
    return _presets()[name]


_DICT_FIELDS = ("name", "joint_names", "parents", "offsets", "major_joints", "composition")  # required


def skeleton_from_dict(spec: Mapping, *, where: str = "skeleton") -> Skeleton:
    """A :class:`Skeleton` from :meth:`Skeleton.to_dict`'s form; raises :class:`InputError` naming ``where``."""
    missing = [k for k in _DICT_FIELDS if k not in spec]
    if missing:
        raise InputError(f"{where}: skeleton definition lacks {', '.join(missing)}")
    try:
        return Skeleton(
            name=str(spec["name"]),
            joint_names=tuple(str(n) for n in spec["joint_names"]),
            parents=tuple(int(p) for p in spec["parents"]),
            offsets=tuple(tuple(float(v) for v in o) for o in spec["offsets"]),
            major_joints=tuple(int(j) for j in spec["major_joints"]),
            composition=str(spec["composition"]),
            position_joints=tuple(int(j) for j in spec.get("position_joints", ())),
            coinciding=tuple((int(a), int(b)) for a, b in spec.get("coinciding", ())),
            mm_per_unit=float(spec.get("mm_per_unit", 1.0)),
            subset_of=None if spec.get("subset_of") is None else str(spec["subset_of"]),
            subset_joints=tuple(int(j) for j in spec.get("subset_joints", ())),
        )
    except (TypeError, ValueError) as err:
        raise InputError(f"{where}: bad skeleton definition: {err}") from None


def resolve_skeleton(spec: Skeleton | str | Mapping) -> Skeleton:
    """A skeleton from what a store, a checkpoint or a caller holds: a :class:`Skeleton` as it is,
    a preset name (:func:`get_skeleton`) or a definition dict (:func:`skeleton_from_dict`)."""
    if isinstance(spec, Skeleton):
        return spec
    if isinstance(spec, str):
        return get_skeleton(spec)
    if isinstance(spec, Mapping):
        return skeleton_from_dict(spec)
    raise TypeError(f"expected a Skeleton, a preset name or a skeleton dict, got {type(spec).__name__}")


def __getattr__(name: str) -> Skeleton:
    # SMPL and H36M are built lazily so that importing posecast reads no file.
    if name in ("SMPL", "H36M"):
        return get_skeleton(name.lower())
    raise AttributeError(name)
