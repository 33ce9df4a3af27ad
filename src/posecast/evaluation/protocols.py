"""The evaluation protocols of SPEC §5: what they window, what they report."""

from __future__ import annotations

from dataclasses import dataclass

from posecast.errors import InputError

__all__ = ["Protocol", "PROTOCOLS", "get_protocol"]

@dataclass(frozen=True)
class Protocol:
    """One evaluation protocol.

    ``skeleton``: the preset it scores, or None for the data's own skeleton (``bvh-spl``: a store
    that records its skeleton, :meth:`~posecast.data.store.MotionStore.skeleton_object`).
    ``horizons``: frame counts of the "until t" table; ``report_frames``: 0-based target frames
    that per-frame tables print (H3.6M).
    """

    name: str
    skeleton: str | None
    fps: float
    seed_frames: int
    target_frames: int
    horizons: tuple[int, ...]
    euler_batch: int | None
    report_frames: tuple[int, ...] = ()
    srnn_rounds: int = 0
    short_term_frames: int | None = None

    @property
    def uses_data_skeleton(self) -> bool:
        """True where the windows are scored on the store's own skeleton, not a preset."""
        return self.skeleton is None

    def accepts_skeleton(self, name: str) -> bool:
        """Whether data or a model on skeleton ``name`` can be scored with this protocol."""
        return self.skeleton is None or self.skeleton == name

    @property
    def is_h36m(self) -> bool:
        return self.srnn_rounds > 0


PROTOCOLS = {
    # protocol: SPEC §5 — 120 seed frames at 60 fps; 24 target frames short term, 60 long term.
    # Short-term table values (t ≤ 24) use the Euler mask of a 24-frame prediction.
    "amass-spl": Protocol(
        name="amass-spl", skeleton="smpl", fps=60.0, seed_frames=120, target_frames=60,
        horizons=(3, 6, 12, 18, 24, 36, 48, 60), euler_batch=256, short_term_frames=24,
    ),
    # amass-spl's windows and metrics on the store's own skeleton (`posecast prepare bvh`), at 60 fps.
    # Numbers are not comparable with the paper's AMASS tables: another skeleton, another data set.
    "bvh-spl": Protocol(
        name="bvh-spl", skeleton=None, fps=60.0, seed_frames=120, target_frames=60,
        horizons=(3, 6, 12, 18, 24, 36, 48, 60), euler_batch=256, short_term_frames=24,
    ),
    # protocol: SPEC §5 — Martinez's 8 windows per action, 50 seed + 25 target frames at 25 fps.
    "h36m-srnn": Protocol(
        name="h36m-srnn", skeleton="h36m", fps=25.0, seed_frames=50, target_frames=25,
        horizons=(2, 4, 8, 10, 14, 25), report_frames=(1, 3, 7, 9, 13, 24), euler_batch=None, srnn_rounds=4,
    ),
    # protocol: SPEC §5 — the same draws continued for 128 rounds: 256 windows per action.
    "h36m-256": Protocol(
        name="h36m-256", skeleton="h36m", fps=25.0, seed_frames=50, target_frames=25,
        horizons=(2, 4, 8, 10, 14, 25), report_frames=(1, 3, 7, 9, 13, 24), euler_batch=None, srnn_rounds=128,
    ),
}  # fmt: skip


def get_protocol(name: str) -> Protocol:
    try:
        return PROTOCOLS[name]
    except KeyError:
        raise InputError(f"unknown protocol {name!r}; expected one of {', '.join(PROTOCOLS)}") from None
