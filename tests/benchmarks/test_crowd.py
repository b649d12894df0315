"""The crowd benchmark's machinery on one trial per scenario (the full run: python -m benchmarks --only crowd)."""

from __future__ import annotations

import math

from benchmarks import crowd, irsim_peer


def test_every_controller_runs_one_replayed_trial_and_is_judged_alike():
    scs = tuple(s for s in crowd.SCENARIOS if s.name in ("fig4", "streams"))
    for sc in scs:
        assert len(sc.trials()) >= 10 and (crowd.CROWDS / sc.folder / "observe.csv").exists()
    res = crowd.run_benchmark(scs, trials=1, irsim=irsim_peer.available() is None)
    for sc in scs:
        block = res[sc.name]
        assert block["trials"] == 1
        names = list(block["controllers"])
        assert names[:3] == ["ours (predict none)", "ours (predict default)", "ours (predict habit)"]
        assert "DWA" in names
        for a in block["controllers"].values():
            assert 0 <= a["success_rate"] <= 1 and 0 <= a["discomfort_mean"] <= 1
            assert a["success_rate"] + a["collision_rate"] <= 1 + 1e-9  # a success has no collision
            assert math.isfinite(a["path_length_mean"]) and a["path_length_mean"] > 0
            assert a["cpu_per_sim_second"] is not None and a["cpu_per_sim_second"] > 0
    table = crowd.markdown_table(res)
    assert table.count("\n") == 1 + sum(len(res[s.name]["controllers"]) for s in scs)
    assert "nan" not in table.lower()


def test_the_replayed_walkers_follow_their_files_for_every_controller():
    sc = crowd.SCENARIOS[1]
    scene = sc.scene(sc.trials()[0])
    assert len(scene.walkers) == sc.walkers and all(w.scripted and not w.reactive for w in scene.walkers)
    assert scene.sim.dt == crowd.CONTROL_DT_S
    assert all(w.habit_track is not None for w in scene.walkers)  # the habits come from another recording
