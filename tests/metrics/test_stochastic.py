"""The stochastic benchmark's kernel: multimodal sets, per-window metrics against written-out loops, streaming,
both averaging rules, and the zero-velocity golden numbers of HumanEva-I, recomputed with DLow's code
(docs/protocols/stochastic.md#reference-numbers)."""

import itertools
import math

import numpy as np
import pytest
import torch
from torch.testing import assert_close

from posecast.errors import InputError
from posecast.metrics.multimodal import MultimodalSets, average, multimodal_sets
from posecast.metrics.stochastic import METRICS, StochasticScorer, score_chunks, window_metrics


def norm(v) -> float:
    return math.sqrt(sum(x * x for x in v))


def naive(pred: np.ndarray, futures: np.ndarray, members: list[list[int]]) -> dict[str, list[float]]:
    """Every metric of every window by plain loops over windows, samples, frames and joints (the definitions)."""
    n, k, t, d = pred.shape
    J = d // 3
    out = {name: [] for name in ("apd", "ade", "fde", "mmade", "mmfde", "ade_joint", "fde_joint")}
    out.update(mmade_joint=[], mmfde_joint=[])

    def ade_fde(i, y):  # min over samples of the mean over frames, and of the last frame
        frame = [[norm(pred[i, s, f] - y[f]) for f in range(t)] for s in range(k)]
        joint = [
            [
                sum(norm(pred[i, s, f, 3 * j : 3 * j + 3] - y[f, 3 * j : 3 * j + 3]) for j in range(J)) / J
                for f in range(t)
            ]
            for s in range(k)
        ]
        return (
            min(sum(row) / t for row in frame),
            min(row[-1] for row in frame),
            min(sum(row) / t for row in joint),
            min(row[-1] for row in joint),
        )

    for i in range(n):
        pairs = list(itertools.combinations(range(k), 2))
        out["apd"].append(sum(norm((pred[i, a] - pred[i, b]).ravel()) for a, b in pairs) / len(pairs) if pairs else 0.0)
        ade, fde, ade_j, fde_j = ade_fde(i, futures[i])
        out["ade"].append(ade)
        out["fde"].append(fde)
        out["ade_joint"].append(ade_j)
        out["fde_joint"].append(fde_j)
        per_member = [ade_fde(i, futures[j]) for j in members[i]]
        for col, name in enumerate(("mmade", "mmfde", "mmade_joint", "mmfde_joint")):
            out[name].append(sum(m[col] for m in per_member) / len(per_member))
    return out


def small_case(seed=0, n=7, k=4, t=5, joints=2):
    """Futures, last observed poses with a planted singleton and near pairs, predictions near the futures."""
    rng = np.random.default_rng(seed)
    last = rng.normal(0, 0.15, (n, 3 * joints))
    last[0] += 5.0  # far from all: a singleton
    futures = rng.normal(0, 0.3, (n, t, 3 * joints))
    pred = futures[:, None] + rng.normal(0, 0.2, (n, k, t, 3 * joints))
    return last, futures, pred


def members_by_hand(last: np.ndarray, threshold: float) -> list[list[int]]:
    return [[j for j in range(len(last)) if norm(last[i] - last[j]) < threshold] for i in range(len(last))]


def test_multimodal_sets_hand_computed_on_a_small_sequence():
    # one joint moving along x: poses 0, 0.2, 0.45, 0.7, 2.0 (m); threshold 0.5, strict, i ∈ M_i
    last = np.zeros((5, 3))
    last[:, 0] = [0.0, 0.2, 0.45, 0.7, 2.0]
    sets = multimodal_sets(last, threshold=0.5)
    expected = [[0, 1, 2], [0, 1, 2, 3], [0, 1, 2, 3], [1, 2, 3], [4]]
    assert [sets.members(i).tolist() for i in range(5)] == expected
    assert sets.sizes.tolist() == [3, 4, 4, 3, 1]
    assert sets.singletons.tolist() == [4]
    # exactly 0.5 apart is not "< 0.5"
    last[:, 0] = [0.0, 0.5, 1.5, 1.5, 9.0]
    assert [multimodal_sets(last).members(i).tolist() for i in range(5)] == [[0], [1], [2, 3], [2, 3], [4]]


def test_multimodal_sets_in_blocks_equal_one_block():
    last, _, _ = small_case(n=23)
    whole, blocked = multimodal_sets(last, threshold=0.3), multimodal_sets(last, threshold=0.3, block=4)
    assert torch.equal(whole.indices, blocked.indices) and torch.equal(whole.offsets, blocked.offsets)
    assert [whole.members(i).tolist() for i in range(23)] == members_by_hand(last, 0.3)


@pytest.mark.parametrize("k", [1, 2, 5])
def test_every_metric_equals_the_written_out_formula(k):
    last, futures, pred = small_case(seed=k, k=k)
    sets = multimodal_sets(last, threshold=0.35)
    assert int(sets.sizes.max()) > 1 and int(sets.sizes.min()) == 1
    got = window_metrics(pred, np.arange(7), targets=futures, sets=sets, multimodal_joint=True)
    want = naive(pred, futures, members_by_hand(last, 0.35))
    assert set(got) == set(want)
    for name, value in want.items():
        assert_close(got[name], torch.tensor(value, dtype=torch.float64), msg=lambda m, name=name: f"{name}: {m}")


def test_one_sample_has_apd_zero_and_a_singleton_mm_equals_ade():
    last, futures, pred = small_case(k=1)
    sets = multimodal_sets(last, threshold=0.35)
    got = window_metrics(pred, np.arange(7), targets=futures, sets=sets)
    assert torch.equal(got["apd"], torch.zeros(7, dtype=torch.float64))
    assert_close(got["mmade"][0], got["ade"][0])
    assert_close(got["mmfde"][0], got["fde"][0])
    # K copies of one sample: APD 0 as well (to float tolerance)
    copies = window_metrics(torch.as_tensor(pred).expand(7, 6, 5, 6), np.arange(7), targets=futures, sets=sets)
    assert_close(copies["apd"], torch.zeros(7, dtype=torch.float64), atol=1e-12, rtol=0)
    assert_close(copies["ade"], got["ade"])


def test_a_perfect_prediction_scores_exactly_zero():
    last, futures, _ = small_case()
    sets = multimodal_sets(last, threshold=0.35)
    perfect = np.repeat(futures[:, None], 3, axis=1).astype(np.float32)
    got = window_metrics(perfect, np.arange(7), targets=futures.astype(np.float32), sets=sets)
    for name in ("apd", "ade", "fde", "ade_joint", "fde_joint"):
        assert torch.equal(got[name], torch.zeros(7, dtype=torch.float64)), name
    assert torch.equal(got["mmade"][0], torch.tensor(0.0, dtype=torch.float64))  # the singleton


def test_chunked_in_any_order_equals_unchunked():
    last, futures, pred = small_case(seed=3, n=19, k=6)
    sets = multimodal_sets(last, threshold=0.4)
    whole = StochasticScorer(futures, sets, multimodal_joint=True, motion=True)
    whole.add(np.arange(19), pred)
    order = np.random.default_rng(0).permutation(19)
    chunks = [(order[i : i + 4], pred[order[i : i + 4]].astype(np.float32)) for i in range(0, 19, 4)]
    # float32 chunks, a tiny batch budget (many batches): the same values
    parts = StochasticScorer(futures, sets, multimodal_joint=True, motion=True, budget=50)
    for ids, chunk in chunks:
        parts.add(ids, chunk)
    exact = StochasticScorer(futures, sets, multimodal_joint=True, motion=True)
    exact.add(np.arange(19), pred.astype(np.float32))
    for name, value in exact.per_window().items():
        assert_close(parts.per_window()[name], value, rtol=1e-12, atol=1e-12, msg=lambda m, name=name: f"{name}: {m}")
        assert_close(
            whole.per_window()[name], value, rtol=1e-6, atol=1e-6, msg=lambda m, name=name: f"{name}: {m}"
        )  # float32 inputs
    assert_close(parts.motion_curves(), exact.motion_curves(), rtol=1e-12, atol=1e-12)
    iterated = score_chunks(iter(chunks), targets=futures, sets=sets)
    assert_close(iterated.per_window()["mmade"], exact.per_window()["mmade"], rtol=1e-12, atol=1e-12)


def test_both_averaging_rules_on_a_set_with_a_singleton():
    sets = MultimodalSets(torch.tensor([0, 1, 2, 1, 2, 1, 2]), torch.tensor([0, 1, 4, 7]), 0.5)  # window 0 alone
    values = {"apd": torch.tensor([0.0, 2.0, 4.0]), "ade": torch.tensor([1.0, 2.0, 6.0])}
    every = average(values, sets.sizes, rule="all")
    skipped = average(values, sets.sizes, rule="skip-singletons")
    assert (every.rule, every.num_windows, every.values) == ("all", 3, {"apd": 2.0, "ade": 3.0})
    assert (skipped.rule, skipped.num_windows, skipped.values) == ("skip-singletons", 2, {"apd": 3.0, "ade": 4.0})
    assert skipped.as_dict() == {"rule": "skip-singletons", "num_windows": 2, "apd": 3.0, "ade": 4.0}
    with pytest.raises(InputError, match="rule='some'"):
        average(values, sets.sizes, rule="some")


def test_the_scorer_refuses_bad_chunks():
    last, futures, pred = small_case()
    scorer = StochasticScorer(futures, multimodal_sets(last))
    with pytest.raises(InputError, match="shape"):
        scorer.add([0, 1], pred[:3])
    scorer.add([0, 1], pred[:2])
    with pytest.raises(InputError, match="twice"):
        scorer.add([1, 2], pred[1:3])
    with pytest.raises(InputError, match="samples"):
        scorer.add([2], pred[2:3, :2])
    bad = pred[2:3].copy()
    bad[0, 0, 0, 0] = np.nan
    with pytest.raises(InputError, match="finite"):
        scorer.add([2], bad)
    with pytest.raises(InputError, match="5 of 7 windows"):
        scorer.per_window()
    with pytest.raises(InputError, match="multimodal sets"):
        StochasticScorer(futures[:3], multimodal_sets(last))


def test_humaneva_windows_sets_and_zero_velocity_golden_numbers(humaneva_test):
    w = humaneva_test
    assert w.future.shape == (188, 60, 42)
    assert w.fingerprint == "431785f422150cb685b63062121bc0b8696026c78811ba549bfbea8ddb346fc1"
    subjects = [subject for subject, _, _ in w.keys]
    assert [subjects.count(f"Validate/S{s}") for s in (1, 2, 3)] == [64, 71, 53]
    sets = multimodal_sets(w.seed[:, -1], threshold=0.5)
    assert round(float(sets.sizes.double().mean()), 4) == 9.2979
    assert sets.singletons.tolist() == [4, 64, 141, 164, 182]
    assert (int(sets.sizes.median()), int(sets.sizes.max()), int((sets.sizes < 10).sum())) == (7, 26, 120)
    scorer = StochasticScorer(w.future, sets)
    zero_velocity = np.repeat(w.seed[:, None, -1:], 60, axis=2)  # (188, 1, 60, 42): one sample, APD 0
    for begin in range(0, 188, 50):
        scorer.add(np.arange(begin, min(begin + 50, 188)), zero_velocity[begin : begin + 50])
    golden = {
        "all": (188, 0.565160, 0.749258, 0.620773, 0.754264),
        "skip-singletons": (183, 0.563439, 0.746820, 0.620572, 0.751962),
    }
    for rule, (count, *numbers) in golden.items():
        table = scorer.average(rule=rule)
        assert table.num_windows == count and table.values["apd"] == 0
        got = [table.values[name] for name in METRICS[1:]]
        assert_close(
            torch.tensor(got, dtype=torch.float64), torch.tensor(numbers, dtype=torch.float64), atol=1e-6, rtol=0
        )
