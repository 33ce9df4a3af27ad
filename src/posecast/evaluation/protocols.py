"""The evaluation protocols of SPEC §5: what they window, what they report."""

from __future__ import annotations

from dataclasses import dataclass

from posecast.errors import InputError

__all__ = ["Protocol", "PROTOCOLS", "get_protocol"]

@dataclass(frozen=True)
class Protocol:
    """One evaluation protocol.

    ``horizons``: frame counts of the "until t" table; ``report_frames``: 0-based target frames
    that per-frame tables print (H3.6M).
    """

    name: str
    skeleton: str
    fps: float
    seed_frames: int
    target_frames: int
    horizons: tuple[int, ...]
    euler_batch: int | None
    report_frames: tuple[int, ...] = ()
    srnn_rounds: int = 0
    short_term_frames: int | None = None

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
