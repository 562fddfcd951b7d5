"""Shared command-line behaviour: bad input is one line on stderr and exit code 2."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

from mrt_mujoco.errors import ScenarioError

EXIT_DELIVERED = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


@contextmanager
def fail_on_bad_input() -> Iterator[None]:
    """Turn a :class:`ScenarioError` into one line on stderr and ``SystemExit(2)``."""
    try:
        yield
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT) from None
