#!/usr/bin/env python3
"""Random small model files, so that `verify --smtlib` asks varied questions.

    python3 tools/random_models.py SEED COUNT OUTDIR

Writes COUNT model files OUTDIR/random-SEED-NNN.toml (COUNT >= 1), the same
files for the same seed: 1-2 variables, 2-3 modes (sometimes one terminal),
linear guards over small integer, decimal and thirds-like constants (1/3 as
0.3333333333333333, the shortest form of the double), strict and non-strict
comparisons and equalities, invariants, affine resets `x := a*x + c`, and
affine flows. Only the verifier's questions matter here: the models need not
be sensible, only readable.
"""

import os
import random
import sys

NAMES = ["x", "y", "z"]
# Constants that make exact and float arithmetic part ways: integers,
# decimals that are dyadic and that are not, and thirds/sevenths as doubles.
CONSTANTS = [
    "0", "1", "2", "3", "5", "10", "0.5", "0.25", "1.5", "0.1", "0.2", "2.5",
    repr(1 / 3), repr(2 / 3), repr(1 / 7), repr(10 / 3),
]
CMPS = ["<=", "<", ">=", ">", "=="]


def const(rng, signed=True):
    c = rng.choice(CONSTANTS)
    if signed and c != "0" and rng.random() < 0.3:
        return "-" + c
    return c


def linear(rng, vars_):
    """A sum of 1-2 terms `c*x` over distinct variables."""
    k = rng.randint(1, min(2, len(vars_)))
    chosen = rng.sample(vars_, k)
    terms = []
    for v in chosen:
        c = rng.choice(["1", "1", "2", "3", "0.5", repr(1 / 3), "-1", "-2"])
        terms.append(v if c == "1" else f"-{v}" if c == "-1" else f"{c}*{v}")
    s = terms[0]
    for t in terms[1:]:
        s += f" - {t[1:]}" if t.startswith("-") else f" + {t}"
    return s


def comparison(rng, vars_):
    return f"{linear(rng, vars_)} {rng.choice(CMPS)} {const(rng)}"


def conjunction(rng, vars_, lo, hi):
    parts = [comparison(rng, vars_) for _ in range(rng.randint(lo, hi))]
    return " & ".join(parts)


def guard(rng, vars_):
    g = conjunction(rng, vars_, 1, 2)
    if rng.random() < 0.15:
        g = f"({g}) | ({conjunction(rng, vars_, 1, 1)})"
    if rng.random() < 0.1:
        g = f"!({g})"
    return g


def model(rng, seed, index):
    n_vars = rng.randint(1, 2)
    vars_ = NAMES[:n_vars]
    n_modes = rng.randint(2, 3)
    modes = [f"m{i}" for i in range(n_modes)]
    terminal = modes[-1] if rng.random() < 0.3 else None
    live = [m for m in modes if m != terminal]
    out = [
        f"# Random model {index} of seed {seed} (tools/random_models.py).",
        "",
        "[model]",
        f'name = "random-{seed}-{index:03}"',
        "variables = [" + ", ".join(f'"{v}"' for v in vars_) + "]",
        'ending = "forever"' if terminal is None else 'ending = "terminal"',
        "horizon = 5.0",
        "step = 0.01",
        "max_jumps = 20",
        "",
    ]
    for m in modes:
        out.append("[[mode]]")
        out.append(f'name = "{m}"')
        if m == terminal:
            out.append("terminal = true")
        else:
            flows = []
            for v in vars_:
                r = rng.random()
                if r < 0.5:
                    flows.append(f"{v}' = {const(rng)}")
                else:
                    flows.append(f"{v}' = {linear(rng, vars_)} + {const(rng, False)}")
            out.append("flow = [" + ", ".join(f'"{f}"' for f in flows) + "]")
            if rng.random() < 0.6:
                out.append(f'invariant = "{conjunction(rng, vars_, 1, 1)}"')
        out.append("")
    n_edges = rng.randint(n_modes - 1, n_modes + 1)
    for e in range(n_edges):
        src = rng.choice(live)
        dst = rng.choice(modes)
        out.append("[[edge]]")
        out.append(f'name = "e{e}"')
        out.append(f'from = "{src}"')
        out.append(f'to = "{dst}"')
        out.append(f'guard = "{guard(rng, vars_)}"')
        if rng.random() < 0.7:
            resets = []
            for v in rng.sample(vars_, rng.randint(1, n_vars)):
                a = rng.choice(["0", "1", "-1", "0.5", "-0.8", repr(1 / 3), "2"])
                c = const(rng)
                if a == "0":
                    resets.append(f"{v} := {c}")
                elif a == "1":
                    resets.append(f"{v} := {v} + {c}")
                else:
                    resets.append(f"{v} := {a}*{v} + {c}")
            out.append("reset = [" + ", ".join(f'"{r}"' for r in resets) + "]")
        out.append("")
    out.append("[[initial]]")
    out.append(f'modes = ["{live[0]}"]')
    out.append('set = "' + " & ".join(f"{v} == {const(rng)}" for v in vars_) + '"')
    out.append("")
    return "\n".join(out)


def main(argv):
    if len(argv) != 4:
        print("usage: random_models.py SEED COUNT OUTDIR", file=sys.stderr)
        return 2
    try:
        seed, count = int(argv[1]), int(argv[2])
    except ValueError:
        print("random_models.py: SEED and COUNT are integers", file=sys.stderr)
        return 2
    if count < 1:
        print("random_models.py: COUNT is at least 1", file=sys.stderr)
        return 2
    rng = random.Random(seed)
    os.makedirs(argv[3], exist_ok=True)
    for i in range(count):
        path = os.path.join(argv[3], f"random-{seed}-{i:03}.toml")
        tmp = path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(model(rng, seed, i))
        os.replace(tmp, path)
    print(f"{count} models written to {argv[3]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
