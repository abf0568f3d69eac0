"""The same seed gives the Rust crate's numbers.

Every number below is copied from the pinned block of the Rust test
``tests/value_stability.rs`` (constants ``SEED``, ``STEPS``, ``PROCESS_*``,
``LATTICE_*`` and ``FIELD_*``); a deliberate re-pin there must be copied here too.
Bits are compared exactly, loads to 1e-13 relative, as the Rust test does.
"""

import struct

import arching

# tests/value_stability.rs: SEED, STEPS, PROCESS_K, PROCESS_T, PROCESS_RETURNS.
SEED = 12345
STEPS = 5000
PROCESS_K = 78
PROCESS_T = 2539
PROCESS_RETURNS = 39
# tests/value_stability.rs: PROCESS_Q, PROCESS_WALLS ((i, n, bits), (side, n, bits)).
PROCESS_Q = [
    (-30, 0, 0x3FDF_4F55_FCA0_0000),
    (0, 0, 0x3FD5_67B6_A060_0000),
    (30, 0, 0x3FE9_E05D_4650_0000),
    (7, 1, 0x3FD7_71C7_9420_0000),
]
LEFT, RIGHT = 0, 1
PROCESS_WALLS = [(LEFT, 0, 0x3FE4_5EEA_DDDE_047B), (RIGHT, 0, 0x3FDA_4487_779E_462E)]
# tests/value_stability.rs: LATTICE_SEED, LATTICE_Q, LATTICE_WALLS (L = 5, H = 8).
LATTICE_SEED = 7
LATTICE_Q = [
    (-5, 0, 0x3FC5_5748_9EC0_0000),
    (0, 0, 0x3FE2_C491_FF70_0000),
    (5, 0, 0x3FCE_5C83_C440_0000),
    (-2, 8, 0x3FED_71C0_5370_0000),
]
LATTICE_WALLS = [
    (LEFT, 0, 0x3FBF_3360_399E_DB78),
    (RIGHT, 0, 0x3FE0_41BD_86C6_2F97),
    (RIGHT, 8, 0x3FE9_6291_6FBB_57A5),
]
# tests/value_stability.rs: FIELD_LOADS, FIELD_WALL_LOADS, FIELD_WALLS,
# FIELD_FREE_SURFACE (F = 11, R_c = 0.5, alpha = 0.5, anchoring walls).
FIELD_LOADS = [
    (0, 1, 0x3FE5_1D27_52E0_0000),
    (-4, 3, 0x3FE4_55C3_DDE1_1005),
    (-3, 3, 0x3FF4_DE17_2916_8AB3),
    (-2, 4, 0x3FF1_BC18_3667_A3EC),
    (3, 8, 0),
    (-1, 4, 0x3FEF_F474_565B_7483),
]
FIELD_WALL_LOADS = [
    (LEFT, 0, 0x3FF0_0000_0000_0000),
    (RIGHT, 1, 0x3FE1_827F_BCF0_0000),
    (LEFT, 8, 0x3FF0_6543_7872_A108),
]
FIELD_WALLS = 0x4023_D4B3_F984_A292
FIELD_FREE_SURFACE = 0x3FF1_5A60_33DA_EB6F


def bits(x):
    return struct.unpack("<Q", struct.pack("<d", float(x)))[0]


def value(b):
    return struct.unpack("<d", struct.pack("<Q", b))[0]


def close(got, pinned):
    want = value(pinned)
    return abs(got - want) <= 1e-13 * abs(want)


def test_process_after_many_steps():
    process = arching.Process(arching.Params(), SEED)
    run = process.run(STEPS)
    assert (process.k, process.t) == (PROCESS_K, PROCESS_T)
    assert len(run.return_times) == PROCESS_RETURNS
    field = process.load_field()
    half_width = process.params.half_width
    for i, n, pinned in PROCESS_Q:
        assert bits(field.q[n, i + half_width]) == pinned, (i, n)
    for side, n, pinned in PROCESS_WALLS:
        assert bits(field.wall_numbers[n, side]) == pinned, (side, n)


def test_seeded_lattice_and_field():
    params = arching.Params(half_width=5, height=8, threshold=0.5, alpha=0.5)
    field = arching.load_field(params, LATTICE_SEED, force=11.0)
    for i, n, pinned in LATTICE_Q:
        assert bits(field.q[n, i + 5]) == pinned, (i, n)
    for side, n, pinned in LATTICE_WALLS:
        assert bits(field.wall_numbers[n, side]) == pinned, (side, n)
    for i, n, pinned in FIELD_LOADS:
        assert close(field.loads[n, i + 5], pinned), (i, n)
    for side, n, pinned in FIELD_WALL_LOADS:
        assert close(field.wall_loads[n, side], pinned), (side, n)
    assert close(field.walls, FIELD_WALLS)
    assert close(field.free_surface, FIELD_FREE_SURFACE)
