"""The process object: arrays' shapes and dtypes, their consistency, reproducibility,
checkpoints that pickle, and the GIL released while Rust runs."""

import copy
import pickle
import threading
import time

import numpy as np
import pytest

import arching

SMALL = arching.Params(half_width=8, alpha=0.5, noise=0.05)


def test_run_arrays_shapes_and_dtypes():
    process = arching.Process(SMALL, 3)
    run = process.run(4000)
    n = len(run.trace_t)
    for name, dtype, length in [
        ("trace_t", np.uint64, n),
        ("trace_k", np.uint64, n),
        ("trace_time", np.float64, n),
        ("trace_force", np.float64, n),
        ("return_times", np.uint64, len(run.return_t)),
        ("return_t", np.uint64, len(run.return_times)),
        ("slip_heights", np.uint64, len(run.slip_t)),
        ("slip_t", np.uint64, len(run.slip_heights)),
        ("slip_k_before", np.uint64, len(run.slip_heights)),
        ("slip_reached_zero", np.bool_, len(run.slip_heights)),
    ]:
        a = getattr(run, name)
        assert a.dtype == dtype, name
        assert a.shape == (length,), name
    assert run.transitions.shape == (2, 2) and run.transitions.dtype == np.uint64
    assert run.steps == run.sticks + run.slips == 4000
    assert len(run.return_times) > 0 and len(run.slip_heights) > 0


def test_run_arrays_agree_with_each_other_and_the_state():
    process = arching.Process(SMALL, 4)
    run = process.run(6000)
    # One trace sample per stick; the last one is the current state.
    assert len(run.trace_t) == run.sticks
    assert np.all(np.diff(run.trace_t.astype(np.int64)) == 1)
    assert run.trace_t[-1] == process.t or process.k < run.trace_k[-1]
    # Return times add up to the time of the last return.
    assert run.return_times.sum() == run.return_t[-1]
    assert np.all(run.slip_reached_zero.sum() == len(run.return_times))
    # Slip heights: each event at most the force it started from; in all, the slips.
    assert np.all(run.slip_heights <= run.slip_k_before)
    assert run.slip_heights.sum() <= run.slips
    # Forces and times are the indices times dF and dt.
    np.testing.assert_array_equal(run.trace_force, run.trace_k.astype(float))
    assert run.transitions.sum() <= run.steps
    q_s, err = run.q_s
    tr = run.transitions
    assert q_s == tr[0, 1] / (tr[0, 0] + tr[0, 1]) and err > 0


def test_decimated_and_no_trace():
    a = arching.Process(SMALL, 5).run(3000, trace_every=10)
    b = arching.Process(SMALL, 5).run(3000)
    assert np.all(a.trace_t % 10 == 0)
    keep = b.trace_t % 10 == 0
    np.testing.assert_array_equal(a.trace_t, b.trace_t[keep])
    np.testing.assert_array_equal(a.trace_k, b.trace_k[keep])
    c = arching.Process(SMALL, 5).run(3000, trace_every=None)
    assert c.trace_t.shape == (0,) and c.sticks == b.sticks
    with pytest.raises(ValueError, match="trace decimation = 0"):
        arching.Process(SMALL, 5).run(10, trace_every=0)


def test_run_until_time_and_index():
    p = SMALL.replace(time_step=0.5, force_step=2.0)
    process = arching.Process(p, 6)
    run = process.run_until(100.0)
    assert process.t == 200 and process.time == 100.0
    assert process.force == 2.0 * process.k
    np.testing.assert_array_equal(run.trace_time, run.trace_t * 0.5)
    process.run_until(t=250)
    assert process.t == 250
    process.run_until(t=10)  # already past: nothing to do
    assert process.t == 250
    process.run_until(125.2)
    assert process.t == 251
    with pytest.raises(ValueError, match="exactly one"):
        process.run_until()
    with pytest.raises(ValueError, match="time = -1"):
        process.run_until(-1.0)


def test_same_seed_same_numbers_other_seed_others():
    a = arching.Process(SMALL, 11).run(5000)
    b = arching.Process(SMALL, 11).run(5000)
    c = arching.Process(SMALL, 12).run(5000)
    for name in ["trace_t", "trace_k", "return_times", "slip_heights", "transitions"]:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.trace_k, c.trace_k)


def test_runs_in_pieces_equal_one_run():
    whole = arching.Process(SMALL, 13)
    w = whole.run(4000)
    pieces = arching.Process(SMALL, 13)
    r1 = pieces.run(1500)
    r2 = pieces.run(2500)
    np.testing.assert_array_equal(w.trace_k, np.concatenate([r1.trace_k, r2.trace_k]))
    assert (whole.k, whole.t) == (pieces.k, pieces.t)


@pytest.mark.parametrize(
    "law, wall, drawing",
    [
        (None, None, "eager"),
        (None, None, "lazy"),
        (arching.ConstantQ(0.5), arching.FrictionWall(0.3), "eager"),
        (arching.BetaQ(2.0, 2.0), arching.ReflectingWall(), "eager"),
        (arching.BetaQ(0.5, 1.5), arching.PeriodicSides(), "lazy"),
    ],
)
def test_checkpoints_pickle_and_resume_bit_for_bit(law, wall, drawing):
    process = arching.Process(SMALL, 21, law=law, wall=wall, drawing=drawing)
    process.run(1234)
    saved = pickle.dumps(process)
    reference = process.run(3000)
    back = pickle.loads(saved)
    assert back.drawing == drawing
    assert repr(back.law) == repr(process.law) and repr(back.wall) == repr(process.wall)
    again = back.run(3000)
    assert (back.k, back.t) == (process.k, process.t)
    for name in ["trace_t", "trace_k", "return_times", "slip_heights", "transitions"]:
        np.testing.assert_array_equal(getattr(again, name), getattr(reference, name))
    twin = copy.deepcopy(back)
    np.testing.assert_array_equal(twin.run(500).trace_k, back.run(500).trace_k)


def test_corrupt_checkpoints_are_refused():
    process = arching.Process(SMALL, 1)
    state = process.__getstate__()
    with pytest.raises(ValueError, match="no header"):
        process.__setstate__(b"{}")
    with pytest.raises(ValueError, match="checkpoint"):
        process.__setstate__(state.replace(b'"noise":0.05', b'"noise":7.0'))
    head, body = state.split(b"\n", 1)
    with pytest.raises(ValueError, match="format"):
        process.__setstate__(head.replace(b"checkpoint 1", b"checkpoint 0") + b"\n" + body)
    # A refused checkpoint leaves the process as it was.
    assert (process.k, process.t) == (0, 0)


def test_run_releases_the_gil():
    process = arching.Process(arching.Params(half_width=30, alpha=0.83), 1)
    worker = threading.Thread(target=process.run, args=(300_000,), kwargs={"trace_every": None})
    ticks = 0
    start = time.perf_counter()
    worker.start()
    while worker.is_alive():
        ticks += 1
    elapsed = time.perf_counter() - start
    # With the GIL held for the whole run this loop could not turn at all meanwhile.
    assert elapsed > 0.05 and ticks > 1000, (elapsed, ticks)


def test_arrays_stop_at_max_records_with_a_warning_and_complete_counts():
    full = arching.Process(SMALL, 31)
    whole = full.run(4000)
    assert not whole.truncated
    capped = arching.Process(SMALL, 31)
    with pytest.warns(RuntimeWarning, match="max_records"):
        run = capped.run(4000, max_records=10)
    assert run.truncated
    assert len(run.trace_t) == len(run.slip_heights) == 10
    np.testing.assert_array_equal(run.trace_k, whole.trace_k[:10])
    assert (run.sticks, run.slips) == (whole.sticks, whole.slips)
    np.testing.assert_array_equal(run.transitions, whole.transitions)
    assert (capped.k, capped.t) == (full.k, full.t)
