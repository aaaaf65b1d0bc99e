"""The lab graders' kill rate: each exercise's solution is mutated inside the lines a
student writes (shaderlab/lab/mutants.py: operator swaps, sign flips, dropped terms and
factors, swapped operands and arguments, constants off by one, normalize removed,
max/min, floor/ceil, dFdx/dFdy, a variable of the same type) and every mutant is graded on
the public and hidden scenes. A mutant whose image differs from the solution's beyond a
stage's tolerance at some judged pixel must score below 100; the kill rate is killed /
(killed + survived). Equivalent mutants (no judged pixel beyond the tolerance) are listed
with why with --list (survivors, and equivalents nobody has explained, always).

    python benchmarks/lab_mutants.py                       # every exercise, every mutant
    python benchmarks/lab_mutants.py transform --sample 40 # 40 mutants drawn at --seed
    python benchmarks/lab_mutants.py mipmap --list         # and each survivor and equivalent
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

from shaderlab.lab import EXERCISES, LabRenderer
from shaderlab.lab.mutants import EQUIVALENT, KILLED, STILLBORN, SURVIVED, run, why_equivalent
from shaderlab.lab.staff import hidden_scenes

SOLUTIONS = Path(__file__).resolve().parent.parent / "tests" / "lab" / "solutions"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("names", nargs="*", metavar="NAME", help="exercises (default: all)")
    parser.add_argument("--sample", type=int, default=None, help="mutants per exercise, drawn at --seed (default all)")
    parser.add_argument("--seed", type=int, default=0, help="the draw of --sample (default %(default)s)")
    parser.add_argument("--hidden", type=int, default=2024, help="the hidden scenes' seed (default %(default)s)")
    parser.add_argument("--list", action="store_true", help="print each survivor and equivalent mutant, with why")
    args = parser.parse_args()
    renderer = LabRenderer()
    print(f"driver: {renderer.info.renderer} ({renderer.info.backend}); hidden seed {args.hidden}")
    print(
        f"{'exercise':<10} {'mutants':>7} {'stillborn':>9} {'killed':>6} {'equiv.':>6} {'survived':>8}  kill rate   time"
    )
    totals = Counter()
    start_all = time.perf_counter()
    for name in args.names or EXERCISES.names():
        ex = EXERCISES[name]
        start = time.perf_counter()
        verdicts = run(
            ex,
            SOLUTIONS / f"{name}.glsl",
            ex.scenes() + hidden_scenes(ex, args.hidden),
            renderer=renderer,
            sample=args.sample,
            seed=args.seed,
        )
        n = Counter(v.kind for v in verdicts)
        totals.update(n)
        observable = n[KILLED] + n[SURVIVED]
        rate = f"{100 * n[KILLED] / observable:6.1f}%" if observable else "     -"
        print(
            f"{name:<10} {len(verdicts):>7} {n[STILLBORN]:>9} {n[KILLED]:>6} {n[EQUIVALENT]:>6} {n[SURVIVED]:>8}"
            f"  {rate}   {time.perf_counter() - start:5.1f} s",
            flush=True,
        )
        for v in verdicts:
            why = why_equivalent(name, v.mutant) if v.kind == EQUIVALENT else None
            if v.kind == SURVIVED or (v.kind == EQUIVALENT and (args.list or why is None)):
                reason = v.detail if v.kind == SURVIVED else f"{v.detail}: {why or 'UNEXPLAINED'}"
                print(f"    {v.kind}: {v.mutant.describe()}\n        {reason}")
    observable = totals[KILLED] + totals[SURVIVED]
    print(
        f"{'all':<10} {sum(totals.values()):>7} {totals[STILLBORN]:>9} {totals[KILLED]:>6} {totals[EQUIVALENT]:>6} "
        f"{totals[SURVIVED]:>8}  {100 * totals[KILLED] / max(observable, 1):6.1f}%   "
        f"{time.perf_counter() - start_all:5.1f} s"
    )
    renderer.release()


if __name__ == "__main__":
    main()
