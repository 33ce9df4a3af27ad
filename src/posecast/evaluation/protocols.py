"""The protocol registry: every evaluation protocol is one :class:`Protocol` entry, plain data.

A protocol holds everything that differs between protocols — dataset and skeleton, frame rate, the
window sampler of each split, seed and target lengths, the metric family (what is predicted and how it
is scored), the printed horizons, the table layout and the validation criterion. It names the parts
other registries hold (its dataset, sampler, family, layout, criterion); :mod:`posecast.evaluation.resolve`,
above those registries, looks them up (``family_of(protocol)``, ``sampler_of(protocol)``) and checks a new
entry (``register_protocol``). Windows (``samples``), scoring, validation during training, tables, plots,
renders and the CLI's choices all read it; a new protocol is one entry of
:mod:`posecast.evaluation.protocol_catalog` (or a ``register_protocol`` call) plus its tests. This module
imports nothing of the evaluation: the help texts read it without torch.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from posecast.data.frames import ms_at_frame
from posecast.registry import Registry

__all__ = [
    "Protocol",
    "StochasticSettings",
    "PublishedRow",
    "PROTOCOLS",
    "get_protocol",
    "list_protocols",
]

_MPJPE_JOINTS = ("all", "predicted")
_EULER = ("spl", "martinez", "li")


@dataclass(frozen=True)
class Protocol:
    """One evaluation protocol.

    dataset: the store it reads (``"amass"``, ``"bvh"``, ``"h36m"``, ``"cmu"``); skeleton: the preset
        it scores, or None for a store's own (``bvh-spl``).
    sampler, rounds: the windows (a sampler of :data:`posecast.evaluation.samplers.SAMPLERS`); ``rounds``:
        SRNN rounds of two draws, or CMU draws per file. seed_frames, target_frames: the window is the seed
        then the target.
    subjects: H3.6M subjects of each split (``{"test": (5,), ...}``); None: the store's own splits.
    metric: the name of its metric family (:data:`posecast.evaluation.families.FAMILIES`: ``"rotation"``,
        the metrics of docs/protocols/rotation.md; ``"mpjpe"``, MPJPE in mm, docs/protocols/mpjpe.md;
        ``"stochastic"``, K futures a window, docs/protocols/stochastic.md).
    euler: the Euler error's mask — ``"spl"`` (per batch of ``euler_batch`` windows), ``"martinez"``
        (full skeleton, per window over its target frames), ``"li"`` (full skeleton, per window over seed
        and target frames).
    horizons: frame counts of the "until t" table (rotation protocols of AMASS); report_frames:
        0-based target frames that per-frame tables print; report_ms: their labels (default: the
        frame's time at ``fps``).
    layout: one of the family's tables — rotation: ``"until"`` (Tables 5 and 7), ``"per_action"``
        (Table 6); mpjpe: ``"mpjpe"`` (actions × horizons).
    shift: the ``shift`` sampler's step between window starts.
    mpjpe_joints: what the headline MPJPE averages over, ``"all"`` joints of the skeleton
        (docs/protocols/mpjpe.md#mpjpe) or the ``"predicted"`` ones (joints 4..21 of ``smpl_p3d0``,
        docs/protocols/mpjpe.md#amass-3d-and-3dpw-3d).
    stochastic: the settings of a protocol of K futures a window (:class:`StochasticSettings`), else None.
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
    stochastic: StochasticSettings | None = None

    def __post_init__(self):
        for name, allowed in (("euler", _EULER), ("mpjpe_joints", _MPJPE_JOINTS)):
            check_choice(self, name, allowed)
        if self.report_labels_ms and len(self.report_labels_ms) != len(self.report_frames):
            raise ValueError(f"protocol {self.name}: one label per report frame")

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
        # protocol: docs/protocols/rotation.md#tables-sums-until-t-and-the-auc — 0-based target frame i is
        # (i + 1) frames after the seed.
        return self.report_labels_ms or tuple(ms_at_frame(f + 1, self.fps) for f in self.report_frames)

    def split_subjects(self, split: str) -> tuple[int, ...] | None:
        """The H3.6M subjects of ``split``, or None where the store's own split decides."""
        return None if self.subjects is None else tuple(self.subjects[split])


@dataclass(frozen=True)
class PublishedRow:
    """One published result to print beside posecast's (``posecast report``), as its paper prints it.

    model, source: who and where (``"DLow"``, ``"Yuan & Kitani, ECCV 2020"``); rule: the averaging rule its
    evaluation code uses (``"all"``, ``"skip-singletons"``), or a few words where it is neither or not stated;
    values: ``{metric key: value}`` (the metrics it printed).
    """

    model: str
    source: str
    rule: str
    values: Mapping[str, float]


@dataclass(frozen=True)
class StochasticSettings:
    """What a protocol of K futures a window fixes besides its windows (docs/protocols/stochastic.md).

    samples: K, futures a window (a result at another K says so in its label); threshold: the multimodal
    ground truth's distance (metres, strict ``<``); windows, windows_sha256: the test windows' count and the
    sha256 of their ``"{subject},{sequence},{start}\n"`` lines (empty: unknown, the count is the check);
    validation_samples: K at validation during training (best-of-K ADE); validation_windows: at most this many
    validation windows, spread evenly (0: all); cmd: the CMD constants (a key of
    ``posecast.evaluation.family_stochastic.CMD_CONSTANTS``; empty: no CMD); fid: FID is defined (its
    classifier reads this dataset's futures); published: the papers' rows at K = ``samples``.
    """

    samples: int
    threshold: float
    windows: int
    windows_sha256: str = ""
    validation_samples: int = 10
    validation_windows: int = 0
    cmd: str = ""
    fid: bool = False
    published: tuple[PublishedRow, ...] = ()


def check_choice(protocol: Protocol, name: str, allowed) -> str:
    """The protocol's field ``name``, which must be one of ``allowed`` (a ValueError naming the protocol: a bug)."""
    value = getattr(protocol, name)
    if value not in allowed:
        raise ValueError(f"protocol {protocol.name}: {name}={value!r}; expected one of {tuple(allowed)}")
    return value


#: the registered protocols; the first read imports the built-in ones (:mod:`posecast.evaluation.protocol_catalog`)
PROTOCOLS: Registry[Protocol] = Registry("protocol", builtins=("posecast.evaluation.protocol_catalog",))


def list_protocols() -> list[str]:
    """The registered protocol names, in registration order."""
    return list(PROTOCOLS)


def get_protocol(name: str | Protocol) -> Protocol:
    """The registered protocol ``name`` (a :class:`Protocol` passes through); an unknown name is an ``InputError``."""
    if isinstance(name, Protocol):
        return name
    return PROTOCOLS[name]
