"""Per-step cost of ``Process.run`` from Python against the plain Rust loop, in one run.

At the paper's point (L = 30, b = 1, R_c = 0.5, alpha = 0.833 ~ alpha_c, p = 0.01), the
same seed and the same number of steps (so the same trajectory) are timed
  * through Python: ``arching.Process(params, seed).run(steps)`` (wall clock around the
    call, so it includes collecting the trace, returns, slip events and transitions and
    handing them to numpy), with the full trace and with no trace;
  * in Rust: ``StickSlipProcess::run_steps(steps, &mut ())`` with no observer, timed in
    Rust (``arching._rust_run_seconds``, the same compiled engine).
The three are interleaved, ``--repeats`` times each, and the medians compared. Timings
are noisy on a shared machine: read the ratio, which is measured within one run.

Run: ``python python/bench/step.py [--steps 200000] [--repeats 7]``.
"""

import argparse
import statistics
import time

import arching


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    params = arching.Params(half_width=30, aspect_ratio=1.0, threshold=0.5, alpha=0.833, noise=0.01)

    def python(trace_every):
        process = arching.Process(params, args.seed)
        start = time.perf_counter()
        process.run(args.steps, trace_every=trace_every)
        return time.perf_counter() - start

    def rust():
        return arching._rust_run_seconds(params, args.seed, args.steps)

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
        f"{args.steps} steps, median of {args.repeats}"
    )
    base = statistics.median(times["Rust run_steps, no observer"])
    for name, ts in times.items():
        m = statistics.median(ts)
        spread = (max(ts) - min(ts)) / m
        print(
            f"  {name:30s} {m / args.steps * 1e9:8.1f} ns/step  {args.steps / m:10,.0f} steps/s"
            f"  ratio to Rust {m / base:.3f}  (spread {spread:.0%})"
        )


if __name__ == "__main__":
    main()
