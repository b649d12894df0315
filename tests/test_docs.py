"""Every function, class, module and file that docs/maths.md and docs/architecture.md name exists.

A name in backticks is checked when it reads as code: a dotted path (``geometry.inside``), a
call (``build_field(ellipses, goal)``), a method (``.outline(n)``), a file (``core/field.py``) or
a bare identifier. Bare identifiers may also be data the docs quote: scene keys and tables,
controller laws, teacher names, scene file names.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import pkgutil
import re
import subprocess
import sys

import pytest

import ispace_viz
from tests.conftest import ROOT

DOCS = ("docs/maths.md", "docs/architecture.md")
IDENT = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


def _modules() -> dict[str, object]:
    mods = {name: importlib.import_module(name) for name in ("ispace_viz", "tests.conftest", "benchmarks.slider_timing",
                                                         "benchmarks.harness",
                                                         "tests.support.ws_client")}
    for info in pkgutil.walk_packages(ispace_viz.__path__, "ispace_viz."):
        if not info.name.endswith("__main__"):  # running it would parse pytest's argv
            mods[info.name] = importlib.import_module(info.name)
    return mods


MODULES = _modules()


def _defined_names() -> set[str]:
    """Every name the package defines: module attributes, class members and fields, ``self.x``."""
    names = {n.rsplit(".", 1)[-1] for n in MODULES}
    for mod in MODULES.values():
        for name, obj in vars(mod).items():
            names.add(name)
            if inspect.isclass(obj) and obj.__module__.startswith("ispace_viz"):
                names.update(dir(obj))
                if dataclasses.is_dataclass(obj):
                    names.update(f.name for f in dataclasses.fields(obj))
        tree = ast.parse(inspect.getsource(mod))
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "self":
                names.add(node.attr)
    return names


def _data_words() -> set[str]:
    from ispace_viz.core.control.law import LAWS
    from ispace_viz.learn.teachers import TEACHERS
    from ispace_viz.scene import SCHEMA

    words = {p.stem for p in (ROOT / "scenes").glob("*.toml")} | set(LAWS) | set(TEACHERS)
    for table, keys in SCHEMA.items():
        words.add(table)
        words.update(keys)
    return words


NAMES = _defined_names()
WORDS = _data_words()
FILES = [p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*") if ".git" not in p.parts]


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for mod_name, mod in MODULES.items():
        # "ispace_viz.core.field.navigation.build_field", "core.field.build_field", "field.build_field", "geometry.inside"
        short = mod_name.split(".")
        for k in range(len(short)):
            prefix = short[k:]
            if parts[:len(prefix)] == prefix:
                obj, rest = mod, parts[len(prefix):]
                break
        else:
            obj, rest = mod, parts  # a name of this module: "NavigationField.evaluate"
        try:
            for p in rest:
                if dataclasses.is_dataclass(obj) and p in {f.name for f in dataclasses.fields(obj)}:
                    obj = None
                    continue
                obj = getattr(obj, p)
            return True
        except AttributeError:
            continue
    return False


def code_names(text: str) -> list[str]:
    """The backticked tokens that read as code names (see the module docstring)."""
    out = []
    for raw in re.findall(r"`([^`\n]+)`", text):
        raw = raw.strip()
        head = re.match(r"[\w./<>…-]*", raw).group(0)
        rest = raw[len(head):]
        if rest and not rest.startswith("("):
            continue  # prose or a command line ("python -m …", "file: key: message")
        token = head.rstrip("/")
        if not token or any(c in token for c in "<>…") or token.startswith("-"):
            continue  # a placeholder or an option
        pieces = token.split("/") if token.startswith(".") else [token]  # ".x/.y/.phi"
        for piece in pieces:
            out.append(piece)
    return out


def missing(token: str) -> bool:
    if "/" in token or token.endswith((".py", ".md", ".toml")):
        return not any(f == token or f.endswith("/" + token) for f in FILES)
    name = token.lstrip(".")
    if not IDENT.match(name):
        return False  # not a code name (a formula, an option, a value)
    if "." not in name:
        return name not in NAMES and name not in WORDS
    return not _resolves(name)


@pytest.mark.parametrize("doc", DOCS)
def test_every_code_name_in_the_docs_exists(doc):
    names = code_names((ROOT / doc).read_text(encoding="utf-8"))
    assert len(names) > 15  # the parser found the names
    gone = sorted({t for t in names if missing(t)})
    assert not gone, f"{doc} names what is not in the package: {gone}"


def test_the_checker_catches_a_moved_function():
    assert missing("geometry.no_such_function") and missing("no_such_helper") and missing("core/nowhere.py")
    assert not missing("field.build_field") and not missing(".outline") and not missing("core/field/navigation.py")


#: Where "SPEC" (an internal file users do not have) may still appear, for now. The lead removes
#: these exclusions when he rewrites the core and edits docs/maths.md; nothing else may be added.
SPEC_EXCLUDED: tuple[str, ...] = ()


def _product_texts() -> list[str]:
    """What a user reads: README.md, docs/*.md, the package's code, the shipped scenes and studies."""
    paths = [ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "ispace_viz").rglob("*.py"),
             *(ROOT / "scenes").glob("*.toml"), *(ROOT / "studies").glob("*.toml")]
    rel = [p.relative_to(ROOT).as_posix() for p in paths]
    return sorted(r for r in rel if not r.startswith(SPEC_EXCLUDED))


def test_the_product_cites_its_own_docs_not_spec():
    """Every reference reads "docs/maths.md §Walls" (a heading of the product's own docs), never
    "SPEC §8"."""
    texts = _product_texts()
    assert "README.md" in texts and "ispace_viz/app/live/status.py" in texts and "ispace_viz/core/field/walls.py" in texts
    token = re.compile(r"\bSPEC\b")
    hits = [f"{rel}:{n}: {line.strip()}" for rel in texts
            for n, line in enumerate((ROOT / rel).read_text(encoding="utf-8").splitlines(), 1) if token.search(line)]
    assert not hits, "\n".join(hits)


def _headings(rel: str) -> list[str]:
    return [ln.lstrip("#").strip() for ln in (ROOT / rel).read_text(encoding="utf-8").splitlines() if ln.startswith("#")]


def test_the_cited_headings_exist():
    """Each "docs/maths.md §Heading" and "README §Heading" a product text cites starts a heading there."""
    cite = re.compile(r"(docs/maths\.md|README)\s+§([^,;:)(\n'\"]+)")
    heads = {"docs/maths.md": _headings("docs/maths.md"), "README": _headings("README.md")}
    found = 0
    for rel in _product_texts():
        text = " ".join((ROOT / rel).read_text(encoding="utf-8").split())
        for doc, head in cite.findall(text):
            head = head.strip().rstrip(".")
            found += 1
            assert any(h.startswith(head) for h in heads[doc]), (rel, doc, head)
    assert found > 40


@pytest.mark.slow
def test_the_readme_numbers_come_from_the_docs_command():
    """A sample of the README's generated blocks equals a fresh run (scripts/docs_numbers.py --check;
    timing lines aside): the `run` example, Compare's A/B lines, the Map's line and the Python API example."""
    res = subprocess.run([sys.executable, "scripts/docs_numbers.py", "--check", "--only", "run", "--only",
                          "compare-lines", "--only", "map-line", "--only", "python-api"], cwd=ROOT,
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout.count(": same") == 4


def _docs_numbers():
    import importlib.util

    if "docs_numbers" not in sys.modules:  # its dataclasses look their module up there
        spec = importlib.util.spec_from_file_location("docs_numbers", ROOT / "scripts" / "docs_numbers.py")
        sys.modules["docs_numbers"] = mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    return sys.modules["docs_numbers"]


def test_the_readme_python_api_example_is_the_code_the_docs_command_runs():
    dn = _docs_numbers()
    block = dn.blocks_in((ROOT / "README.md").read_text(encoding="utf-8"))["python-api"]
    code = block.split("```python\n", 1)[1].split("```", 1)[0]
    assert code == dn.API_EXAMPLE and "iv.run(" in code and "prints" in block


def test_the_benchmark_tables_are_the_recorded_runs():
    """README's and BENCHMARKS.md's benchmark tables are what scripts/bench_tables.py writes from
    docs/data/benchmarks_latest.json (a hand-edited or stale table fails; a changed row too)."""
    res = subprocess.run([sys.executable, "scripts/bench_tables.py", "--check"], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0 and "tables current" in res.stdout, res.stdout + res.stderr
    import json

    run = json.loads((ROOT / "docs/data/benchmarks_latest.json").read_text(encoding="utf-8"))
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    batch = next(r for r in run["rows"] if r["name"].startswith("batch rollouts"))
    assert f"| {batch['name']} |" in readme and run["machine"]["probe_ms_at_start"] > 0


#: Generated README blocks that state a wall-clock time (each must say on what machine, under what load).
TIMED_BLOCKS = ("run", "learn-time", "figures-time", "gui-learn", "fast-tier", "full-suite")


def test_every_generated_timing_states_the_machine_and_the_load():
    dn = _docs_numbers()
    blocks = dn.blocks_in((ROOT / "README.md").read_text(encoding="utf-8"))
    assert set(TIMED_BLOCKS) <= set(blocks) and set(TIMED_BLOCKS) <= {b.name for b in dn.BLOCKS}
    for name in TIMED_BLOCKS:
        assert "load average" in blocks[name] and re.search(r"\b\d+[-‑]core|\b\d+ cores", blocks[name]), name
    timed = dn._timed("-c", "print('ok')")
    note = timed.measured_on()
    assert timed.out == "ok\n" and "UTC on " in note and f"{__import__('os').cpu_count()} cores, " in note
    assert "load average" in note and dn.TIMING.search(note)  # --check never compares a timing note


def test_the_app_docs_have_the_glossary_the_gui_links_to():
    text = (ROOT / "docs" / "app.md").read_text(encoding="utf-8")
    assert "Glossary" in _headings("docs/app.md")
    glossary = text.split("## Glossary", 1)[1].split("\n## ", 1)[0]
    for symbol in ("σ", "β", "λ", "k₁", "δ", "ε", "θ₀", "q", "γ", "reaching time and its bound"):
        assert re.search(r"^- \*\*[^*]*" + re.escape(symbol), glossary, re.M), symbol
    assert "0.000 s" in glossary and "When it applies" in glossary
