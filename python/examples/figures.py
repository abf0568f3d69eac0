"""The paper's figure 2 and a load-field heat map, from Python.

Question: what do the two sides of the stick-slip transition look like, and where does
the load go in one configuration?

* ``force_trace.png``: the force F(t) at R_c = 0.5, p = 0.01, b = 1, L = 30 for
  alpha = 0.83 (sliding: the force keeps returning to zero) and alpha = 0.85 (jammed:
  it grows like s t), as in figure 2 of Claudin & Bouchaud (1998);
* ``load_field.png``: the loads w(i, n) of one configuration at alpha = 0.85 on a log
  scale (arches: the load dies out between the walls), with the loads the walls take.

Run (after ``pip install ./python matplotlib``)::

    python python/examples/figures.py                  # t up to 100,000
    python python/examples/figures.py --time 20000 --out output --seed 7

It prints, for each alpha, the slope F/t and the number of returns of F to zero.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import arching  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description="figure 2 and a load field, from Python")
    ap.add_argument("--time", type=int, default=100_000, help="run until this time index")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("output"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for ax, alpha, colour in zip(axes, [0.83, 0.85], ["tab:blue", "tab:red"]):
        params = arching.Params(half_width=30, aspect_ratio=1.0, threshold=0.5, alpha=alpha, noise=0.01)
        process = arching.Process(params, args.seed)
        # One sample every 5 sticks keeps the figure light; the run itself is whole.
        run = process.run_until(t=args.time, trace_every=5)
        side = "sliding" if alpha < 0.84 else "jammed"
        ax.plot(run.trace_time, run.trace_force, lw=0.6, color=colour)
        ax.set_ylabel("force F")
        ax.set_title(f"alpha = {alpha} ({side}): {len(run.return_times)} returns to zero", fontsize=10)
        print(
            f"alpha = {alpha}: F/t = {process.force / process.time:.4f}, "
            f"{len(run.return_times)} returns to zero, p_s = {run.p_s.value:.3f}"
        )
    axes[-1].set_xlabel("time t")
    fig.suptitle("Force traces, L = 30, b = 1, R_c = 0.5, p = 0.01 (figure 2)")
    fig.tight_layout()
    fig.savefig(args.out / "force_trace.png", dpi=130)
    plt.close(fig)

    params = arching.Params(half_width=30, aspect_ratio=1.0, threshold=0.5, alpha=0.85, noise=0.01)
    field = arching.load_field(params, args.seed, force=1.0)
    with np.errstate(divide="ignore"):
        logw = np.log10(field.loads)
    fig, (ax, axw) = plt.subplots(
        1, 2, figsize=(8, 5.2), gridspec_kw={"width_ratios": [4, 1.2]}, sharey=True
    )
    finite = logw[np.isfinite(logw)]
    image = ax.imshow(
        np.where(np.isfinite(logw), logw, np.nan),
        origin="lower",
        extent=field.extent,
        aspect="auto",
        cmap="viridis",
        vmin=max(finite.min(), -8.0),
        vmax=finite.max(),
    )
    ax.set_xlabel("column i")
    ax.set_ylabel("row n")
    state = "slips" if field.transmits else "sticks: nothing reaches the top"
    ax.set_title(f"log10 w(i, n) at F = 1, alpha = 0.85 ({state})", fontsize=10)
    fig.colorbar(image, ax=ax, label="log10 load (white: unloaded)")
    rows = np.arange(field.loads.shape[0])
    axw.barh(rows, -field.wall_loads[:, 0], height=1.0, color="tab:purple", label="left")
    axw.barh(rows, field.wall_loads[:, 1], height=1.0, color="tab:orange", label="right")
    axw.axvline(0.0, color="black", lw=0.5)
    axw.set_xlabel("wall load (left < 0)")
    axw.set_title("walls", fontsize=10)
    axw.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out / "load_field.png", dpi=130)
    plt.close(fig)
    print(f"wrote {args.out / 'force_trace.png'} and {args.out / 'load_field.png'}")


if __name__ == "__main__":
    main()
