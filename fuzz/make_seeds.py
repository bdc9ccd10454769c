#!/usr/bin/env python3
"""Writes the hand-written seed inputs of the fuzz targets (docs/FUZZING.md).

The scenario seeds are the shipped scenarios plus edge cases; the command and model seeds are
byte strings in the encoding of fuzz/fuzz_input.hpp. After a fuzzing run the corpus is the
merge (-merge=1) of these seeds and what the fuzzer found, so this only matters for a fresh
start: `fuzz/make_seeds.py OUTDIR` writes OUTDIR/<target>/seed-*.
"""
import math
import pathlib
import shutil
import struct
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent

# Tags of FuzzInput::number().
ZERO, NEG_ZERO, NAN, NEG_NAN, INF, NEG_INF, DMAX, NEG_DMAX = range(8)
DMIN, DENORM, E300, NEG_E300, E_300, E150, NEG_E150, EPS = range(8, 16)


def num(v):
    """Tag of a multiple of 1/8 in [-8, 8), or eight raw bytes."""
    t = v * 8 + 128
    if float(t).is_integer() and 16 <= t < 240:
        return bytes([int(t)])
    return bytes([240]) + struct.pack("<d", v)


def u32(v):
    return struct.pack("<I", v)


def command_seeds():
    # n-1, periodic, u_min, u_max, bend_limit, sweeps index, then (length tag, n numbers)...
    def seed(n, periodic, lo, hi, lb, sweeps, commands):
        out = bytes([n - 1, periodic]) + lo + hi + lb + bytes([sweeps])
        for c in commands:
            if isinstance(c, bytes):
                out += c  # hand-made length tag and entries
            else:
                out += bytes([0]) + b"".join(num(x) if not isinstance(x, bytes) else x for x in c)
        return out

    cs1 = (num(-1), num(1), num(2))
    cs2 = (num(-10), num(10), num(10))
    yield "cs1-feasible", seed(5, 1, *cs1, 0, [[0.5, 0.25, 0, -0.25, -0.5]])
    yield "cs1-clip", seed(5, 1, *cs1, 0, [[3, -3, 3, -3, 3]])
    yield "cs1-bending-flat", seed(6, 0, *cs1, 0, [[1, -1, 1, -1, 1, -1], [0.9, -0.9, 0.9, -0.9, 0.9, -0.9]])
    yield "cs2-alternating", seed(6, 1, *cs2, 6, [[10, -10, 10, -10, 10, -10]])
    yield "one-sweep-fallback", seed(8, 1, *cs1, 1, [[1, -1, 1, -1, 1, -1, 1, -1]] * 3)
    yield "nan-inf", seed(4, 1, *cs1, 0, [[bytes([NAN]), 0, 0, 0], [0, bytes([INF]), 0, 0], [0, 0, 0, bytes([NEG_INF])]])
    yield "huge-entries", seed(5, 1, *cs1, 0, [[bytes([DMAX]), bytes([NEG_DMAX]), bytes([E300]), bytes([DENORM]), 0]])
    yield "wrong-length", seed(3, 1, *cs1, 0, [bytes([224 + 5]) + num(0) * 5, bytes([224]), [0.5, 0.5, 0.5]])
    yield "n1-n2", seed(1, 1, *cs1, 0, [[7]]) + b""
    yield "n2", seed(2, 0, *cs1, 0, [[7, -7]])
    yield "zero-bend", seed(7, 1, num(-1), num(1), num(0), 0, [[0.5, 0, 0.5, 0, 0.5, 0, 0.5]])
    yield "point-box", seed(4, 1, num(0.5), num(0.5), num(0), 0, [[1, 2, 3, 4]])
    yield "huge-limits", seed(5, 1, bytes([NEG_DMAX]), bytes([DMAX]), num(1), 0, [[bytes([DMAX]), bytes([NEG_DMAX]), bytes([DMAX]), 0, 0]])
    yield "inf-limits", seed(5, 1, bytes([NEG_INF]), bytes([INF]), bytes([INF]), 0, [[1, 2, 3, 4, 5]])
    yield "bad-cs", seed(3, 1, num(1), num(-1), num(2), 0, [[0, 0, 0]])
    yield "nan-cs", seed(3, 1, bytes([NAN]), num(1), num(2), 0, [[0, 0, 0]])


def model_seeds():
    # plant_n-2, cs, periodic, version, structure, n tag, then per sequence (length tag, values),
    # confident (length tag, bytes), u, v, tau, theta, noise_variance, y bytes.
    EXACT = 128  # length tag: exactly the expected length

    def seq(values, tag=EXACT):
        return bytes([tag]) + b"".join(num(v) if not isinstance(v, bytes) else v for v in values)

    def seed(plant_n, structure, n_tag, params, cov, gains, radius, conf, u, v, tau, theta, nv,
             extra=b"", cs=0, periodic=1):
        out = bytes([plant_n - 2, cs, periodic, 1, structure]) + n_tag
        out += seq(params) + seq(cov) + seq(gains) + seq(radius)
        out += bytes([EXACT]) + bytes(conf)
        out += seq(u) + seq(v) + tau + theta + nv + extra
        return out + bytes([128 + 16 * (i % 3) for i in range(plant_n)])

    same = bytes([0])  # n tag < 128: the plant's n
    # The paper's 5x5 circulant: c = (1, 0.9, 0.7), gains 4.2, 0.42, -0.02.
    yield "paper-5x5", seed(5, 0, same, [1, 0.875, 0.75], [0.125, 0, 0, 0, 0.125, 0, 0, 0, 0.125],
                            [4.25, 0.375, -0.125], [0.375, 0.25, 0.25], [1, 1, 0], [], [],
                            num(1), num(1), num(0.125), cs=0)
    yield "paper-5x5-cs2", seed(5, 0, same, [1, 0.875, 0.75], [], [4.25, 0.375, -0.125],
                                [0.375, 0.25, 0.25], [1, 1, 0], [], [], num(1), num(1), num(0),
                                cs=1)
    eye3 = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    yield "general-3", seed(3, 2, same, [1, 0.5, 0.25], [], [2, 1, 0.5], [0.25, 0.25, 0.25],
                            [1, 1, 1], eye3, eye3, num(2), num(0.5), num(0.0625), periodic=0)
    yield "toeplitz-4", seed(4, 1, same, [1, 0.5], [], [2, 1.5, 1, 0.5], [0, 0, 0, 0],
                             [1, 1, 1, 1], [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
                             [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], num(1), num(0),
                             num(0))
    yield "negative-tau", seed(5, 0, same, [1], [], [1, 1, 1], [0, 0, 0], [1, 1, 1], [], [],
                               num(-1), num(1), num(0))
    yield "nan-gain", seed(5, 0, same, [1], [], [bytes([NAN]), 1, 1], [0, 0, 0], [1, 1, 1], [], [],
                           num(1), num(1), num(0))
    yield "inf-theta", seed(5, 0, same, [1], [], [1, 1, 1], [0, 0, 0], [1, 1, 1], [], [],
                            num(1), bytes([INF]), num(0))
    yield "mismatched-n", seed(6, 0, bytes([128 + 4]), [1], [], [1, 1, 1], [0, 0, 0], [1, 1, 1],
                               [], [], num(1), num(1), num(0))
    yield "unknown-structure", seed(5, 3, same, [1], [], [1, 1, 1], [0, 0, 0], [1, 1, 1], [], [],
                                    num(1), num(1), num(0))
    yield "tiny-gains", seed(5, 0, same, [1], [], [bytes([E_300]), bytes([DENORM]), 1],
                             [0, 0, 0], [1, 1, 1], [], [], num(1), num(1), num(0))
    yield "huge-gains", seed(5, 0, same, [1], [], [bytes([E300]), bytes([DMAX]), 1],
                             [0, 0, 0], [1, 1, 1], [], [], num(1), num(1), num(0))
    # n = 65537: a sender computing n*n in 32 bits gets 131073; u of that length (the values past
    # the end of the input decode as zeros).
    yield "n-squared-wraps", bytes([3, 0, 1, 1, 2, 252]) + u32(65537) + bytes([0] * 5 + [EXACT])


BASE = """[scenario]
name = "s"
[plant]
n = 5
parameters = [1.0, 0.5]
[constraint_sets.CS-1]
u_min = -1.0
u_max = 1.0
bend_limit = 2.0
[controllers.svd]
[controllers.qpf]
beta = 1e-6
[controllers.loopshaping]
[[arms]]
name = "a"
controller = "svd"
constraint_set = "CS-1"
"""


def scenario_seeds():
    yield "minimal", BASE
    yield "n2", BASE.replace("n = 5", "n = 2").replace("[1.0, 0.5]", "[1.0]")
    yield "n-largest", BASE.replace("n = 5", "n = 2000")
    yield "n-too-big", BASE.replace("n = 5", "n = 100001")
    yield "matrix-file", BASE.replace("n = 5", 'n = 3\nstructure = "general"\nmatrix_file = "/dev/zero"')
    yield "matrix-inline", BASE.replace("n = 5", 'n = 3\nstructure = "general"\nmatrix = [[1.0, 0.5, 0.0], [0.5, 1.0, 0.5], [0.0, 0.5, 1.0]]').replace("parameters = [1.0, 0.5]\n", "")
    yield "n-int-overflow", BASE.replace("n = 5", "n = 9223372036854775807")
    yield "n-float", BASE.replace("n = 5", "n = 5.5")
    yield "toeplitz", BASE.replace("n = 5", 'n = 5\nstructure = "toeplitz"')
    yield "inf-nan", BASE.replace("u_max = 1.0", "u_max = inf").replace("bend_limit = 2.0", "bend_limit = nan")
    yield "swaps", BASE + '[[arms.swaps]]\nat = 1.5\nto = "qpf"\n[[arms.swaps]]\nat = 3.0\nto = "loopshaping"\n'
    yield "external", BASE + '[controllers.pi]\ncommand = "bin/pi"\nargs = ["-v", "x"]\nkp = 0.5\nstrength = 3\n'
    yield "given", BASE + '[identification]\nmode = "given"\nparameters = [1.0, 0.5]\ngain_radius = [0.1, 0.1, 0.1]\n'
    yield "bad-settings", BASE.replace("beta = 1e-6", "beta = -1\nunknown_key = true")
    yield "unknown-top", BASE + "[mystery]\nx = 1\n"
    yield "kind", BASE + '[controllers.other]\nkind = "qpf"\nbeta = 1.0\n'
    yield "disturbance", BASE + '[disturbance]\nkind = "flat-ar1"\nrho = 0.99\nsigma = 1e300\n'
    yield "run", BASE + "[run]\nduration = 1e308\nsettle_window = 0.5\nseed = 18446744073709551615\n"
    yield "paper", BASE + "[paper]\nsigma = { initial = 1.0 }\nmodel_gains = [1.0]\n[paper.design.svd]\nmu_total = 2.0\n"
    yield "nested-arrays", BASE.replace("[1.0, 0.5]", "[[[[[[[[1.0]]]]]]]]")
    yield "dotted-quoted-keys", BASE.replace("n = 5", '"n" = 5\nplant.x = 1')
    yield "unicode", BASE.replace('name = "s"', 'name = "\\u00e9\\U0001F600 \u00e9"')
    yield "not-toml", "[plant\nn = = 5\n\x00\xff"


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "tests/fuzz/corpus")
    for target, seeds in (("fuzz_command", command_seeds()), ("fuzz_model", model_seeds())):
        d = out / target
        d.mkdir(parents=True, exist_ok=True)
        for name, data in seeds:
            (d / f"seed-{name}").write_bytes(data)
    d = out / "fuzz_scenario"
    d.mkdir(parents=True, exist_ok=True)
    for f in sorted((ROOT / "scenarios").glob("*.toml")):
        shutil.copy(f, d / f"seed-{f.stem}.toml")
    for name, text in scenario_seeds():
        (d / f"seed-{name}.toml").write_bytes(text.encode("utf-8", "surrogateescape"))


if __name__ == "__main__":
    main()
