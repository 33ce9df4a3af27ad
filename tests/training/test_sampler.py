import numpy as np
import pytest

from posecast.training.sampler import WINDOW_MODES, WindowSampler


def test_per_sequence_pass_visits_every_sequence_once():
    lengths = [50, 10, 40, 60, 45, 30]  # the 10-frame one cannot hold a 30-frame window
    sampler = WindowSampler(lengths, window=30, batch_size=5, seed=0)
    seqs, starts = sampler.next_batch()
    assert sorted(seqs.tolist()) == [0, 2, 3, 4, 5]
    assert all(0 <= s <= lengths[q] - 30 for q, s in zip(seqs, starts))
    assert sampler.steps_per_epoch() == 1


@pytest.mark.parametrize("mode", WINDOW_MODES)
def test_state_continues_the_stream(mode):
    sampler = WindowSampler([100, 80, 64, 90], window=32, batch_size=3, seed=7, mode=mode)
    sampler.next_batch()
    state = sampler.state_dict()
    expected = [sampler.next_batch() for _ in range(4)]
    other = WindowSampler([100, 80, 64, 90], window=32, batch_size=3, seed=99, mode=mode)
    other.load_state_dict(state)
    for (s1, t1), (s2, t2) in zip(expected, (other.next_batch() for _ in range(4))):
        np.testing.assert_array_equal(s1, s2)
        np.testing.assert_array_equal(t1, t2)


def test_uniform_starts_are_valid():
    lengths = [40, 33, 100]
    sampler = WindowSampler(lengths, window=33, batch_size=500, seed=1, mode="uniform")
    seqs, starts = sampler.next_batch()
    assert (starts >= 0).all() and (starts + 33 <= np.asarray(lengths)[seqs]).all()
    assert set(seqs.tolist()) == {0, 1, 2}


def test_no_sequence_long_enough():
    with pytest.raises(ValueError, match="30 frames"):
        WindowSampler([10, 20], window=30, batch_size=2, seed=0)


def test_all_mode_takes_every_window_once_a_pass_and_drops_the_last_incomplete_batch():
    lengths = [40, 10, 35]  # windows of 30: 11 + 0 + 6 = 17 a pass; batches of 5 → 3 full, 2 dropped
    sampler = WindowSampler(lengths, window=30, batch_size=5, seed=3, mode="all")
    assert sampler.steps_per_epoch() == 3
    for _ in range(2):  # two passes, each a fresh order
        pairs = [pair for _ in range(3) for pair in zip(*(a.tolist() for a in sampler.next_batch()))]
        assert len(set(pairs)) == 15  # no window twice within a pass
        assert set(pairs) <= {(0, s) for s in range(11)} | {(2, s) for s in range(6)}
    first = WindowSampler(lengths, window=30, batch_size=5, seed=3, mode="all")
    orders = [np.concatenate([first.next_batch()[1] for _ in range(3)]) for _ in range(2)]
    assert not np.array_equal(*orders)  # shuffled anew each pass


def test_all_mode_with_fewer_windows_than_a_batch_runs_on_into_the_next_pass():
    sampler = WindowSampler([32], window=30, batch_size=5, seed=0, mode="all")  # 3 windows
    seqs, starts = sampler.next_batch()
    assert len(starts) == 5 and sorted(starts[:3].tolist()) == [0, 1, 2]


def test_time_reversal_draws_from_the_same_stream():
    sampler = WindowSampler([100, 80], window=30, batch_size=400, seed=5, mode="all", time_reversal=0.5)
    sampler.next_batch()
    flips = sampler.draw_reversed(400)
    assert 150 < flips.sum() < 250  # about half
    state = sampler.state_dict()
    expected = (sampler.next_batch(), sampler.draw_reversed(400))
    other = WindowSampler([100, 80], window=30, batch_size=400, seed=5, mode="all", time_reversal=0.5)
    other.load_state_dict(state)
    np.testing.assert_array_equal(other.next_batch()[1], expected[0][1])
    np.testing.assert_array_equal(other.draw_reversed(400), expected[1])
    # probability 0 draws nothing: the stream is that of a sampler without the augmentation
    plain = WindowSampler([100, 80], window=30, batch_size=4, seed=5, mode="uniform")
    off = WindowSampler([100, 80], window=30, batch_size=4, seed=5, mode="uniform", time_reversal=0.0)
    assert not off.draw_reversed(4).any()
    np.testing.assert_array_equal(plain.next_batch()[1], off.next_batch()[1])


def test_independent_draws_a_uniform_subject_then_sequence_then_start_before_the_last_window():
    # subject a: sequences 0 (40 frames) and 1 (30); subject b: sequence 2 (100); 3 (20) holds no 20-frame
    # start before its end, DLow's exclusive bound randint(L − window)
    lengths, groups = [40, 30, 100, 20], ["a", "a", "b", "b"]
    sampler = WindowSampler(lengths, window=20, batch_size=200_000, seed=3, mode="independent", groups=groups)
    seqs, starts = sampler.next_batch()
    share = np.bincount(seqs, minlength=4) / len(seqs)
    np.testing.assert_allclose(share, [0.25, 0.25, 0.5, 0.0], atol=0.005)  # a subject, then one of its sequences
    for seq, length in ((0, 40), (1, 30), (2, 100)):
        counts = np.bincount(starts[seqs == seq], minlength=length - 20)
        assert len(counts) == length - 20  # starts 0 … L − 21: the window ending on the last frame never
        np.testing.assert_allclose(counts / counts.sum(), 1 / (length - 20), atol=0.01)
    with pytest.raises(ValueError, match="more than 20 frames"):
        WindowSampler([20, 20], window=20, batch_size=2, seed=0, mode="independent")


def test_independent_is_deterministic_under_the_seed_and_resumes():
    make = lambda seed: WindowSampler(  # noqa: E731
        [90, 80, 120, 75], window=75, batch_size=8, seed=seed, mode="independent", groups=[1, 1, 2, 3]
    )
    first, again, other = make(5), make(5), make(6)
    for _ in range(3):
        a, b = first.next_batch(), again.next_batch()
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(make(5).next_batch()[1], other.next_batch()[1])
    state = first.state_dict()
    expected = [first.next_batch() for _ in range(3)]
    resumed = make(99)
    resumed.load_state_dict(state)
    for (s1, t1), (s2, t2) in zip(expected, (resumed.next_batch() for _ in range(3))):
        np.testing.assert_array_equal(s1, s2)
        np.testing.assert_array_equal(t1, t2)
