"""bench/: every benchmark runs and gives well-formed rows; run.py writes them as the issue's JSON.

The benchmarks run with ``smoke=True``: each measurement once, with tiny sizes. That checks the
code and the rows, not the numbers (bench/run.py makes those; docs/benchmarks.md records them).
"""

from __future__ import annotations

import importlib
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"
KEYS = ("name", "value", "unit", "peer", "peer_value", "ratio", "target", "met")
# fk_peers (forward kinematics against Pinocchio and MuJoCo) is left to its own tests: it has no smoke size.
SMOKED = ("command_path", "bus_overhead", "play_loop", "trajectory_check", "preview_fps", "sim_bus", "startup",
          "network", "pty_flush")


@pytest.fixture
def bench(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    return lambda name: importlib.import_module(name)


def check_row(r: dict) -> None:
    assert set(r) == {*KEYS, "note"}, r
    assert isinstance(r["name"], str) and r["name"]
    assert isinstance(r["unit"], str) and isinstance(r["note"], str)
    for key in ("value", "peer_value", "ratio"):
        assert r[key] is None or (isinstance(r[key], (int, float)) and math.isfinite(r[key])), (key, r)
    assert r["peer"] is None or isinstance(r["peer"], str)
    assert r["target"] is None or isinstance(r["target"], str)
    assert r["met"] in (None, True, False)
    if r["met"] is not None:
        assert r["target"], f"{r['name']}: met without a target"
    if r["met"] is False:
        assert r["note"], f"{r['name']}: a target not met must say why"
    if r["value"] is None:
        assert r["met"] is None and r["note"], f"{r['name']}: a row without a number must say why"
    if r["value"] is not None and r["peer_value"]:
        assert r["ratio"] == pytest.approx(r["value"] / r["peer_value"], rel=1e-3, abs=1e-6)
    else:
        assert r["ratio"] is None


@pytest.mark.parametrize("name", SMOKED)
def test_every_benchmark_gives_well_formed_rows(bench, name):
    rows = bench(name).rows(smoke=True)
    assert rows
    for r in rows:
        check_row(r)
    names = [r["name"] for r in rows]
    assert len(set(names)) == len(names), "row names are unique within a benchmark"


def test_run_lists_every_benchmark_with_rows(bench):
    run = bench("run")
    listed = {module for module, _ in run.BENCHES}
    with_rows = {p.stem for p in BENCH.glob("*.py") if re.search(r"^def rows\(", p.read_text(), re.M)}
    assert with_rows <= listed


def test_run_writes_the_rows_as_a_json_list(bench, tmp_path, capsys):
    out = tmp_path / "rows.json"
    markdown = tmp_path / "rows.md"
    argv = ["--smoke", "--only", "bus_overhead", "--json", str(out), "--markdown", str(markdown)]
    assert bench("run").main(argv) == 0
    rows = json.loads(out.read_text())
    assert isinstance(rows, list) and rows
    for r in rows:
        check_row(r)
    printed = capsys.readouterr().out
    assert "machine:" in printed and "ServoBus sync write + sync read, 3 servos" in printed
    assert "| ServoBus sync write + sync read, 3 servos |" in markdown.read_text()


def test_a_benchmark_that_cannot_run_gives_a_row_that_says_why(bench):
    rows = bench("run").run_bench("no_such_bench", "a missing benchmark", quick=True, smoke=True)
    assert len(rows) == 1
    check_row(rows[0])
    assert rows[0]["value"] is None and rows[0]["met"] is None and "no_such_bench" in rows[0]["note"]


def test_soak_accounts_for_every_dropped_reply(bench, tmp_path, capsys):
    """A tiny soak (a 0.25 s motion, about a second) with a fifth of the replies dropped: the
    lines and the JSON have their fields, and every drop is retried or reported."""
    out = tmp_path / "soak.json"
    argv = ["--smoke", "--minutes", "0.01", "--drop", "0.2", "--seed", "3", "--every", "0.2", "--json", str(out)]
    assert bench("soak").main(argv) == 0
    printed = capsys.readouterr().out
    numbers = json.loads(out.read_text())
    for field in ("ticks", "missed", "overruns", "replies", "injected", "retried", "reported", "faults", "late",
                  "timeouts", "retries", "rss_start_mb", "rss_mb", "rss_growth_mb", "ok", "verdict"):
        assert field in numbers, field
    assert numbers["ok"] and numbers["runs"] >= 1 and numbers["ticks"] > 0
    assert numbers["injected"] > 0 and numbers["injected"] == numbers["retried"] + numbers["reported"]
    assert numbers["unreported"] == numbers["unnoticed"] == numbers["late_unreported"] == 0
    assert numbers["faults"] == sum(numbers["reasons"].values())
    lines = printed.splitlines()
    header = next(i for i, text in enumerate(lines) if text.split()[:2] == ["min", "runs"])
    columns = set(lines[header].split())
    assert {"ticks", "missed", "overruns", "dropped", "retried", "reported", "faults", "RSS"} <= columns
    assert lines[header + 1].startswith("start") and any(text.startswith("end") for text in lines)
    assert lines[-1] == numbers["verdict"] and lines[-1].startswith("verdict: ok: ")


def test_soak_verdict_fails_on_a_swallowed_drop_or_growing_memory(bench):
    soak = bench("soak")
    fine = soak.Totals(runs=1, ticks=10, replies=10, injected=2, retried=1, reported=1, rss_start_mb=40, rss_mb=41)
    assert soak.verdict(fine)[0]
    swallowed = soak.Totals(**{**vars(fine), "reported": 0, "unreported": 1})
    ok, text = soak.verdict(swallowed)
    assert not ok and "injected 2 != retried 1 + reported 0" in text and "reported nothing" in text
    grown = soak.Totals(**{**vars(fine), "rss_mb": 45.5})
    ok, text = soak.verdict(grown)
    assert not ok and "RSS grew 5.5 MB" in text


def test_the_loop_sweep_runs_the_targets_own_rate_when_it_stops_below_it(bench, monkeypatch):
    """Two rungs below the target that fail on the host's stalls, with ticks that fit their
    period, do not decide the target: runs at its own rate do."""
    play_loop = bench("play_loop")
    from rigbridge.rig.rig import RunStats

    target = float(math.ceil(0.5 / play_loop.wire_s(3, play_loop.FASTEST, True) - 1e-9))  # 2565 Hz
    tried: list[float] = []

    def play(rig, name, motion, rate_hz, *, stages=False):
        tried.append(rate_hz)
        stalled = rate_hz in (2000.0, 2500.0)  # a stall each: the host's, the ticks fit
        return play_loop.Run(name, 3, play_loop.FASTEST, rate_hz, RunStats(ticks=100, overruns=int(stalled)),
                             np.full(100, 0.28e-3), 1.0, 0.0, 0, 0.0, True, 0, {})

    monkeypatch.setattr(play_loop, "play", play)
    runs = play_loop.sweep(None, "knee", None, (1000.0, 2000.0, 2500.0, 3000.0), refine=0, tries=3)
    assert target in tried and 3000.0 not in tried  # the rungs stopped at 2500, the target ran
    assert play_loop.best(runs).rate_hz == target
