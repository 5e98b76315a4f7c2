"""Speed of the control cycle against the Pinocchio calls it cannot avoid, and the run's real-time factor.

    python benchmarks/speed.py [--json benchmarks/results/speed.json]

Wall-clock figures: machine-dependent (docs/benchmarks.md names the machine). Same as
`nsmo bench --no-quality`.
"""

import sys

from nsmo.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--no-quality", *sys.argv[1:]]))
