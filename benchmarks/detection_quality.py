"""Detection quality: sliding mode observer (paper preset, recommended) against the momentum observer.

    python benchmarks/detection_quality.py [--json benchmarks/results/bench.json]

Deterministic. Same as `nsmo bench` (which also measures speed).
"""

import sys

from nsmo.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
