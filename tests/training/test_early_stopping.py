from posecast.training.early_stopping import EarlyStopping


def _run(scores, patience):
    stopper = EarlyStopping(patience=patience, min_improvement=0.01)
    history = []
    for step, score in enumerate(scores):
        best = stopper.update(score, step=step)
        history.append((best, stopper.bad_rounds, stopper.should_stop))
    return stopper, history


def test_small_improvements_become_best_but_do_not_reset_patience():
    # 10 → 9.95 → 9.9 are new bests (each < 1 % better), so the counter still runs out.
    stopper, history = _run([10.0, 9.95, 9.9], patience=2)
    assert [h[0] for h in history] == [True, True, True]
    assert [h[1] for h in history] == [0, 1, 2]
    assert stopper.should_stop and stopper.best == 9.9 and stopper.best_step == 2


def test_improvement_above_one_percent_resets():
    stopper, history = _run([10.0, 10.5, 9.8, 9.79, 9.6], patience=3)
    assert [h[1] for h in history] == [0, 1, 0, 1, 0]  # 10 → 9.8 is 2 %; 9.8 → 9.6 is 2.04 %
    assert not stopper.should_stop and stopper.best == 9.6


def test_exactly_one_percent_is_not_enough():
    _, history = _run([10.0, 9.9], patience=5)
    assert history[1][:2] == (True, 1)


def test_nan_counts_against_patience_and_state_round_trips():
    stopper, _ = _run([1.0, float("nan")], patience=2)
    assert stopper.bad_rounds == 1 and stopper.best == 1.0
    other = EarlyStopping(patience=2)
    other.load_state_dict(stopper.state_dict())
    assert other.state_dict() == stopper.state_dict()
    other.update(1.5, step=9)
    assert other.should_stop


def test_patience_zero_never_stops():
    stopper, _ = _run([1.0, 2.0, 3.0, 4.0], patience=0)
    assert not stopper.should_stop
