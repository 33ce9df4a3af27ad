"""Every layout ``score`` accepts, for every registered protocol, gives the same numbers.

pred == target scores 0 (PCK and its AUC 1), and the same noisy predictions in any two layouts
score the same to 1e-6. The data are built from each protocol's skeleton (``bvh-spl``, which scores
a store's own skeleton, gets the SMPL one under another name).
"""

from __future__ import annotations

import itertools

import pytest
import roma
import torch

from posecast.data.rows import expmap_joints_to_rows
from posecast.evaluation import family_of, score
from posecast.evaluation.protocols import get_protocol, list_protocols
from posecast.rotations import REPRESENTATION_SIZES, convert
from posecast.skeleton import get_skeleton, skeleton_from_dict

_N = 3
_NOT_SCORES = {"protocol", "n_samples", "fps", "unit", "horizons_ms", "report_frames"}
# the stochastic results' facts besides their scores (the per-window table names and counts windows)
_NOT_SCORES |= {"distance", "samples", "sampling_seed", "multimodal_threshold", "singletons", "per_frame_rule"}
_NOT_SCORES |= {"windows", "windows_sha256", "cmd"}
_COUNTS = {"num_windows", "cmd"}  # a rule's window count; CMD measures motion against constants, not the truth


def _skeleton(proto):
    if proto.uses_data_skeleton:
        return skeleton_from_dict({**get_skeleton("smpl").to_dict(), "name": "toy-bvh"})
    return get_skeleton(proto.skeleton)


def _scores(result: dict, path: str = "") -> dict[str, float]:
    """Every number of a ``score`` result that is a score, by its path."""
    out = {}
    for key, value in result.items():
        if (not path and key in _NOT_SCORES) or key in _COUNTS or value is None:  # None: a rule without windows
            continue
        where = f"{path}/{key}"
        if isinstance(value, dict):
            out.update(_scores(value, where))
        elif isinstance(value, list):
            out.update({f"{where}[{i}]": float(v) for i, v in enumerate(value)})
        else:
            out[where] = float(value)
    return out


def _assert_zero(result: dict, layout: str) -> None:
    scores = _scores(result)
    assert scores, layout
    for where, value in scores.items():
        perfect = 1.0 if ("/pck" in where or "/auc" in where) else 0.0
        assert abs(value - perfect) <= 1e-9, f"{layout}: {where} = {value}"


def _assert_same(result: dict, reference: dict, layout: str) -> None:
    scores, expected = _scores(result), _scores(reference)
    assert scores.keys() == expected.keys(), layout
    torch.testing.assert_close(
        torch.tensor(list(scores.values()), dtype=torch.float64),
        torch.tensor(list(expected.values()), dtype=torch.float64),
        atol=1e-6,
        rtol=0,
        msg=lambda m: f"{layout}: {m}",
    )


def _rotation_layouts(major: torch.Tensor, skel) -> dict[str, tuple[torch.Tensor, str]]:
    """(N, T, K, 3, 3) local rotations → ``{layout: (rows (N, T, F), rep)}``: K·D and J·D per representation,
    and the raw exp-map rows 3 + 3J."""
    full = skel.full_from_major(major)  # the joints that are not major at the identity
    layouts = {}
    for rep in REPRESENTATION_SIZES:
        for joints, rot in (("major", major), ("all", full)):
            layouts[f"{rep}-{joints}"] = (convert(rot.flatten(-2), "rotmat", rep).flatten(-2), rep)
    root = torch.randn(*full.shape[:2], 3, dtype=torch.float64)  # raw rows' root position, never read
    layouts["expmap-raw"] = (
        expmap_joints_to_rows(convert(full.flatten(-2), "rotmat", "expmap"), root_position=root),
        "expmap",
    )
    return layouts


def _position_layouts(full_mm: torch.Tensor, skel) -> dict[str, torch.Tensor]:
    """(N, T, J, 3) positions in mm → ``{layout: array}``: (N, T, P or J, 3) and flat (N, T, 3P or 3J)."""
    joints = full_mm[..., list(skel.position_joints), :]
    return {"P": joints, "J": full_mm, "3P": joints.flatten(-2), "3J": full_mm.flatten(-2)}


def _cases(proto, skel) -> dict[str, tuple[torch.Tensor, torch.Tensor, dict]]:
    """``{layout: (pred == target, noisy pred, score's other arguments)}`` for one protocol."""
    torch.manual_seed(0)
    frames = proto.seed_frames + proto.target_frames
    rotations = roma.random_rotmat((_N, frames, skel.num_major), dtype=torch.float64)
    seed, target = rotations[:, : proto.seed_frames], rotations[:, proto.seed_frames :]
    if family_of(proto).sampled:  # K futures a window of positions in metres: the scored joints, or all with the root
        world = 0.3 * torch.randn(_N, frames, skel.num_joints, 3, dtype=torch.float64) + 2.0  # off the origin
        noisy_world = world[:, None, proto.seed_frames :] + 0.02 * torch.randn(
            _N, 3, proto.target_frames, *world.shape[2:]
        )

        def layouts(x):  # (..., J, 3) world positions → {"P": root-relative scored joints, "J": as they are}
            return {"P": x[..., list(skel.position_joints), :] - x[..., :1, :], "J": x}

        seeds, truths = layouts(world[:, : proto.seed_frames]), layouts(world[:, proto.seed_frames :])
        exact, noisy = layouts(world[:, None, proto.seed_frames :]), layouts(noisy_world)
        return {
            f"pred {p}, target {t}": (exact[p], noisy[p], {"target": truths[t], "seed": seeds[t]})
            for p, t in itertools.product(truths, repeat=2)
        }
    if proto.metric == "mpjpe":
        truth_mm = skel.positions_mm(skel.full_from_major(target))  # (N, T, J, 3): twins coincide, as in real data
        truths = _position_layouts(truth_mm, skel)
        noisy = _position_layouts(truth_mm + 20.0 * torch.randn_like(truth_mm), skel)
        return {
            f"pred {p}, target {t}": (truths[p], noisy[p], {"target": truths[t]})
            for p, t in itertools.product(truths, repeat=2)
        }
    noise = roma.rotvec_to_rotmat(0.1 * torch.randn(*target.shape[:3], 3, dtype=torch.float64))
    truths, seeds, noisy = (_rotation_layouts(x, skel) for x in (target, seed, target @ noise))
    return {
        layout: (rows, noisy[layout][0], {"target": rows, "rep": rep, "seed": seeds[layout][0]})
        for layout, (rows, rep) in truths.items()
    }


@pytest.mark.parametrize("name", list_protocols())
def test_every_layout_scores_alike(name):
    proto = get_protocol(name)
    skel = _skeleton(proto)
    reference = None
    for layout, (exact, noisy, args) in _cases(proto, skel).items():
        args = {key: value.numpy() if torch.is_tensor(value) else value for key, value in args.items()}
        _assert_zero(score(exact.numpy(), protocol=name, skeleton=skel, **args), f"{name} {layout}, pred == target")
        result = score(noisy.numpy(), protocol=name, skeleton=skel, **args)
        reference = reference or result
        _assert_same(result, reference, f"{name} {layout}")
