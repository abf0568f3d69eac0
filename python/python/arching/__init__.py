"""The stick-slip Scalar Arching Model of granular media (Claudin & Bouchaud 1998).

Python bindings of the Rust crate ``arching``: every call runs whole in Rust with the
GIL released, results come back as numpy arrays, and the same seed gives the same
numbers as the Rust crate (the model is specified in the repository's docs/MODEL.md).

Quick start::

    import arching

    params = arching.Params(half_width=30, aspect_ratio=1.0, threshold=0.5,
                            alpha=0.83, noise=0.01)
    process = arching.Process(params, seed=2026)
    run = process.run_until(20_000)
    run.trace_time, run.trace_force      # F(t) after each stick
    run.return_times                      # tau of each return of F to zero
    run.p_s, run.q_s                      # transition estimates with errors

    field = arching.load_field(params, seed=1)
    # matplotlib.pyplot.imshow(field.loads, origin="lower", extent=field.extent)

    found = arching.alpha_c(params, target_error=0.001, seed=1)
    found.value, found.std_error, found.target_met   # the critical point with its error

    # Other rules of which numbers a stick redraws (docs/MODEL.md, "Noise rules").
    shaken = arching.Process(params, seed=1, noise=arching.LoadNoise(gamma=1.0, floor=0.001))
    shaken.run(10_000)
    shaken.redraw_share                   # the mean share of numbers a stick redrew
"""

from ._arching import (
    AnchoringWall,
    BetaQ,
    ConstantQ,
    CriticalPoint,
    DepthNoise,
    Estimate,
    FrictionWall,
    LoadField,
    LoadNoise,
    Params,
    PeriodicSides,
    Process,
    ReflectingWall,
    Run,
    UniformNoise,
    UniformQ,
    WallNoise,
    __version__,
    _rust_run_seconds,
    alpha_c,
    alpha_c_sweep,
    load_field,
    p_s,
    p_s_sweep,
    point_seed,
    q_s,
    q_s_sweep,
    stick_fraction,
    stick_fraction_sweep,
    threads,
)

__all__ = [
    "AnchoringWall",
    "BetaQ",
    "ConstantQ",
    "CriticalPoint",
    "DepthNoise",
    "Estimate",
    "FrictionWall",
    "LoadField",
    "LoadNoise",
    "Params",
    "PeriodicSides",
    "Process",
    "ReflectingWall",
    "Run",
    "UniformNoise",
    "UniformQ",
    "WallNoise",
    "__version__",
    "alpha_c",
    "alpha_c_sweep",
    "load_field",
    "p_s",
    "p_s_sweep",
    "point_seed",
    "q_s",
    "q_s_sweep",
    "stick_fraction",
    "stick_fraction_sweep",
    "threads",
]
