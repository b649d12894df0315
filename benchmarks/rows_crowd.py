"""Rows on crowds (issue 21): the project against IR-SIM's robots and a DWA on the same replayed crowds.

One row per scenario of :mod:`benchmarks.crowd` (``scenes/crowds/``, then the held-out crowds of
``scenes/crowds/heldout/``): ours = the best ``predict``
mode's success rate; baseline = the best peer's. The goal (issue 21): ≥ 90% success and at least as
often as every peer, at ≤ 2× IR-SIM's CPU per simulated second. The full table (every controller,
every metric) is in ``extra`` and printed after the rows (``python -m benchmarks --only crowd``).
"""

from __future__ import annotations

from benchmarks.harness import Row, Stat, not_available

#: The result of the last crowd run (the table printed by ``__main__``).
LAST: dict = {}


def _row(name: str):
    def row_crowd(quick: bool) -> Row:
        from benchmarks import crowd, irsim_peer

        sc = next(s for s in crowd.SCENARIOS + crowd.HELDOUT if s.name == name)
        row = Row(f"crowd: {sc.label}", "ours, best predict mode (success)", "best peer (success)",
                  "≥ 90% success, ≥ every peer, CPU ≤ 2× IR-SIM's", unit="%")
        if quick:  # 20 trials × 6 controllers do not fit a quick run; tests/benchmarks/test_crowd.py runs one trial
            return not_available(row, "full mode only (python -m benchmarks --only crowd)")
        reason = irsim_peer.available()
        res = crowd.run_benchmark((sc,), irsim=reason is None)[name]
        LAST[name] = res
        ctrl = res["controllers"]
        ours = {k: v for k, v in ctrl.items() if k.startswith("ours")}
        peers = {k: v for k, v in ctrl.items() if not k.startswith("ours")}
        best_name = max(ours, key=lambda k: (ours[k]["success_rate"], -(ours[k]["cpu_per_sim_second"] or 0)))
        best = ours[best_name]
        peer_name = max(peers, key=lambda k: peers[k]["success_rate"]) if peers else None
        row.ours_stat = Stat(100 * best["success_rate"], 100 * best["success_rate"], 100 * best["success_rate"], 1)
        if peer_name is not None:  # shown as text: a 0% peer has no ratio
            row.baseline = f"best peer, {peer_name}: {100 * peers[peer_name]['success_rate']:.0f}% success"
        irsim_cpu = [v["cpu_per_sim_second"] for k, v in peers.items() if k.startswith("IR-SIM")
                     and v["cpu_per_sim_second"]]
        cpu_ok = bool(irsim_cpu) and (best["cpu_per_sim_second"] or 0) <= 2 * max(irsim_cpu)
        row.met = bool(best["success_rate"] >= 0.9 and all(best["success_rate"] >= v["success_rate"]
                                                           for v in peers.values()) and cpu_ok)
        row.detail = (f"{best_name}; {res['trials']} trials; CPU {1e3 * (best['cpu_per_sim_second'] or 0):.1f} ms "
                      f"per simulated s vs IR-SIM {', '.join(f'{1e3 * c:.1f}' for c in irsim_cpu) or '-'} ms")
        row.extra = res
        if reason is not None:
            row.detail += f"; IR-SIM not available ({reason})"
        if not ctrl:
            return not_available(row, "no controller ran")
        return row

    row_crowd.row_name = f"crowd {name}"
    row_crowd.row_goal = "≥ 90% success, ≥ every peer"
    return row_crowd


ROWS = [_row(n) for n in ("fig4", "streams", "circle", "heldout fig4", "heldout streams", "heldout circle")]
