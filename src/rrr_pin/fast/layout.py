"""The law vector: the one array of gains a compiled control law reads, and its layout.

`rrr_pin.control` stores each controller's gains in this vector (the `Gain` descriptor) and
`kernels` reads it, both through the offsets below, so the two sides cannot disagree. The
kernels read these names as compile-time constants: numba's cache keys on `kernels.py`
alone, so after changing a value here touch `kernels.py` (or clear its `__pycache__`); the
fused-law tests, which compare the compiled laws with the numpy ones, catch a stale cache.

Pure constants, no numba: importing `rrr_pin.control` stays light.
"""

LAW_CTC, LAW_SMC, LAW_NN = 0, 1, 2
"""Codes of the compiled laws: computed torque (9), hybrid sliding mode (10)-(12), NN gain
tuning (13)-(20)."""

KP, KV = 0, 3
"""Every law vector starts with K_p (3) [1/s^2] and K_v (3) [1/s]."""

SMC_LAM, SMC_KS, SMC_PSI = 6, 9, 12
"""Hybrid SMC: lambda (3) [1/s], K_s (3) [rad/s^2], psi (3) [rad/s]."""

NN_MU_P, NN_MU_V, NN_YG, NN_SLOPE, NN_SCALE = 6, 7, 8, 9, 10
"""NN gain tuning: mu_p, mu_v, Y_g, the sigmoid's slope factor at the origin (Z = slope x
Y_g x), and the update scale (1, or the control period [s] when mu are rates)."""

LAW_SIZES = {LAW_CTC: 6, LAW_SMC: 15, LAW_NN: 11}
"""Length of the law vector of each law."""
