"""A missing browser skips locally but fails when CI requires it (ISPACE_VIZ_REQUIRE_BROWSER=1)."""

from __future__ import annotations

import pytest

from tests.browser.conftest import _unavailable


def test_missing_browser_fails_when_required(monkeypatch):
    monkeypatch.setenv("ISPACE_VIZ_REQUIRE_BROWSER", "1")
    with pytest.raises(pytest.fail.Exception, match="required"):
        _unavailable("/usr/bin/chromium is missing")
    monkeypatch.delenv("ISPACE_VIZ_REQUIRE_BROWSER")
    with pytest.raises(pytest.skip.Exception):
        _unavailable("/usr/bin/chromium is missing")
