"""The speed benchmark: `python benchmarks/bench.py [--quick] [--no-studies] [--json FILE]`.

The same as `rrr-pin bench`; the harness lives in `rrr_pin.cli.bench` so the CLI can run it.
"""

import sys

from rrr_pin.cli.bench import main

if __name__ == "__main__":
    sys.exit(main())
