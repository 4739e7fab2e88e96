"""A hand's loading against its fingers' single-finger loadings, in one run
(python benchmarks/bench_hand.py [repeats]).

The shipped two-finger differential glove (problems/hands/two-finger-differential.yaml, 200
steps): the CPU time of ``simulate_hand`` by tension and by stroke, against the two fingers'
single-finger loadings (``simulate``) at their own tensions, each the median of ``repeats`` warm
runs. The aim (issue 27): the hand's 200-step loading within 3x the two single-finger loadings.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tpsopt import simulate  # noqa: E402
from tpsopt.design.hand import hand_from_dict, load_hand  # noqa: E402
from tpsopt.design.schema import read_yaml  # noqa: E402
from tpsopt.solvers.hand import simulate_hand  # noqa: E402

HAND = ROOT / "problems" / "hands" / "two-finger-differential.yaml"


def cpu(fn) -> float:
    t = time.process_time()
    fn()
    return time.process_time() - t


def main(repeats: int = 7) -> None:
    hand = load_hand(HAND)
    fingers = [hand.finger_design(f) for f in hand.fingers]
    stroke = simulate_hand(hand).summary["actuators"]["motor"]["stroke_mm"]
    data = {**read_yaml(HAND, "hand"), "loading": {"control": "stroke", "stroke_mm": {"motor": 0.95 * stroke},
                                                   "steps": hand.steps}}
    by_stroke = hand_from_dict(data, folder=HAND.parent)
    for run in (lambda: [simulate(d) for d in fingers], lambda: simulate_hand(hand), lambda: simulate_hand(by_stroke)):
        run()  # warm: the layouts' functions built
    singles = statistics.median(cpu(lambda: [simulate(d) for d in fingers]) for _ in range(repeats)) * 1e3
    tension = statistics.median(cpu(lambda: simulate_hand(hand)) for _ in range(repeats)) * 1e3
    strokes = statistics.median(cpu(lambda: simulate_hand(by_stroke)) for _ in range(repeats)) * 1e3
    print(f"two single-finger loadings ({hand.steps} steps each): {singles:.0f} ms CPU")
    print(f"hand by tension: {tension:.0f} ms ({tension / singles:.2f}x); "
          f"hand by stroke (to 95% of its stroke at {hand.targets['motor']:g} N): {strokes:.0f} ms "
          f"({strokes / singles:.2f}x)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
