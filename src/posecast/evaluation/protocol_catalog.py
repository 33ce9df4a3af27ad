"""The built-in protocols: importing this module registers them (:data:`~posecast.evaluation.protocols.PROTOCOLS`
does on its first read). A new built-in protocol is one entry of :data:`BUILT_IN` plus its tests.

Each entry is plain data: the settings its dataset's protocols share (the dicts below), then what sets it apart.
"""

from __future__ import annotations

from posecast.evaluation.protocols import PROTOCOLS, Protocol, PublishedRow, StochasticSettings

__all__ = ["BUILT_IN"]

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
_H36M_FRAMES = (1, 3, 7, 9, 13, 24)  # protocol: docs/protocols/rotation.md#h36m-srnn — 80, 160, 320, 400, 560, 1000 ms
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
    # protocol: docs/protocols/mpjpe.md#splits — train on 1, 6, 7, 8, 9; validate on 11 (HisRepItself); test on 5.
    subjects={"train": (1, 6, 7, 8, 9), "validation": (11,), "test": (5,)},
)
# protocol: docs/protocols/rotation.md#cmu-euler-8 — 60 Hz frames, but the published labels are H3.6M's
# 25 fps ones; kept as printed.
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
# protocol: docs/protocols/mpjpe.md#amass-3d-and-3dpw-3d — HisRepItself's and siMLPe's AMASS / 3DPW windows:
# 50 + 25 frames starting every 5th frame of every test sequence, at "30 fps" (int(rate // 25) strides); MPJPE over
# joints 4..21 of smpl_p3d0; the printed labels are H3.6M's 25 fps ones (frame 2 is 67 ms at 30 fps, printed 80),
# as the papers print them.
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

# protocol: docs/protocols/stochastic.md — DLow's benchmark: windows every t_his frames of the test split, the
# root subtracted and dropped, K = 50 futures scored in metres by best-of-K and multimodal accuracy and APD.
_STOCHASTIC = dict(sampler="dlow", metric="stochastic", layout="stochastic", validation="best_of_k_ade")


def _published(model: str, source: str, rule: str, apd, ade, fde, mmade, mmfde, **more) -> PublishedRow:
    values = dict(apd=apd, ade=ade, fde=fde, mmade=mmade, mmfde=mmfde, **more)
    return PublishedRow(model, source, rule, {key: float(v) for key, v in values.items() if v is not None})


# protocol: docs/protocols/stochastic.md#reference-numbers — the published rows at K = 50 (as the papers print
# them) and the averaging rule each paper's evaluation code uses.
_DLOW, _STARS, _HUMANMAC = "Yuan & Kitani, ECCV 2020", "Xu, Wang & Gui, ECCV 2022", "Chen et al., ICCV 2023"
_NOT_STATED = "not stated"
_HUMANEVA_PUBLISHED = (
    _published("DLow", _DLOW, "all", 4.855, 0.251, 0.268, 0.362, 0.339),
    _published("DivSamp", "Dang et al., ACM MM 2022", "all", 6.109, 0.220, 0.234, 0.342, 0.316),
    _published("STARS", _STARS, "skip-singletons", 6.031, 0.217, 0.241, 0.328, 0.321),
    _published("HumanMAC", _HUMANMAC, "all", 6.554, 0.209, 0.223, 0.342, 0.320),
    _published("SLD", "ECCV 2024", _NOT_STATED, 4.066, 0.193, 0.209, 0.305, 0.293),
)
_H36M_PUBLISHED = (
    _published("Zero-velocity", "BeLFusion's table, ICCV 2023", "all", 0.0, 0.597, 0.884, 0.683, 0.909, cmd=22.812),
    _published("DLow", _DLOW, "all", 11.741, 0.425, 0.518, 0.495, 0.531),
    _published("GSPS", "Mao, Liu & Salzmann, ICCV 2021", "skip-singletons", 14.757, 0.389, 0.496, 0.476, 0.525),
    _published("STARS", _STARS, "skip-singletons", 15.884, 0.358, 0.445, 0.442, 0.471),
    _published(
        "BeLFusion",
        "Barquero, Escalera & Palmero, ICCV 2023",
        "all",
        7.602,
        0.372,
        0.474,
        0.473,
        0.507,
        cmd=5.988,
        fid=0.209,
    ),
    _published("HumanMAC", _HUMANMAC, "all", 6.301, 0.369, 0.480, 0.509, 0.545),
    _published(
        "CoMusion",
        "Sun & Chowdhary, ECCV 2024",
        "singletons left out of MMADE/MMFDE only",
        7.632,
        0.350,
        0.458,
        0.494,
        0.506,
        cmd=3.202,
        fid=0.102,
    ),
    _published("SLD", "ECCV 2024", _NOT_STATED, 8.741, 0.348, 0.436, 0.435, 0.463),
)

#: the built-in protocols, in the order `posecast list` shows them: each a name, a description and
#: what sets it apart from the shared settings of its dataset above.
BUILT_IN = (
    # protocol: docs/protocols/rotation.md#amass-spl — 120 seed frames at 60 fps; 24 target frames short term,
    # 60 long term; the Euler mask per batch of 256 windows; short-term values (t ≤ 24) use the mask of a 24-frame
    # prediction.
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
    # protocol: docs/protocols/rotation.md#h36m-srnn — Martinez's 8 windows per action of subject 5; validation
    # uses the same.
    Protocol(name="h36m-srnn", description="Martinez's 8 SRNN windows per action (Table 6)", rounds=4, **_H36M_SRNN),
    # protocol: docs/protocols/rotation.md#h36m-256 — the same draws continued for 128 rounds: 256 windows per action.
    Protocol(name="h36m-256", description="the SRNN draws continued: 256 windows per action", rounds=128, **_H36M_SRNN),
    # protocol: docs/protocols/mpjpe.md#h36m-3d-256-and-h36m-3d-8 — the windows of h36m-256 with 50 input
    # frames (HisRepItself, siMLPe).
    Protocol(
        name="h36m-3d-256",
        description="MPJPE (mm), 256 windows per action, 50 input frames",
        rounds=128,
        seed_frames=50,
        **_H36M_3D,
    ),
    # protocol: docs/protocols/mpjpe.md#h36m-3d-256-and-h36m-3d-8 — the target frames of h36m-srnn with
    # 10 input frames (LTD).
    Protocol(
        name="h36m-3d-8",
        description="MPJPE (mm), the 8 SRNN windows per action, 10 input frames",
        rounds=4,
        seed_frames=10,
        **_H36M_3D,
    ),
    # protocol: docs/protocols/rotation.md#cmu-euler-8 — Li et al.'s Euler error, 8 windows per test file,
    # 50 seed frames.
    Protocol(
        name="cmu-euler-8",
        description="CMU-Mocap Euler error (Li et al.), 8 windows per action",
        seed_frames=50,
        euler="li",
        **_PER_ACTION_EULER,
        **_CMU,
    ),
    # protocol: docs/protocols/mpjpe.md#cmu-3d-8 — LTD's MPJPE on the same windows, 10 input frames.
    Protocol(
        name="cmu-3d-8",
        description="CMU-Mocap MPJPE (LTD units), 8 windows per action, 10 input frames",
        seed_frames=10,
        **_PER_ACTION_MPJPE,
        **_CMU,
    ),
    # protocol: docs/protocols/mpjpe.md#amass-3d-and-3dpw-3d — test on the store's test split
    # (BMLrub by default: `posecast prepare amass-3d`).
    Protocol(
        name="amass-3d",
        description="AMASS MPJPE (mm, 18 joints), windows every 5 frames (HisRepItself, siMLPe)",
        dataset="amass-3d",
        **_3D_30FPS,
    ),
    # protocol: docs/protocols/mpjpe.md#amass-3d-and-3dpw-3d — 3DPW's test sequences, every person
    # (`posecast prepare 3dpw`), scored with a model of amass-3d.
    Protocol(
        name="3dpw-3d",
        description="3DPW MPJPE (mm, 18 joints), windows every 5 frames, models trained on AMASS",
        dataset="3dpw",
        **_3D_30FPS,
    ),
    # protocol: docs/protocols/stochastic.md#settings — HumanEva-I at 60 Hz, 15 → 60 frames, 188 test windows.
    Protocol(
        name="humaneva-dlow",
        description="HumanEva-I, K = 50 futures of 60 frames from 15 (DLow, GSPS, STARS, HumanMAC): APD, ADE, "
        "FDE, MMADE, MMFDE in metres",
        dataset="humaneva",
        skeleton="humaneva15",
        fps=60.0,
        seed_frames=15,
        target_frames=60,
        stochastic=StochasticSettings(
            samples=50,
            threshold=0.5,
            windows=188,
            windows_sha256="431785f422150cb685b63062121bc0b8696026c78811ba549bfbea8ddb346fc1",
            cmd="posecast-humaneva",
            published=_HUMANEVA_PUBLISHED,
        ),
        **_STOCHASTIC,
    ),
    # protocol: docs/protocols/stochastic.md#settings — Human3.6M at 50 Hz, 25 → 100 frames, 5,168 test windows
    # (no hash of them is known: the count is the check); CMD with BeLFusion's constants, FID with its classifier.
    Protocol(
        name="h36m-dlow",
        description="Human3.6M positions, K = 50 futures of 100 frames from 25 (DLow, GSPS, STARS, BeLFusion, "
        "HumanMAC): APD, ADE, FDE, MMADE, MMFDE in metres, CMD, FID",
        dataset="h36m-positions",
        skeleton="h36m17",
        fps=50.0,
        seed_frames=25,
        target_frames=100,
        stochastic=StochasticSettings(
            samples=50,
            threshold=0.5,
            windows=5168,
            validation_windows=1000,
            cmd="belfusion-h36m",
            fid=True,
            published=_H36M_PUBLISHED,
        ),
        **_STOCHASTIC,
    ),
)
# added as plain data (their names are checked by tests/evaluation/test_protocols.py, which runs every entry through
# ``resolve.check_protocol``): resolving a family here would load the scoring code into every help text
for _protocol in BUILT_IN:
    PROTOCOLS.add(_protocol.name, _protocol)
