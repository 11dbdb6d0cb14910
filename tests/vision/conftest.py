"""Shared fixtures for the vision tests."""

import pytest

from armlab.vision.apriltags import TagDetector


@pytest.fixture(scope="session")
def tag_detector():
    """One detector for the session (building one for tagStandard41h12 costs ~0.1 s and ~160 MB)."""
    return TagDetector()
