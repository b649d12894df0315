"""A fault repeated every tick is logged once (with its traceback); a different fault is logged too."""

from __future__ import annotations

import logging

from ispace_viz.app.support.errors import ErrorOnce, one_line


def _raise(kind: int) -> BaseException:
    try:
        if kind == 0:
            1 / 0  # noqa: B018
        else:
            raise ValueError("bad dt")
    except Exception as e:
        return e
    raise AssertionError


def test_one_traceback_per_distinct_error(caplog):
    log = ErrorOnce(logging.getLogger("test.loop"), "simulation loop failed")
    with caplog.at_level(logging.ERROR):
        logged = [log.report(_raise(0)) for _ in range(1000)]
        assert log.report(_raise(1))
    assert logged[0] and not any(logged[1:])
    records = [r for r in caplog.records if r.name == "test.loop"]
    assert len(records) == 2 and records[0].exc_info is not None
    assert "ZeroDivisionError: division by zero" in records[0].getMessage()
    assert "×1000" in log.summary() and one_line(_raise(1)) == "ValueError: bad dt"
