"""Shared test helpers.

Tests that need a system component (Chromium, avr-gcc, simavr, ...) call
`require(component_available, reason)`: on a user's machine without the component the test is
skipped with the reason; with RRR_PIN_REQUIRE_ALL=1 (set by .ci/run) the skip becomes a failure,
so CI can never pass by skipping.
"""

import os

import pytest

REQUIRE_ALL = os.environ.get("RRR_PIN_REQUIRE_ALL") == "1"


def require(available: bool, reason: str) -> None:
    """Skip the calling test with `reason` unless `available`; fail instead under CI."""
    if available:
        return
    if REQUIRE_ALL:
        pytest.fail(f"RRR_PIN_REQUIRE_ALL=1 but {reason}")
    pytest.skip(reason)
