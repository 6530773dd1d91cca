"""Fixtures for the OAT-method tests; ground-truth helpers live in oat_method_helpers.py."""

from __future__ import annotations

import pytest
from oat_method_helpers import CAMERA

from oat_teleop.types import CameraIntrinsics


@pytest.fixture
def camera() -> CameraIntrinsics:
    return CAMERA
