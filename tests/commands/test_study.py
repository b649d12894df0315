"""``ispace-viz study``: the same rows in process, on the embedded cluster and on an external one."""

from __future__ import annotations

import csv
import importlib.util
import json

import pytest

from ispace_viz.scene import SceneError
from ispace_viz.study.output import check_out, write_rows
from tests.conftest import ROOT, run_cli
from tests.study.cluster import external_cluster
from tests.study.tiny import tiny_study

STUDY = tiny_study("tiny_cli", count=2, seed=5, duration_s=12.0)
#: The three-scheduler study: two shipped scenes whose passages stall at δ = 0 (Fig 8), so the rows
#: carry the boundary-layer claim as well as the scheduler equality (a random two-room family is too
#: small a sample for the claim: with walls it gave equal shares).
STUDY_SCENES = f"""
name = "tiny_cli"
[scenes]
files = ["{ROOT / 'scenes' / 'two_ellipses_passage.toml'}", "{ROOT / 'scenes' / 'cluttered_room.toml'}"]
[sweep]
grid = 4
headings = 1
[set]
"sim.duration" = 25.0
[vary]
"field.boundary_layer" = [0.0, 0.3]
"""
ROW_FIELDS = {"params", "scenes", "starts", "reached_share", "entered_share", "left_room_share", "timeout_share",
              "time_to_goal_median", "detour_median", "detour_max", "min_clearance"}


def _strict(text: str) -> dict:
    def reject(c):
        raise ValueError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=reject)


def _csv(path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_same_rows_in_process_embedded_cluster_and_external_cluster(tmp_path):
    study = tmp_path / "tiny.toml"
    study.write_text(STUDY_SCENES, encoding="utf-8")
    local = run_cli("study", str(study), "--scheduler", "local", "--json", "--out", str(tmp_path / "local.csv"),
                    "--plot", str(tmp_path / "study.png"))
    assert local.returncode == 0, local.stderr
    s = _strict(local.stdout)  # stdout is exactly one strict JSON object
    assert set(s) == {"study", "engine", "workers", "scenes", "tasks", "seconds", "rows"}
    assert (s["study"], s["engine"], s["workers"], s["scenes"], s["tasks"]) == ("tiny_cli", "in-process", 1, 2, 4)
    assert [r["params"] for r in s["rows"]] == [{"field.boundary_layer": 0.0}, {"field.boundary_layer": 0.3}]
    assert all(set(r) == ROW_FIELDS and r["scenes"] == 2 and r["starts"] > 0 for r in s["rows"])
    hard, layer = s["rows"]
    assert layer["reached_share"] > hard["reached_share"]  # the boundary layer ends the stalls (Fig 8)
    assert hard["timeout_share"] > layer["timeout_share"]
    assert (tmp_path / "study.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "100.0%  4/4 tasks" in local.stderr  # progress on stderr (plain lines: not a terminal)

    # the embedded LocalCluster, human-readable table: the same rows (compared through the CSV)
    emb = run_cli("study", str(study), "--workers", "2", "--out", str(tmp_path / "emb.csv"))
    assert emb.returncode == 0, emb.stderr
    assert "dask LocalCluster, 2 worker(s)" in emb.stdout and "\nboundary_layer   scenes" in emb.stdout  # 2-line head
    assert f"{100 * layer['reached_share']:.1f}%" in emb.stdout
    assert _csv(tmp_path / "emb.csv") == _csv(tmp_path / "local.csv")
    rows = _csv(tmp_path / "local.csv")
    assert list(rows[0]) == ["field.boundary_layer", "scenes", "starts", "reached_share", "entered_share",
                             "left_room_share", "timeout_share", "time_to_goal_median", "detour_median", "detour_max",
                             "min_clearance"]
    assert float(rows[1]["reached_share"]) == layer["reached_share"]

    with external_cluster(2) as cluster:
        ext = run_cli("study", str(study), "--scheduler", cluster.address, "--json", "--quiet")
    assert all(p.returncode is not None for p in cluster.processes)  # scheduler and workers stopped
    assert ext.returncode == 0, ext.stderr
    e = _strict(ext.stdout)
    assert e["engine"] == f"dask {cluster.address}" and e["workers"] == 2
    assert e["rows"] == s["rows"]


@pytest.mark.parametrize(("args", "key"), [
    (["--scheduler", "somewhere"], "--scheduler: somewhere: must be 'local' or a scheduler address"),
    (["--scheduler", "local", "--workers", "3"], "--workers: 3: needs a Dask scheduler"),
    (["--workers", "0"], "--workers: 0: must be an integer in 1..1024"),
    (["--out", "rows.txt"], "--out: rows.txt: must end in .csv or .parquet"),
    (["--plot", "fig.xyz"], "--plot: fig.xyz: unknown figure format"),
])
@pytest.mark.slow
def test_bad_arguments_one_line_exit_2(tmp_path, args, key):
    study = tmp_path / "tiny.toml"
    study.write_text(STUDY, encoding="utf-8")
    r = run_cli("study", str(study), *args, cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and key in r.stderr, r.stderr


@pytest.mark.slow
def test_bad_study_file_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(STUDY.replace('"field.boundary_layer" = [0.0, 0.3]', '"field.boundary_layer" = [0.0, -0.3]'),
                   encoding="utf-8")
    r = run_cli("study", str(bad))
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == f"error: {bad}: vary.field.boundary_layer: must be ≥ 0 (got -0.3) (in family scene 0)\n"
    r = run_cli("study", str(tmp_path / "missing.toml"))
    assert r.returncode == 2 and r.stderr == f"error: {tmp_path / 'missing.toml'}: no such file\n"


def test_parquet_needs_pyarrow(tmp_path):
    rows = [{"params": {"controller.law": "paper", "obstacle.0.axes": [1.0, 0.5]}, "scenes": 1, "starts": 4,
             "reached_share": 0.5, "entered_share": 0.0, "left_room_share": 0.25, "timeout_share": 0.25,
             "time_to_goal_median": None, "min_clearance": 0.1}]
    path = str(tmp_path / "rows.parquet")
    if importlib.util.find_spec("pyarrow") is None:
        with pytest.raises(SceneError, match="needs pyarrow"):
            check_out(path)
        return
    check_out(path)
    write_rows(path, rows)
    import pyarrow.parquet as pq

    got = pq.read_table(path).to_pylist()
    assert got[0]["controller.law"] == "paper" and got[0]["obstacle.0.axes"] == "[1.0, 0.5]"
    assert got[0]["time_to_goal_median"] is None and got[0]["left_room_share"] == 0.25
