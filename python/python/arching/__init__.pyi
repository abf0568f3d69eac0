"""Type stubs of the ``arching`` package (the Rust extension ``arching._arching``)."""

from typing import Iterator, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

F64 = npt.NDArray[np.float64]
U64 = npt.NDArray[np.uint64]
# Every seed is an integer with 0 <= seed < 2**64: one out of that range raises
# ValueError naming it (TypeError for a value that is not an integer).
# How a process keeps its configuration and steps; "auto" is sparse from half_width = 150.
SteppingChoice = Literal["auto", "dense", "sparse"]

class Params:
    """Validated model parameters (docs/MODEL.md sections 1, 3 and 4).

    ``height`` (H) or ``aspect_ratio`` (b, H = round(2 b L); default 1.0) sets the
    height. A bad value raises ``ValueError`` with the crate's message (the parameter,
    its value, the allowed range).
    """

    def __init__(
        self,
        half_width: int = 30,
        aspect_ratio: Optional[float] = None,
        threshold: float = 0.5,
        alpha: float = 0.838,
        noise: float = 0.01,
        force_step: float = 1.0,
        time_step: float = 1.0,
        *,
        height: Optional[int] = None,
    ) -> None: ...
    def replace(self, **changes: Union[int, float]) -> "Params":
        """A copy with some values changed (validated again)."""
    @property
    def half_width(self) -> int:
        """L: columns -L..=L."""
    @property
    def height(self) -> int:
        """H: rows 0..=H."""
    @property
    def width(self) -> int:
        """2L + 1."""
    @property
    def rows(self) -> int:
        """H + 1."""
    @property
    def grains(self) -> int:
        """(2L + 1)(H + 1)."""
    @property
    def aspect_ratio(self) -> float:
        """b = H / (2L)."""
    @property
    def threshold(self) -> float:
        """The slip threshold R_c (inf switches the arching rule off)."""
    @property
    def alpha(self) -> float:
        """The walls' jamming ability."""
    @property
    def noise(self) -> float:
        """The mechanical noise p."""
    @property
    def force_step(self) -> float:
        """dF."""
    @property
    def time_step(self) -> float:
        """dt."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class UniformQ:
    """The paper's law: q uniform on (0, 1) (the default)."""

    def __init__(self) -> None: ...

class ConstantQ:
    """Every q equal to one constant in [0, 1]."""

    def __init__(self, q: float) -> None: ...
    @property
    def q(self) -> float: ...

class BetaQ:
    """q drawn from Beta(a, b), a > 0, b > 0."""

    def __init__(self, a: float, b: float) -> None: ...
    @property
    def a(self) -> float: ...
    @property
    def b(self) -> float: ...

class AnchoringWall:
    """The paper's stochastic anchoring wall (the default)."""

    def __init__(self) -> None: ...

class FrictionWall:
    """Each wall grain sends the fraction mu in [0, 1] of its load into the wall."""

    def __init__(self, mu: float) -> None: ...
    @property
    def mu(self) -> float: ...

class ReflectingWall:
    """A wall grain sends everything to its interior neighbour."""

    def __init__(self) -> None: ...

class PeriodicSides:
    """No walls: columns -L and +L are neighbours."""

    def __init__(self) -> None: ...

class UniformNoise:
    """The paper's noise: a stick redraws each number with probability ``params.noise``
    (the default)."""

    def __init__(self) -> None: ...

class LoadNoise:
    """Load-dependent noise: a loaded grain's q is redrawn with probability
    min(1, p (w / w_mean)^gamma), an unloaded grain's with the floor p_0, a wall number
    with ``wall`` (the floor when ``None``). -64 <= gamma <= 64; floor and wall in
    [0, 1]."""

    def __init__(self, gamma: float, floor: float, wall: Optional[float] = None) -> None: ...
    @property
    def gamma(self) -> float: ...
    @property
    def floor(self) -> float: ...
    @property
    def wall(self) -> float:
        """The probability of a wall number (the floor unless ``wall`` was given)."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class WallNoise:
    """Only the walls move: each wall number with probability ``params.noise``, no q."""

    def __init__(self) -> None: ...

class DepthNoise:
    """A depth profile: every number of row n redrawn with probability ``profile[n]``,
    one probability in [0, 1] per row 0..=H (it replaces ``params.noise``)."""

    def __init__(self, profile: Sequence[float]) -> None: ...
    @staticmethod
    def linear(params: Params, bottom: float, top: float) -> "DepthNoise":
        """A straight profile for ``params``: ``bottom`` at row 0, ``top`` at row H."""
    @property
    def profile(self) -> F64:
        """[H + 1]: the probability of each row, from the bottom (a copy)."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

Law = Union[UniformQ, ConstantQ, BetaQ]
Wall = Union[AnchoringWall, FrictionWall, ReflectingWall, PeriodicSides]
Noise = Union[UniformNoise, LoadNoise, WallNoise, DepthNoise]

class Estimate:
    """A value with its standard error; unpacks as ``value, std_error = e``."""

    value: float
    std_error: float
    def __init__(self, value: float, std_error: float) -> None: ...
    def __iter__(self) -> Iterator[float]: ...
    def __len__(self) -> int: ...

class Run:
    """The arrays of one ``Process.run`` / ``Process.run_until`` call."""

    trace_t: U64
    """Time index t after each recorded stick (every ``trace_every``-th t)."""
    trace_k: U64
    """Force index k at each trace sample."""
    trace_time: F64
    """t dt at each trace sample."""
    trace_force: F64
    """k dF at each trace sample."""
    return_times: U64
    """The return times tau (in units of t) of the force to zero."""
    return_t: U64
    """The time index of each return to zero."""
    slip_heights: U64
    """The height (in dF) of each slip event that ended."""
    slip_t: U64
    """The time index of each slip event."""
    slip_k_before: U64
    """The force index just before each slip event."""
    slip_reached_zero: npt.NDArray[np.bool_]
    """Whether each slip event ended at zero force."""
    transitions: U64
    """[2, 2] counts transitions[from, to] of consecutive tested steps, 0 = stick, 1 = slip."""
    sticks: int
    slips: int
    truncated: bool
    """Whether an array reached ``max_records`` and stopped growing (counts stay complete)."""
    @property
    def steps(self) -> int: ...
    @property
    def q_s(self) -> Estimate:
        """Fraction of stick -> slip among transitions from a stick."""
    @property
    def p_s(self) -> Estimate:
        """Fraction of slip -> slip among transitions from a slip."""

class LoadField:
    """One configuration's load field: ``loads[n, i + L]`` is grain (i, n)'s load."""

    loads: F64
    """[H + 1, 2L + 1], rows by columns, row 0 at the piston."""
    wall_loads: F64
    """[H + 1, 2]: loads the left (0) and right (1) walls took in each row."""
    q: F64
    """[H + 1, 2L + 1]: the coefficients q (NaN where a sparse process has not drawn one)."""
    wall_numbers: F64
    """[H + 1, 2]: the wall numbers a(left, n), a(right, n)."""
    applied: float
    walls: float
    free_surface: float
    transmits: bool
    half_width: int
    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """For ``imshow(field.loads, origin="lower", extent=field.extent)``."""

class Process:
    """The stick-slip process (docs/MODEL.md section 4), seeded like the Rust crate's.

    ``stepping``: ``"dense"`` (all N numbers stored and redrawn), ``"sparse"`` (a number
    drawn when propagation reads it; a step costs what the loaded grains cost) or
    ``"auto"`` (sparse from ``half_width = 150``, dense below). ``drawing`` (``"eager"``
    by default, or ``"lazy"``) is how a dense process's slips redraw; naming it for a
    sparse process raises ``ValueError``. ``noise`` is the rule of which numbers a stick
    redraws (``UniformNoise()`` by default); any other rule steps densely (``"auto"`` is
    then dense at any size, ``"sparse"`` raises ``ValueError``). Pickles (a checkpoint
    with the generator's state, the stepping and the noise rule: the copy continues bit
    for bit).
    """

    def __init__(
        self,
        params: Params,
        seed: int,
        *,
        law: Optional[Law] = None,
        wall: Optional[Wall] = None,
        noise: Optional[Noise] = None,
        stepping: SteppingChoice = "auto",
        drawing: Optional[Literal["eager", "lazy"]] = None,
    ) -> None: ...
    def run(self, steps: int, *, trace_every: Optional[int] = 1, max_records: int = 2**24) -> Run:
        """Runs ``steps`` steps in Rust without the GIL (``trace_every=None``: no trace).

        Each array keeps at most ``max_records`` entries (then ``Run.truncated``).
        """
    def run_until(
        self,
        time: Optional[float] = None,
        *,
        t: Optional[int] = None,
        trace_every: Optional[int] = 1,
        max_records: int = 2**24,
    ) -> Run:
        """Runs until t dt >= ``time`` (or the time index reaches ``t``)."""
    def load_field(self, force: float = 1.0) -> LoadField:
        """The load field of the configuration the next step tests, under ``force``."""
    @property
    def k(self) -> int: ...
    @property
    def t(self) -> int: ...
    @property
    def force(self) -> float: ...
    @property
    def time(self) -> float: ...
    @property
    def params(self) -> Params: ...
    @property
    def drawing(self) -> Optional[Literal["eager", "lazy"]]:
        """How a dense process's slips redraw; ``None`` for a sparse process."""
    @property
    def stepping(self) -> Literal["dense", "sparse"]:
        """The stepping in use (``"auto"`` resolved)."""
    @property
    def law(self) -> Law: ...
    @property
    def wall(self) -> Wall: ...
    @property
    def noise(self) -> Noise: ...
    @property
    def redraw_share(self) -> Estimate:
        """The mean share of the N numbers a stick redraws (sum_x p_x / N over the sticks
        since the process was built or restored), with its regenerative error: exact
        (error 0) for the uniform rule and for a rule whose share never changes."""
    def __getstate__(self) -> bytes: ...
    def __setstate__(self, state: bytes) -> None: ...

class CriticalPoint:
    """alpha_c with its standard error, how the search went, and the points it measured.

    ``str(point)`` is the crate's one-line summary.
    """

    value: float
    std_error: float
    reliable: bool
    """Whether the standard error can be trusted."""
    reliability: str
    """Why it can or cannot, in words (``"reliable"`` when it can)."""
    target_met: bool
    """A reliable standard error within the target (false when the time budget or
    ``max_rounds`` ran out first)."""
    steps: int
    """Chain steps run in all (both stages)."""
    rounds: int
    """Refine rounds run (0 when the bracket's probes met the target)."""
    elapsed: float
    """Wall time of the search, in seconds."""
    alphas: F64
    """Every alpha measured (both stages), in increasing order."""
    stick_fractions: F64
    """pi_J at each alpha."""
    errors: F64
    """The regenerative standard error of each pi_J."""
    stage: npt.NDArray[np.str_]
    """``"bracket"`` or ``"refine"``: the stage that measured each point."""
    chain_steps: U64
    """The chain steps recorded at each point."""
    @property
    def estimate(self) -> Estimate: ...

def load_field(
    params: Params,
    seed: int,
    *,
    force: float = 1.0,
    law: Optional[Law] = None,
    wall: Optional[Wall] = None,
) -> LoadField:
    """The load field of a fresh configuration drawn from ``seed``."""

def alpha_c(
    params: Params,
    *,
    target_error: float = 0.001,
    law: Optional[Law] = None,
    wall: Optional[Wall] = None,
    noise: Optional[Noise] = None,
    time_budget: Optional[float] = None,
    seed: int = 0,
    stepping: SteppingChoice = "auto",
    bracket: Tuple[float, float] = (0.0, 1.0),
    points_per_round: int = 4,
    max_rounds: int = 8,
) -> CriticalPoint:
    """alpha_c where the chain's stick fraction crosses 1/2, by the crate's one-call
    search (``analysis::alpha_c_with``): a bracket stage, then refine rounds until the
    standard error is reliable and at most ``target_error``, ``max_rounds`` refine
    rounds have run, or ``time_budget`` seconds would be exceeded. ``seed``: an
    integer, 0 <= seed < 2**64 (``ValueError`` otherwise). A ``noise`` rule other than
    the uniform one steps every chain densely, whatever ``stepping`` says.

    The former knobs ``steps``, ``lower``, ``upper``, ``rounds``, ``tolerance`` and
    ``min_half_width`` are gone: chain lengths follow the target, ``bracket`` is
    ``(lower, upper)`` and ``target_error`` replaces ``tolerance``.
    """

def stick_fraction(
    params: Params,
    *,
    seed: int,
    steps: int = 200_000,
    burn_in: Optional[int] = None,
    batch: Optional[int] = None,
    law: Optional[Law] = None,
    wall: Optional[Wall] = None,
    noise: Optional[Noise] = None,
    stepping: SteppingChoice = "auto",
) -> Estimate:
    """The stationary stick fraction pi_J with its batch-means error (a ``noise`` rule
    other than the uniform one steps densely, whatever ``stepping`` says)."""

def p_s(params: Params, *, seed: int, samples: int = 100_000) -> Estimate:
    """The fraction of fresh configurations that slip."""

def q_s(
    params: Params, *, seed: int, samples: int = 100_000, noise: Optional[float] = None
) -> Estimate:
    """The mean-field q_s: fresh stuck configurations that slip after a p-redraw."""

def stick_fraction_sweep(
    points: Sequence[Params],
    *,
    seed: int,
    steps: int = 200_000,
    burn_in: Optional[int] = None,
    batch: Optional[int] = None,
    law: Optional[Law] = None,
    wall: Optional[Wall] = None,
    noise: Optional[Noise] = None,
    threads: Optional[int] = None,
    stepping: SteppingChoice = "auto",
) -> Tuple[F64, F64]:
    """(values, errors) of ``stick_fraction`` at each point, in parallel."""

def p_s_sweep(
    points: Sequence[Params], *, seed: int, samples: int = 100_000, threads: Optional[int] = None
) -> Tuple[F64, F64]:
    """(values, errors) of ``p_s`` at each point, in parallel."""

def q_s_sweep(
    points: Sequence[Params], *, seed: int, samples: int = 100_000, threads: Optional[int] = None
) -> Tuple[F64, F64]:
    """(values, errors) of ``q_s`` at each point's own noise, in parallel."""

def alpha_c_sweep(
    points: Sequence[Params],
    *,
    target_error: float = 0.001,
    law: Optional[Law] = None,
    wall: Optional[Wall] = None,
    noise: Optional[Noise] = None,
    time_budget: Optional[float] = None,
    seed: int = 0,
    stepping: SteppingChoice = "auto",
    bracket: Tuple[float, float] = (0.0, 1.0),
    points_per_round: int = 4,
    max_rounds: int = 8,
    threads: Optional[int] = None,
) -> Tuple[F64, F64]:
    """(values, errors) of ``alpha_c`` at each point, in parallel: point ``j`` is
    ``alpha_c(points[j], seed=point_seed(seed, j), ...)`` (``"auto"`` stepping per point)."""

def point_seed(seed: int, index: int) -> int:
    """The seed a sweep with base ``seed`` gives its point ``index``."""

def threads() -> int:
    """The number of threads sweeps use by default."""

def _rust_run_seconds(params: Params, seed: int, steps: int) -> float:
    """Bench helper: seconds of the plain Rust loop for ``steps`` steps."""
