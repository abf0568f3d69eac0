"""Per-step cost of ``Process.run`` from Python against the plain Rust loop, in one run.

At the paper's point (L = 30, b = 1, R_c = 0.5, alpha = 0.833 ~ alpha_c, p = 0.01), the
same seed and the same number of steps (so the same trajectory) are run
  * through Python: ``arching.Process(params, seed).run(steps)``, which also collects
    the trace, return times, slip events and transitions and hands them to numpy, with
    the full trace and with no trace;
  * in Rust: ``StickSlipProcess::new(params, seed)`` then ``run_steps(steps, &mut ())``
    with no observer (``arching._rust_run_seconds``: the same compiled engine, called
    once).
Each case is one call timed from Python by the calling thread's CPU time and by the
wall clock. The three are interleaved, ``--repeats`` times each; the headline is the
fastest repeat (interference from other programs only ever adds time), the ratio of
medians in brackets. On a shared machine read the ratios, measured within one run.

Run: ``python python/bench/step.py [--steps 50000] [--repeats 21]``.
"""

import argparse
import statistics
import time

import arching


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    params = arching.Params(half_width=30, aspect_ratio=1.0, threshold=0.5, alpha=0.833, noise=0.01)

    # Both are timed the same way, from Python around one call that builds the process
    # from the seed and runs it, by the calling thread's CPU time (the Rust code runs on
    # that thread, GIL released; CPU time leaves out waiting for a core on a busy machine)
    # and by the wall clock.
    def timed(call):
        cpu, wall = time.thread_time(), time.perf_counter()
        call()
        return time.thread_time() - cpu, time.perf_counter() - wall

    def python(trace_every):
        return timed(lambda: arching.Process(params, args.seed).run(args.steps, trace_every=trace_every))

    def rust():
        return timed(lambda: arching._rust_run_seconds(params, args.seed, args.steps))

    cases = {
        "Rust run_steps, no observer": rust,
        "Python run, full trace": lambda: python(1),
        "Python run, no trace": lambda: python(None),
    }
    times = {name: [] for name in cases}
    python(None)  # warm-up: first-touch allocations, CPU frequency
    for _ in range(args.repeats):
        for name, f in cases.items():
            times[name].append(f())
    print(
        f"L = 30 (61 x 61 grains), b = 1, R_c = 0.5, alpha = 0.833, p = 0.01; "
        f"{args.steps} steps per repeat, {args.repeats} repeats"
    )
    rust_name = "Rust run_steps, no observer"
    for clock, index in [("CPU time", 0), ("wall clock", 1)]:
        base = [t[index] for t in times[rust_name]]
        print(f" {clock}: fastest repeat (median in brackets)")
        for name, ts in times.items():
            ts = [t[index] for t in ts]
            lo, med = min(ts), statistics.median(ts)
            print(
                f"  {name:30s} {lo / args.steps * 1e9:7.1f} ns/step ({args.steps / lo:9,.0f} steps/s),"
                f" ratio to Rust {lo / min(base):.3f} ({med / statistics.median(base):.3f})"
            )

if __name__ == "__main__":
    main()
