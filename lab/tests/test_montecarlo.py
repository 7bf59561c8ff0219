"""Monte-Carlo runner: plans, parallel runs that match serial ones, the summary table."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from rovnav.errors import ConfigError
from rovnav_lab import montecarlo as mc
from rovnav_lab.lab_cli import main

REPO = Path(__file__).resolve().parents[2]
SQUARE = str(REPO / "examples" / "missions" / "thesis-square.toml")


def test_plan_file_adds_conditions_and_variants(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text('[conditions.fast]\ncurrent_east_m_s = 0.3\n'
                    '[variants.ilos]\ngains = { guidance = "ilos" }\n')
    conditions, variants = mc.load_plan(plan)
    assert conditions["fast"].sim == {"current_east_m_s": 0.3}
    assert variants["ilos"].gains == {"guidance": "ilos"} and variants["ilos"].estimator == {}
    plan.write_text('[variants.bad]\nestimater = { q = 1 }\n')
    with pytest.raises(ConfigError, match="estimater"):
        mc.load_plan(plan)
    plan.write_text('conditions = 3\n')
    with pytest.raises(ConfigError, match="table"):
        mc.load_plan(plan)


def test_summary_means_over_seeds_and_leaves_missing_metrics_blank():
    rows = [{"mission": "m", "condition": "calm", "variant": "a", "seed": s, "mission_complete": s == 0,
             "final_position_error_m": float(s + 1)} for s in range(4)]
    (line,) = mc.summarize(rows, ("mission_complete", "final_position_error_m", "nees_mean"))
    assert line["runs"] == 4 and line["mission_complete"] == 0.25
    assert line["final_position_error_m"] == 2.5 and math.isnan(line["nees_mean"])
    table = mc.markdown_table([line], ("final_position_error_m", "nees_mean"))
    assert table.splitlines()[2] == "| m | calm | a | 4 | 2.5 |  |"


@pytest.mark.slow
def test_parallel_runs_equal_serial_runs_and_conditions_differ():
    jobs = [mc.Job(SQUARE, mc.BUILTIN_CONDITIONS[c], mc.BUILTIN_VARIANTS["thesis"], seed, 40.0)
            for c in ("calm", "current") for seed in (0, 1)]
    parallel = mc.run_all(jobs, workers=2)
    assert [r["condition"] for r in parallel] == ["calm", "calm", "current", "current"]
    assert parallel[1] == mc.run_job(jobs[1])  # a worker process gives the same, seeded row
    calm, current = parallel[0], parallel[2]
    # the current pushes the vehicle off its dead-reckoned track: the true error grows
    assert current["final_position_error_m"] > calm["final_position_error_m"] + 1.0


def test_cli_refuses_unknown_names(tmp_path, capsys):
    assert main(["montecarlo", SQUARE, "--conditions", "storm", "--out", str(tmp_path)]) == 2
    assert "unknown condition(s) storm" in capsys.readouterr().err
    assert main(["montecarlo", SQUARE, "--seeds", "0", "--out", str(tmp_path)]) == 2
