#!/usr/bin/env python3
"""Ways to split a ladder's seeds into two disjoint groups of G seeds each,
the pairs of pools whose agreement `benches/convergence.sh` and
`benches/run_statistic.py` average.

    python3 benches/seed_splits.py N G MODE     (seeds 1…N; one split a line: `1 2 | 3 4`)

MODE:
- disjoint: 1…G against G+1…2G, and so on: independent pairs, no seed in two;
- all: every way to choose two disjoint groups (their mean is the level's
  agreement with less of the luck of which seeds met; 28, 210 and 35 pairs of
  eight seeds at G 1, 2 and 4);
- draw:K: K of those ways drawn at random (every one where there are no more
  than K), with a fixed seed, so that a ladder of 16 or more seeds need not
  pool every group (16 seeds: 450 450 ways at G 4).
"""
import itertools
import math
import random
import sys


def count(n, g):
    """How many ways to split n seeds into two disjoint groups of g."""
    return math.comb(n, g) * math.comb(n - g, g) // 2


def splits(seeds, g, mode):
    """The splits of `seeds` (ascending) into pairs of disjoint groups of `g`,
    each group ascending and the pair ordered by its first group."""
    seeds = sorted(seeds)
    if g < 1 or 2 * g > len(seeds):
        raise ValueError(f"{g} seeds a side of {len(seeds)}: give 1 to {len(seeds) // 2}")
    if mode == "disjoint":
        chunks = [tuple(seeds[i : i + g]) for i in range(0, len(seeds) - g + 1, g)]
        return [(chunks[i], chunks[i + 1]) for i in range(0, len(chunks) - 1, 2)]
    drawn_k = int(mode[5:]) if mode.startswith("draw:") and mode[5:].isdigit() else 0
    if mode == "all" or 0 < count(len(seeds), g) <= drawn_k:
        groups = list(itertools.combinations(seeds, g))
        return [(a, b) for a, b in itertools.combinations(groups, 2) if not set(a) & set(b)]
    if drawn_k > 0:
        rng = random.Random(1)
        drawn = set()
        while len(drawn) < drawn_k:
            pick = rng.sample(seeds, 2 * g)
            a, b = tuple(sorted(pick[:g])), tuple(sorted(pick[g:]))
            drawn.add((min(a, b), max(a, b)))
        return sorted(drawn)
    raise ValueError(f"splits {mode!r}: give disjoint, all or draw:K (K ≥ 1)")


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    try:
        for a, b in splits(range(1, int(sys.argv[1]) + 1), int(sys.argv[2]), sys.argv[3]):
            print(" ".join(map(str, a)), "|", " ".join(map(str, b)))
    except ValueError as e:
        sys.exit(str(e))


if __name__ == "__main__":
    main()
