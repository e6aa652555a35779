"""The compiled fast path (numba): kernels, the `Robot.terms` glue, the closed loop.

Private to the package: `rrr_pin.model.Robot` and `rrr_pin.sim.simulation` use it; it equals the
readable numpy path to rounding (docs/design.md says how that is kept true).
"""
