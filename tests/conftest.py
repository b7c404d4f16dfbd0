"""Shared fixtures.

Conformance tests ask for ``conformance``: the folder of third-party test
material.  Without it they skip with a reason -- except under CI=true, where
a missing folder is a failure, so CI can never pass by skipping them.
"""

from __future__ import annotations

import os

import pytest

from emu.conformance_data import conformance_dir


@pytest.fixture(scope="session")
def conformance():
    path = conformance_dir()
    if path is None:
        reason = (
            "conformance material not found: expected ../shared/conformance "
            "beside the project, or a folder named by MM5_CONFORMANCE"
        )
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(reason + " (CI=true: this is a failure, not a skip)")
        pytest.skip(reason)
    return path
