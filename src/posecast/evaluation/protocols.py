"""The protocol registry: every evaluation protocol is one :class:`Protocol` entry here.

A protocol holds everything that differs between protocols — dataset and skeleton, frame rate, the
window sampler of each split, seed and target lengths, the metric family (what is predicted and how it
is scored, :mod:`posecast.evaluation.families`), the printed horizons, the table layout and the
validation criterion. Windows (``samples``), scoring, validation during training, tables, plots,
renders and the CLI's choices all read it; a new protocol is one entry of :data:`_BUILT_IN` below (or a
:func:`register_protocol` call) plus its tests.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from posecast.errors import unknown_name
from posecast.registry import Registry

if TYPE_CHECKING:
    from posecast.evaluation.families import MetricFamily, Table

__all__ = [
    "Protocol",
    "PROTOCOLS",
    "get_protocol",
    "default_protocol",
    "list_protocols",
    "register_protocol",
    "SAMPLERS",
]

#: window samplers (``posecast.evaluation.samples``): SPL's AMASS windows, Martinez's SRNN draws
#: per H3.6M action, Li et al.'s / LTD's draws per CMU test file, every window starting each ``shift``
#: frames of every sequence (HisRepItself's and siMLPe's AMASS and 3DPW windows).
SAMPLERS = ("amass", "srnn", "cmu", "shift")
_MPJPE_JOINTS = ("all", "predicted")
_EULER = ("spl", "martinez", "li")


@dataclass(frozen=True)
class Protocol:
    """One evaluation protocol.

    dataset: the store it reads (``"amass"``, ``"bvh"``, ``"h36m"``, ``"cmu"``); skeleton: the preset
        it scores, or None for a store's own (``bvh-spl``).
    sampler, rounds: the windows (:data:`SAMPLERS`); ``rounds``: SRNN rounds of two draws, or CMU
        draws per file. seed_frames, target_frames: the window is the seed then the target.
    subjects: H3.6M subjects of each split (``{"test": (5,), ...}``); None: the store's own splits.
    metric: the name of its metric family (:data:`posecast.evaluation.families.FAMILIES`: ``"rotation"``,
        the metrics of SPEC §4; ``"mpjpe"``, MPJPE in mm of SPEC §7, §9).
    euler: the Euler error's mask — ``"spl"`` (per batch of ``euler_batch`` windows), ``"martinez"``
        (full skeleton, per window over its target frames), ``"li"`` (full skeleton, per window over seed
        and target frames).
    horizons: frame counts of the "until t" table (rotation protocols of AMASS); report_frames:
        0-based target frames that per-frame tables print; report_ms: their labels (default: the
        frame's time at ``fps``).
    layout: one of the family's tables — rotation: ``"until"`` (Tables 5 and 7), ``"per_action"``
        (Table 6); mpjpe: ``"mpjpe"`` (actions × horizons).
    shift: the ``shift`` sampler's step between window starts.
    mpjpe_joints: what the headline MPJPE averages over, ``"all"`` joints of the skeleton (SPEC §7, §9) or
        the ``"predicted"`` ones (SPEC §10: joints 4..21 of ``smpl_p3d0``).
    validation: one of the family's criteria, what early stopping watches on the validation split, lower
        is better — ``"joint_angle_sum"`` over the first ``validation_frames`` frames, ``"euler_mean"``
        or ``"mpjpe_mean"`` over all target frames; validation_rounds: SRNN rounds at validation (0: as test).
    """

    name: str
    description: str
    dataset: str
    skeleton: str | None
    fps: float
    sampler: str
    seed_frames: int
    target_frames: int
    metric: str
    layout: str
    validation: str
    rounds: int = 0
    subjects: Mapping[str, tuple[int, ...]] | None = None
    euler: str = "spl"
    euler_batch: int | None = None
    horizons: tuple[int, ...] = ()
    report_frames: tuple[int, ...] = ()
    report_labels_ms: tuple[int, ...] = ()
    short_term_frames: int | None = None
    validation_frames: int = 0
    validation_rounds: int = 0
    shift: int = 0
    mpjpe_joints: str = "all"

    def __post_init__(self):
        for name, allowed in (("sampler", SAMPLERS), ("euler", _EULER), ("mpjpe_joints", _MPJPE_JOINTS)):
            _check_choice(self, name, allowed)
        if self.report_labels_ms and len(self.report_labels_ms) != len(self.report_frames):
            raise ValueError(f"protocol {self.name}: one label per report frame")
        if (self.sampler == "shift") != (self.shift > 0):
            raise ValueError(f"protocol {self.name}: a positive shift goes with the shift sampler only")

    @property
    def family(self) -> MetricFamily:
        """The metric family of :attr:`metric`: what the protocol predicts, how it scores, prints and validates."""
        # imported here: the families are built on the scoring and table code, which reads this registry
        from posecast.evaluation.families import FAMILIES

        return FAMILIES[_check_choice(self, "metric", FAMILIES)]

    @property
    def table(self) -> Table:
        """The family's table of :attr:`layout`."""
        return self.family.tables[_check_choice(self, "layout", self.family.tables)]

    @property
    def criterion(self) -> Callable[[Mapping], float]:
        """The family's validation criterion :attr:`validation`: per-frame metrics → score, lower is better."""
        return self.family.criteria[_check_choice(self, "validation", self.family.criteria)]

    @property
    def actions(self) -> tuple[str, ...]:
        """The benchmark's actions (its dataset entry's, H3.6M 15, CMU 8): what a per-action average should cover."""
        from posecast.data.datasets import get_dataset  # imported here: the registry stays light to import

        return get_dataset(self.dataset).actions

    @property
    def uses_data_skeleton(self) -> bool:
        """True where the windows are scored on the store's own skeleton, not a preset."""
        return self.skeleton is None

    def accepts_skeleton(self, name: str) -> bool:
        """Whether data or a model on skeleton ``name`` can be scored with this protocol."""
        return self.skeleton is None or self.skeleton == name

    @property
    def report_ms(self) -> tuple[int, ...]:
        """The labels (ms) of :attr:`report_frames`."""
        # protocol: SPEC §5 — 0-based target frame i is (i + 1) frames after the seed.
        return self.report_labels_ms or tuple(round((f + 1) * 1000 / self.fps) for f in self.report_frames)

    def split_subjects(self, split: str) -> tuple[int, ...] | None:
        """The H3.6M subjects of ``split``, or None where the store's own split decides."""
        return None if self.subjects is None else tuple(self.subjects[split])


def _check_choice(protocol: Protocol, name: str, allowed) -> str:
    value = getattr(protocol, name)
    if value not in allowed:
        raise ValueError(f"protocol {protocol.name}: {name}={value!r}; expected one of {tuple(allowed)}")
    return value


PROTOCOLS: Registry[Protocol] = Registry("protocol")


def register_protocol(protocol: Protocol) -> Protocol:
    """Add ``protocol`` to the registry; a second protocol of the same name, or a metric family, layout
    or validation criterion that is not registered, is an error."""
    protocol.table, protocol.criterion  # noqa: B018 — resolved now, not at the first evaluation
    return PROTOCOLS.add(protocol.name, protocol)


def list_protocols() -> list[str]:
    """The registered protocol names, in registration order."""
    return list(PROTOCOLS)


def default_protocol(skeleton: str) -> Protocol:
    """The first registered protocol of a preset skeleton that scores rotations (``bvh-spl`` for a store's own)."""
    return next(
        (p for p in PROTOCOLS.values() if p.skeleton == skeleton and p.family.representation == "rotmat"),
        PROTOCOLS["bvh-spl"],
    )


def get_protocol(name: str | Protocol) -> Protocol:
    """The registered protocol ``name`` (a :class:`Protocol` passes through)."""
    if isinstance(name, Protocol):
        return name
    try:
        return PROTOCOLS[name]
    except TypeError:  # not a name at all (a list, a dict)
        raise unknown_name("protocol", name, PROTOCOLS) from None


_AMASS = dict(
    fps=60.0,
    sampler="amass",
    seed_frames=120,
    target_frames=60,
    metric="rotation",
    layout="until",
    euler="spl",
    euler_batch=256,
    horizons=(3, 6, 12, 18, 24, 36, 48, 60),
    short_term_frames=24,
    validation="joint_angle_sum",
    validation_frames=24,
)
# the scoring that H3.6M's and CMU's protocols share: Euler error per action (Table 6), or MPJPE per action
_PER_ACTION_EULER = dict(
    metric="rotation", layout="per_action", validation="euler_mean", horizons=(2, 4, 8, 10, 14, 25)
)
_PER_ACTION_MPJPE = dict(metric="mpjpe", layout="mpjpe", validation="mpjpe_mean")
_H36M_FRAMES = (1, 3, 7, 9, 13, 24)  # protocol: SPEC §5 — 80, 160, 320, 400, 560, 1000 ms
_H36M = dict(dataset="h36m", skeleton="h36m", fps=25.0, sampler="srnn", target_frames=25)
_H36M_SRNN = dict(
    _H36M,
    **_PER_ACTION_EULER,
    seed_frames=50,
    euler="martinez",
    report_frames=_H36M_FRAMES,
    subjects={"train": (1, 6, 7, 8, 9, 11), "validation": (5,), "test": (5,)},
)
_H36M_3D = dict(
    _H36M,
    **_PER_ACTION_MPJPE,
    validation_rounds=4,
    report_frames=(1, 3, 7, 9, 13, 17, 21, 24),  # 80, 160, 320, 400, 560, 720, 880, 1000 ms
    # protocol: SPEC §7 — train on 1, 6, 7, 8, 9; validate on 11 (HisRepItself); test on 5.
    subjects={"train": (1, 6, 7, 8, 9), "validation": (11,), "test": (5,)},
)
# protocol: SPEC §9 — 60 Hz frames, but the published labels are H3.6M's 25 fps ones; kept as printed.
_CMU = dict(
    dataset="cmu",
    skeleton="cmu",
    fps=60.0,
    sampler="cmu",
    rounds=8,
    target_frames=25,
    report_frames=_H36M_FRAMES,
    report_labels_ms=(80, 160, 320, 400, 560, 1000),
)
# protocol: SPEC §10 — HisRepItself's and siMLPe's AMASS / 3DPW windows: 50 + 25 frames starting every 5th
# frame of every test sequence, at "30 fps" (int(rate // 25) strides); MPJPE over joints 4..21 of smpl_p3d0;
# the printed labels are H3.6M's 25 fps ones (frame 2 is 67 ms at 30 fps, printed 80), as the papers print them.
_3D_30FPS = dict(
    skeleton="smpl_p3d0",
    fps=30.0,
    sampler="shift",
    shift=5,
    seed_frames=50,
    target_frames=25,
    mpjpe_joints="predicted",
    report_frames=(1, 3, 7, 9, 13, 17, 21, 24),
    report_labels_ms=(80, 160, 320, 400, 560, 720, 880, 1000),
    **_PER_ACTION_MPJPE,
)

#: the registered protocols, in the order `posecast list` shows them: each a name, a description and
#: what sets it apart from the shared settings of its dataset above.
_BUILT_IN = (
    # protocol: SPEC §5 — 120 seed frames at 60 fps; 24 target frames short term, 60 long term; the Euler
    # mask per batch of 256 windows; short-term values (t ≤ 24) use the mask of a 24-frame prediction.
    Protocol(
        name="amass-spl", description="SPL's AMASS protocol (Tables 5, 7)", dataset="amass", skeleton="smpl", **_AMASS
    ),
    # amass-spl's windows and metrics on the store's own skeleton (`posecast prepare bvh`): comparable
    # between models on one BVH store, not with published AMASS tables.
    Protocol(
        name="bvh-spl",
        description="amass-spl's windows and metrics on a BVH store's own skeleton",
        dataset="bvh",
        skeleton=None,
        **_AMASS,
    ),
    # protocol: SPEC §5 — Martinez's 8 windows per action of subject 5 (validation: the same, SPEC §1).
    Protocol(name="h36m-srnn", description="Martinez's 8 SRNN windows per action (Table 6)", rounds=4, **_H36M_SRNN),
    # protocol: SPEC §5 — the same draws continued for 128 rounds: 256 windows per action.
    Protocol(name="h36m-256", description="the SRNN draws continued: 256 windows per action", rounds=128, **_H36M_SRNN),
    # protocol: SPEC §7 — the windows of h36m-256 with 50 input frames (HisRepItself, siMLPe).
    Protocol(
        name="h36m-3d-256",
        description="MPJPE (mm), 256 windows per action, 50 input frames",
        rounds=128,
        seed_frames=50,
        **_H36M_3D,
    ),
    # protocol: SPEC §7 — the target frames of h36m-srnn with 10 input frames (LTD).
    Protocol(
        name="h36m-3d-8",
        description="MPJPE (mm), the 8 SRNN windows per action, 10 input frames",
        rounds=4,
        seed_frames=10,
        **_H36M_3D,
    ),
    # protocol: SPEC §9 — Li et al.'s Euler error, 8 windows per test file, 50 seed frames.
    Protocol(
        name="cmu-euler-8",
        description="CMU-Mocap Euler error (Li et al.), 8 windows per action",
        seed_frames=50,
        euler="li",
        **_PER_ACTION_EULER,
        **_CMU,
    ),
    # protocol: SPEC §9 — LTD's MPJPE on the same windows, 10 input frames.
    Protocol(
        name="cmu-3d-8",
        description="CMU-Mocap MPJPE (LTD units), 8 windows per action, 10 input frames",
        seed_frames=10,
        **_PER_ACTION_MPJPE,
        **_CMU,
    ),
    # protocol: SPEC §10 — test on the store's test split (BMLrub by default: `posecast prepare amass-3d`).
    Protocol(
        name="amass-3d",
        description="AMASS MPJPE (mm, 18 joints), windows every 5 frames (HisRepItself, siMLPe)",
        dataset="amass-3d",
        **_3D_30FPS,
    ),
    # protocol: SPEC §10 — 3DPW's test sequences, every person (`posecast prepare 3dpw`); a model of amass-3d.
    Protocol(
        name="3dpw-3d",
        description="3DPW MPJPE (mm, 18 joints), windows every 5 frames, models trained on AMASS",
        dataset="3dpw",
        **_3D_30FPS,
    ),
)
# added without resolving their metric families, which import this module (tests/evaluation/test_families.py
# resolves every entry's)
for _protocol in _BUILT_IN:
    PROTOCOLS.add(_protocol.name, _protocol)
