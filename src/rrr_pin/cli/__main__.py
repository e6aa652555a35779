"""`python -m rrr_pin.cli`."""

from .main import main

raise SystemExit(main())
