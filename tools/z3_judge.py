#!/usr/bin/env python3
"""z3 as an outside judge of the verifier's decided questions.

    python3 tools/z3_judge.py DIR [DIR ...]

Every .smt2 file under the directories (as `hybrid-robot verify --smtlib`
writes them) carries the verifier's answer in `(set-info :status sat|unsat)`;
z3 decides the file's assertions again and the two answers are compared.
Prints `N files, A agree, M disagree` and then each disagreeing file with
both answers. Exit 1 on a disagreement, on `unknown` from z3 where the
verifier answered, on a file without a status or that z3 cannot read, and
on no file at all; 0 otherwise.

Needs the `z3` module (`pip install z3-solver`); it is not a dependency of
the build, only of this judge.
"""

import os
import re
import sys

STATUS = re.compile(r"^\(set-info :status (sat|unsat|unknown)\)", re.MULTILINE)


def files_under(dirs):
    for d in dirs:
        if os.path.isfile(d):
            yield d
            continue
        for root, _, names in os.walk(d):
            for name in sorted(names):
                if name.endswith(".smt2"):
                    yield os.path.join(root, name)


def main(argv):
    if len(argv) < 2:
        print("usage: z3_judge.py DIR [DIR ...]", file=sys.stderr)
        return 2
    try:
        import z3
    except ImportError:
        print("z3_judge: the z3 module is missing (pip install z3-solver)", file=sys.stderr)
        return 2
    total = agree = 0
    bad = []
    for path in sorted(files_under(argv[1:])):
        total += 1
        with open(path, encoding="utf-8") as f:
            m = STATUS.search(f.read())
        if not m:
            bad.append((path, "no :status", "-"))
            continue
        claimed = m.group(1)
        try:
            solver = z3.Solver()
            solver.add(z3.parse_smt2_file(path))
            got = str(solver.check())
        except z3.Z3Exception as e:
            bad.append((path, claimed, f"z3 cannot read it: {e}"))
            continue
        if got == claimed:
            agree += 1
        else:
            bad.append((path, claimed, got))
    print(f"{total} files, {agree} agree, {len(bad)} disagree")
    for path, claimed, got in bad:
        print(f"disagree: {path}: verify {claimed}, z3 {got}")
    if total == 0:
        print("z3_judge: no .smt2 file found", file=sys.stderr)
        return 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
