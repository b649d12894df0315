"""Study files: TOML → a validated :class:`Study` (the scenes × parameter sets to sweep).

A study file names its scenes (a seeded ``[family]`` of random rooms, or ``[scenes] files`` globs),
the start grid each scene is swept over (``[sweep]``), scene values fixed for every scene
(``[set]``) and scene values to vary (``[vary]``: the study runs their cartesian product). Keys of
``[set]`` and ``[vary]`` are the dotted scene keys of ``ispace-viz run --set`` (``field.q``,
``controller.law``, ``obstacle.0.axes``), applied with the same machinery and validated by the
scene loader; ``[vary]`` may also vary the family itself (``family.zones``, ``family.axes``,
``family.gap``, ``family.room``). Every problem is one :class:`~ispace_viz.scene.SceneError` line
naming the study file and the key.
"""

from __future__ import annotations

import difflib
import glob
import itertools
import os
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ispace_viz.scene import SceneError, _is_num, name_and_description, read_source

#: Allowed keys of each table of a study file.
STUDY_SCHEMA: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "family", "scenes", "sweep", "set", "vary"),
    "family": ("count", "seed", "room", "zones", "axes", "gap"),
    "scenes": ("files",),
    "sweep": ("grid", "headings"),
}
#: Family keys ``[vary]`` may vary (as ``family.KEY``).
FAMILY_VARIABLE = ("zones", "axes", "gap", "room")
MAX_SCENES = 100_000
MAX_ZONES = 50


@dataclass(frozen=True)
class Study:
    """A parsed study file.

    Attributes:
        name: the study's name (default: the file's stem).
        source: the file it came from (error messages name it).
        family: the ``[family]`` table as given (validated), or None.
        files: the scene files matched by ``[scenes] files`` (sorted, de-duplicated), or ().
        grid, headings: the start grid of every sweep (N×N cells × K headings).
        fixed: ``[set]`` as (dotted key, value) pairs, applied to every scene.
        vary: ``[vary]`` as (dotted key, values) pairs, in file order.
        description: free text.
    """

    name: str
    source: str
    family: dict | None
    files: tuple[str, ...]
    grid: int
    headings: int
    fixed: tuple[tuple[str, Any], ...]
    vary: tuple[tuple[str, tuple[Any, ...]], ...]
    description: str = ""

    def parameter_sets(self) -> list[dict[str, Any]]:
        """The cartesian product of ``[vary]`` (the first key varies slowest); [{}] without it."""
        keys = [k for k, _ in self.vary]
        return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in self.vary))]


def _flatten(table: dict, prefix: str = "") -> list[tuple[str, Any]]:
    """``{"field": {"q": v}}`` (unquoted dotted keys in TOML) → [("field.q", v)]; quoted keys stay."""
    out: list[tuple[str, Any]] = []
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.extend(_flatten(v, key + "."))
        else:
            out.append((key, v))
    return out


class _StudyChecker:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, msg: str) -> SceneError:
        return SceneError(self.source, key, msg)

    def keys(self, table: dict, kind: str) -> None:
        allowed = STUDY_SCHEMA[kind]
        for k in table:
            if k not in allowed:
                hint = difflib.get_close_matches(k, allowed, n=1)
                extra = f" (did you mean '{hint[0]}'?)" if hint else f" (allowed: {', '.join(allowed)})"
                raise self.fail(f"{kind}.{k}" if kind else k, f"unknown key{extra}")

    def table(self, data: dict, key: str) -> dict | None:
        if key not in data:
            return None
        v = data[key]
        if not isinstance(v, dict):
            raise self.fail(key, "must be a table")
        if key in STUDY_SCHEMA:
            self.keys(v, key)
        return v

    def integer(self, t: dict, key: str, path: str, default: int | None, lo: int, hi: int) -> int:
        if key not in t and default is not None:
            return default
        if key not in t:
            raise self.fail(f"{path}.{key}", "missing required key")
        v = t[key]
        if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
            raise self.fail(f"{path}.{key}", f"must be an integer in {lo}..{hi} (got {v!r})")
        return v


def check_family_value(ck: _StudyChecker, key: str, value: Any, where: str) -> Any:
    """Validate one family value (``room``, ``zones``, ``axes``, ``gap``); returns it normalised."""
    if key == "room":
        if not (isinstance(value, list) and len(value) == 2 and all(_is_num(x) and x > 0 for x in value)):
            raise ck.fail(where, f"must be two positive numbers [width, depth] in m (got {value!r})")
        return (float(value[0]), float(value[1]))
    if key == "zones":
        pair = [value, value] if isinstance(value, int) and not isinstance(value, bool) else value
        ok = (isinstance(pair, list) and len(pair) == 2
              and all(isinstance(x, int) and not isinstance(x, bool) for x in pair))
        if not ok or not 0 <= pair[0] <= pair[1] <= MAX_ZONES:
            raise ck.fail(where, f"must be an integer or [min, max] integers with 0 ≤ min ≤ max ≤ {MAX_ZONES} "
                                 f"(got {value!r})")
        return (int(pair[0]), int(pair[1]))
    if key == "axes":
        ok = isinstance(value, list) and len(value) == 2 and all(_is_num(x) and x > 0 for x in value)
        if not ok or value[0] > value[1] or value[0] < 1e-3:
            raise ck.fail(where, f"must be [min, max] semi-axes in m with 0.001 ≤ min ≤ max (got {value!r})")
        return (float(value[0]), float(value[1]))
    if key == "gap":
        if not _is_num(value) or value < 0:
            raise ck.fail(where, f"must be a number ≥ 0, m (got {value!r})")
        return float(value)
    raise ck.fail(where, f"is not a family key that can vary (one of: {', '.join(FAMILY_VARIABLE)})")


def _family(ck: _StudyChecker, t: dict) -> dict:
    out: dict[str, Any] = {"count": ck.integer(t, "count", "family", None, 1, MAX_SCENES),
                           "seed": ck.integer(t, "seed", "family", 0, 0, 2**63 - 1)}
    for key in ("room", "zones"):
        if key not in t:
            raise ck.fail(f"family.{key}", "missing required key")
    for key in ("room", "zones", "axes", "gap"):
        if key in t:
            out[key] = check_family_value(ck, key, t[key], f"family.{key}")
    return out


def _display_path(path: str) -> str:
    """The path relative to the working directory when it lies below it (shorter error lines)."""
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def _files(ck: _StudyChecker, t: dict, base: Path) -> tuple[str, ...]:
    pats = t.get("files")
    if not isinstance(pats, list) or not pats or not all(isinstance(p, str) and p for p in pats):
        raise ck.fail("scenes.files", "must be a non-empty list of file names or glob patterns")
    found: list[str] = []
    for i, pat in enumerate(pats):
        full = pat if Path(pat).is_absolute() else str(base / pat)
        hits = sorted(glob.glob(full, recursive=True))
        if not hits:
            raise ck.fail(f"scenes.files[{i}]", f"'{pat}' matches no file (relative to {base})")
        found.extend(h for h in (_display_path(h) for h in hits) if h not in found)
    return tuple(found)


def parse_study(data: dict, source: str, base: Path, default_name: str = "study") -> Study:
    """Validate a study's raw TOML tables (scene values are checked later, scene by scene)."""
    ck = _StudyChecker(source)
    ck.keys(data, "")
    name, desc = name_and_description(ck.fail, data, default_name)
    fam_t, files_t = ck.table(data, "family"), ck.table(data, "scenes")
    if fam_t is not None and files_t is not None:
        raise ck.fail("scenes", "give either [family] or [scenes], not both")
    if fam_t is None and files_t is None:
        raise ck.fail("family", "missing: give a [family] of random scenes or [scenes] files = [...]")
    family = _family(ck, fam_t) if fam_t is not None else None
    files = _files(ck, files_t, base) if files_t is not None else ()
    sweep_t = ck.table(data, "sweep") or {}
    grid = ck.integer(sweep_t, "grid", "sweep", 10, 1, 2000)
    headings = ck.integer(sweep_t, "headings", "sweep", 4, 1, 360)
    fixed = tuple(_flatten(ck.table(data, "set") or {}))
    for key, _ in fixed:
        if key.startswith("family."):
            raise ck.fail(f"set.{key}", "set family values in [family]")
    vary: list[tuple[str, tuple[Any, ...]]] = []
    for key, values in _flatten(ck.table(data, "vary") or {}):
        where = f"vary.{key}"
        if not isinstance(values, list) or not values:
            raise ck.fail(where, "must be a non-empty list of values")
        if key.startswith("family."):
            if family is None:
                raise ck.fail(where, "family values can vary only in a study with a [family]")
            for v in values:
                check_family_value(ck, key.removeprefix("family."), v, where)
        vary.append((key, tuple(values)))
    return Study(name=name, source=source, family=family, files=files, grid=grid, headings=headings,
                 fixed=fixed, vary=tuple(vary), description=desc)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (scene files and scene values are checked when the scenes
    are built, :func:`ispace_viz.study.scenes.study_tasks`)."""
    p = Path(path)
    return loads_study(read_source(p), str(path), base=p.parent, default_name=p.stem)


def loads_study(text: str, source: str, base: Path | None = None, default_name: str = "study") -> Study:
    """Validate a study given as TOML text; ``[scenes]`` globs are relative to ``base``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(source, "", f"not valid TOML ({e})") from None
    return parse_study(data, source, base if base is not None else Path("."), default_name)


def with_vary(study: Study, vary: dict[str, list[Any]]) -> Study:
    """The study with its ``[vary]`` replaced (tests and benchmarks size studies this way)."""
    return replace(study, vary=tuple((k, tuple(v)) for k, v in vary.items()))
