"""The report's figures, checked through the data they plot (the CSV beside each PNG), never pixels."""

from __future__ import annotations

import json
import platform
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from harness.core.stats import bootstrap_band, probability_of_improvement, probability_of_improvement_ci
from harness.reporting.figures import line_style
from harness.reporting.report import report
from harness.reporting.versions import cpu_text

HEADER = "episode,timesteps,score,reward,loss,accuracy,q_value,epsilon,wall_s\n"


def write_run(runs: Path, name: str, seed: int, config: dict, test_mean: float, scores: list[int]) -> None:
    run_dir = runs / name / f"seed-{seed}"
    run_dir.mkdir(parents=True)
    (run_dir / "config.yaml").write_text(json.dumps({"name": name, **config}))
    (run_dir / "status").write_text("done\n")
    test = {"mean": test_mean, "scores": [int(test_mean)] * 4, "episodes": 4}
    (run_dir / "test.json").write_text(json.dumps(test))
    rows, steps = [], 0
    value_based = config["method"] != "ppo"  # PPO leaves loss, accuracy and epsilon empty
    for episode, score in enumerate(scores, start=1):
        steps += score
        dqn = f"{1000.0 / episode},0.5,3.0,0.5" if value_based else ",,3.0,"
        rows.append(f"{episode},{steps},{score},{score - 101},{dqn},{episode * 0.1}\n")
    (run_dir / "episodes.csv").write_text(HEADER + "".join(rows))
    if config["method"] == "ppo":
        lines = [f"{i},{i * 400},{-0.01 * i},{50.0 / i},1.0,0.01,5,80,{i}\n" for i in range(1, 6)]
        header = "epoch,timesteps,policy_loss,value_loss,value,approx_kl,actor_iterations,"
        header += "critic_iterations,wall_s\n"
        (run_dir / "epochs.csv").write_text(header + "".join(lines))


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("figures")
    runs = root / "runs"
    paper = {"method": "dqn", "group": "paper", "paper_score": 100.0}
    tuned = {"method": "ddqn", "group": "tuned", "paper_score": None, "baselines": ["a-paper"]}
    ppo = {"method": "ppo", "group": "paper", "paper_score": 500.0}
    for seed, (mean_a, mean_b) in enumerate(((300.0, 500.0), (500.0, 500.0), (100.0, 400.0))):
        write_run(runs, "a-paper", seed, paper, mean_a, [10, 0 if seed else 490, 20, 500, 30])
        write_run(runs, "b-tuned", seed, tuned, mean_b, [50, 120, 300, 500])
        write_run(runs, "p-ppo", seed, ppo, 500.0, [20, 40, 80, 160, 500])
    report(runs, root / "results")
    return root / "results"


def figure_data(results: Path, name: str) -> pd.DataFrame:
    return pd.read_csv(results / "figures" / f"{name}.csv")


def test_score_bands_stay_in_range_and_the_paper_line_is_the_papers_score(results):
    score = figure_data(results, "score")
    bands = score[score["series"] == "score"].dropna(subset=["low"])
    assert len(bands) > 10
    assert (bands["low"] >= 0).all() and (bands["high"] <= 500).all()
    assert (bands["low"] <= bands["mean"] + 1e-9).all() and (bands["mean"] <= bands["high"] + 1e-9).all()
    paper = score[score["series"] == "paper"].set_index("experiment")["mean"]
    assert paper.to_dict() == {"a-paper": 100.0, "p-ppo": 500.0}


def test_ppo_loss_panel_shows_policy_and_value_losses(results):
    loss = figure_data(results, "loss")
    ppo = loss[loss["experiment"] == "p-ppo"]
    assert set(ppo["series"]) == {"policy_loss", "value_loss"}
    assert ppo[ppo["series"] == "value_loss"]["mean"].tolist() == pytest.approx(
        [50.0 / i for i in range(1, 6)]
    )


def test_overlays_group_the_families_on_both_axes(results):
    overlay = figure_data(results, "overlay_curves")
    families = {series.split("|")[0] for series in overlay["series"]}
    assert families == {"DQN family", "tuned rows", "PPO family"}
    axes = {series.split("|")[1] for series in overlay["series"]}
    assert axes == {"timesteps", "wall_s"}
    bands = overlay[overlay["series"].str.endswith("training score")].dropna(subset=["low"])
    assert (bands["low"] >= 0).all() and (bands["high"] <= 500).all()
    papers = overlay[overlay["series"].str.endswith("paper")]
    assert set(papers["experiment"]) == {"a-paper", "p-ppo"} and set(papers["mean"]) == {100.0, 500.0}


def test_aggregate_plot_has_means_iqms_and_the_probability_of_improvement(results):
    aggregate = figure_data(results, "aggregate").set_index(["experiment", "series"])
    assert aggregate.loc[("a-paper", "mean"), "mean"] == pytest.approx(300.0)
    assert aggregate.loc[("a-paper", "paper"), "mean"] == 100.0
    # b-tuned [500, 500, 400] against a-paper [300, 500, 100]: 6 of 9 pairs better, 2 ties at half
    assert aggregate.loc[("b-tuned", "P(> a-paper)"), "mean"] == pytest.approx(7.0 / 9)


def test_probability_of_improvement_by_hand():
    x, y = np.array([500.0, 500.0, 400.0]), np.array([300.0, 500.0, 100.0])
    # pairs: 500 beats 300 and 100 and ties 500 (twice: 2.5 each); 400 beats 300 and 100 (2)
    assert probability_of_improvement(x, y) == pytest.approx(7.0 / 9)
    assert probability_of_improvement(y, x) == pytest.approx(2.0 / 9)
    low, high = probability_of_improvement_ci(x, y)
    assert 0.0 <= low <= 7.0 / 9 <= high <= 1.0
    assert probability_of_improvement(np.array([1.0]), np.array([1.0])) == 0.5


def test_bootstrap_band_is_clipped_and_skips_seeds_that_ended():
    curves = np.array([[0.0, 0.0, np.nan], [400.0, 500.0, 500.0]])
    mean, low, high = bootstrap_band(curves, 0.0, 500.0)
    assert mean.tolist() == [200.0, 250.0, 500.0]
    assert (low >= 0).all() and (high <= 500).all() and high[2] == low[2] == 500.0


def test_every_line_style_is_distinct_for_forty_experiments():
    styles = [(s["color"], s["linestyle"]) for s in map(line_style, range(40))]
    assert len(set(styles)) == 40


def test_results_text_comes_from_the_data(results):
    markdown = (results / "RESULTS.md").read_text()
    assert "each run's 4 greedy test episodes (3 seeds an experiment" in markdown
    assert "100 greedy" not in markdown
    for name in ("overlay_curves", "aggregate", "performance_profile", "score", "loss"):
        assert f"![{name}.png](figures/{name}.png)" in markdown
        assert (results / "figures" / f"{name}.png").stat().st_size > 5000


def test_tuned_table_sets_each_tuned_row_beside_its_faithful_and_zoo_rows(tmp_path):
    runs = tmp_path / "runs"
    paper = {"method": "ddqn", "group": "paper", "paper_score": 500.0}
    tuned = {"method": "ddqn", "group": "tuned", "paper_score": None, "baselines": ["a-paper", "z-zoo"]}
    zoo = {"method": "sb3-dqn", "group": "zoo", "paper_score": None}
    for seed, (mean_a, mean_b) in enumerate(((300.0, 500.0), (500.0, 480.0), (100.0, 400.0))):
        write_run(runs, "a-paper", seed, paper, mean_a, [10, 20, 500])
        write_run(runs, "b-tuned", seed, tuned, mean_b, [50, 500][: 1 + (seed > 0)])  # 1, 2, 2 episodes
        write_run(runs, "z-zoo", seed, zoo, 450.0, [20, 40, 80, 160, 500])  # 5 episodes: 0.5 s
    report(runs, tmp_path / "results")
    markdown = (tmp_path / "results" / "RESULTS.md").read_text()
    rows = [line for line in markdown.splitlines() if line.startswith("| b-tuned |")]
    assert len(rows) == 2  # the main table's row and the tuned table's
    cells = [cell.strip() for cell in rows[1].strip("|").split("|")]
    assert cells[1] == "500.00"  # the faithful row's paper score
    assert cells[2].startswith("a-paper 300.0 [") and cells[3].startswith("b-tuned 460.0 [")
    assert cells[5] == "2/3"  # 500 and 480 reach gymnasium's 475; 400 does not
    assert cells[7].startswith("z-zoo 450.0 [")
    # median wall: b-tuned runs end at 0.1, 0.2, 0.2 s; z-zoo's at 0.5 s each
    assert cells[8] == "0 / 0" and cells[9] == "0.40"


def test_versions_name_the_cpu_from_cpuinfo_or_the_platform(tmp_path):
    """versions.txt's cpu line: episodes depend on the processor."""
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text(
        "processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) Platinum 8488C\n"
        "flags\t\t: fpu amx_tile\n\nprocessor\t: 1\nvendor_id\t: GenuineIntel\n"
        "model name\t: Intel(R) Xeon(R) Platinum 8488C\n"
    )
    assert cpu_text(cpuinfo) == "Intel(R) Xeon(R) Platinum 8488C (GenuineIntel)"
    assert cpu_text(tmp_path / "missing") == (platform.processor() or "unknown")
