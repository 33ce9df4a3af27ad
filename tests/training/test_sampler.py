import numpy as np
import pytest

from posecast.training.sampler import WindowSampler


def test_per_sequence_pass_visits_every_sequence_once():
    lengths = [50, 10, 40, 60, 45, 30]  # the 10-frame one cannot hold a 30-frame window
    sampler = WindowSampler(lengths, window=30, batch_size=5, seed=0)
    seqs, starts = sampler.next_batch()
    assert sorted(seqs.tolist()) == [0, 2, 3, 4, 5]
    assert all(0 <= s <= lengths[q] - 30 for q, s in zip(seqs, starts))
    assert sampler.steps_per_epoch() == 1


@pytest.mark.parametrize("mode", ["per-sequence", "uniform"])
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
