"""The course graders' kill rate: each Python exercise's reference solution
(tests/lab/course/solutions/NAME.py) is mutated on its syntax tree
(shaderlab/lab/course/mutants.py: operators swapped, comparisons loosened or turned round,
and/or swapped, a minus or a `not` dropped, a term dropped, constants off by one, min/max,
floor/ceil, any/all) and every mutant is graded on the public and hidden cases. A mutant
whose answer the function's judge tells from the solution's on some case must score below
100; the kill rate is killed / (killed + survived). Equivalent mutants (no case tells them
apart) and survivors are listed with why with --list.

    python benchmarks/course_mutants.py                         # every exercise, every mutant
    python benchmarks/course_mutants.py lines --sample 30       # 30 mutants drawn at --seed
    python benchmarks/course_mutants.py zbuffer --list          # and each survivor and equivalent
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

from shaderlab.lab.course import COURSE
from shaderlab.lab.course.mutants import EQUIVALENT, KILLED, SURVIVED, run

SOLUTIONS = Path(__file__).resolve().parent.parent / "tests" / "lab" / "course" / "solutions"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("names", nargs="*", metavar="NAME", help="exercises (default: all)")
    parser.add_argument("--sample", type=int, default=None, help="mutants per exercise, drawn at --seed (default all)")
    parser.add_argument("--seed", type=int, default=0, help="the draw of --sample (default %(default)s)")
    parser.add_argument("--hidden", type=int, default=2024, help="the hidden cases' seed (default %(default)s)")
    parser.add_argument("--list", action="store_true", help="print each survivor and equivalent mutant, with why")
    args = parser.parse_args()
    print(f"hidden seed {args.hidden}; sample {args.sample or 'all'} at seed {args.seed}")
    print(f"{'exercise':<17} {'mutants':>7} {'killed':>6} {'equiv.':>6} {'survived':>8}  kill rate   time")
    totals = Counter()
    start_all = time.perf_counter()
    for name in args.names or COURSE.names():
        start = time.perf_counter()
        verdicts = run(COURSE[name], SOLUTIONS / f"{name}.py", args.hidden, args.sample, args.seed)
        n = Counter(v.kind for v in verdicts)
        totals.update(n)
        observable = n[KILLED] + n[SURVIVED]
        rate = f"{100 * n[KILLED] / observable:6.1f}%" if observable else "     -"
        print(
            f"{name:<17} {len(verdicts):>7} {n[KILLED]:>6} {n[EQUIVALENT]:>6} {n[SURVIVED]:>8}"
            f"  {rate}   {time.perf_counter() - start:5.1f} s",
            flush=True,
        )
        if args.list:
            for v in verdicts:
                if v.kind in (SURVIVED, EQUIVALENT):
                    print(f"    {v.kind}: {v.mutant.describe()}" + (f"\n        {v.detail}" if v.detail else ""))
    observable = totals[KILLED] + totals[SURVIVED]
    print(
        f"{'all':<17} {sum(totals.values()):>7} {totals[KILLED]:>6} {totals[EQUIVALENT]:>6} {totals[SURVIVED]:>8}"
        f"  {100 * totals[KILLED] / max(observable, 1):6.1f}%   {time.perf_counter() - start_all:5.1f} s"
    )


if __name__ == "__main__":
    main()
