"""What the app tests share: a renderer made wrong on purpose."""

from __future__ import annotations

import pytest
from doubles import Brightened


@pytest.fixture
def brightened():
    """Brightened, the class: ``brightened(renderer)`` wraps one."""
    return Brightened
