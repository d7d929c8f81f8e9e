"""Shared test fixtures: where the seed's Psionic jeep lives, hypothesis profiles, Python's collector put back."""
from __future__ import annotations

import gc
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

REPO = Path(__file__).resolve().parent.parent
#: The seed's original jeep, beside the project; never committed (credit: Psionic).
PSIONIC_DIR = Path(os.environ.get("TWEENLAB_PSIONIC_DIR", REPO.parent / "shared" / "assets" / "psionic-jeep"))
PSIONIC_MS3D = PSIONIC_DIR / "jeep1.ms3d"

# CI runs the suite twice (once with NUMBA_BOUNDSCHECK=1): keep example counts modest and
# deadlines off, since the first call of a numba function includes its compilation.
# CI derandomizes, so that a submission's verdict does not depend on the examples drawn that day; a
# developer's run (the default profile) keeps drawing new ones, and keeps the failures it finds.
settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


@pytest.fixture
def collector_restored():
    """Python's garbage collector on or off after the test as it was before, and nothing left frozen (for tests that
    turn it off or freeze objects, as the command line's start does)."""
    was_enabled = gc.isenabled()
    yield
    gc.unfreeze()
    (gc.enable if was_enabled else gc.disable)()


@pytest.fixture(scope="session")
def psionic_jeep_path() -> Path:
    """Path of the shared Psionic jeep, or a skip with the reason when it is absent."""
    if not PSIONIC_MS3D.is_file():
        pytest.skip(f"the seed's Psionic jeep is not at {PSIONIC_MS3D} (it lives in ../shared/assets, never in the repo)")
    return PSIONIC_MS3D


@pytest.fixture(scope="module")
def browser():
    """A headless Chromium (Playwright ``Browser``) for the report pages' tests (tests/test_html_*.py), closed after the
    module; without Playwright or Chromium a skip with the reason, or a failure under CI (``browser_required``)."""
    from tweenlab.html.browser import browser_missing, browser_required, launch

    reason = browser_missing()
    if reason:
        if browser_required():
            pytest.fail(f"CI must run the browser tests: {reason}")
        pytest.skip(reason)
    with launch() as chromium:
        yield chromium
