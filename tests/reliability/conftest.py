"""Fixtures of the reliability tests; shared constants and helpers live in reliability_helpers."""

from __future__ import annotations

import pytest

from reliability_helpers import SHORT, TINY


@pytest.fixture(scope="session")
def tiny_config():
    import crash_env

    return crash_env.load_config(TINY, SHORT)
