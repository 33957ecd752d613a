"""The report on a tiny synthetic results folder: cells, parse-back, figures, CLI."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from warehouse.cli import main
from warehouse.experiments import curves, paper_table, report, row_names, table

TINY = Path(__file__).parent / "data" / "results" / "tiny"
REPS = 1000


def _finals(layout: str, algo: str) -> list[float]:
    return [json.loads((d / "final.json").read_text())["pick_rate_final"]
            for d in sorted((TINY / layout / algo).glob("seed_*")) if (d / "final.json").exists()]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    rep = report.write_report([TINY], out, reps=REPS)
    return rep, out


def test_records_found_with_their_status():
    recs = report.load_results([TINY])
    assert len(recs) == 22
    by_status = {s: sum(r.status == s for r in recs) for s in ("done", "partial", "failed")}
    assert by_status == {"done": 21, "partial": 0, "failed": 1}
    failed = next(r for r in recs if r.status == "failed")
    assert (failed.layout, failed.algo, failed.seed, failed.score) == ("gtp_small", "snac", 0, None)
    assert "synthetic failure" in failed.error


def test_cells_are_means_over_seeds_of_final_pick_rates():
    rep = report.build_report([TINY], reps=REPS)
    t = rep.table
    assert t.algos == ["fm", "pdm", "cta", "iac", "hseac"]       # paper order; the failed SNAC run is out
    assert t.layouts == ["ptg_small", "gtp_small"]
    for (algo, layout), iv in t.cells.items():
        finals = _finals(layout, algo)
        assert iv.point == pytest.approx(np.mean(finals), rel=1e-12)
        assert iv.lo <= iv.point <= iv.hi and iv.n == 3
    assert t.cell("fm", "gtp_small") is None
    assert t.baselines == {"ptg_small": "fm", "gtp_small": "cta"}
    # Normalised aggregate: mean over layouts of (algo mean / best heuristic mean).
    agg = t.aggregates["hseac"]["norm_mean"]
    expect = np.mean([np.mean(_finals("ptg_small", "hseac")) / np.mean(_finals("ptg_small", "fm")),
                      np.mean(_finals("gtp_small", "hseac")) / np.mean(_finals("gtp_small", "cta"))])
    assert agg.point == pytest.approx(expect, rel=1e-12)
    assert t.aggregates["fm"]["norm_mean"].point == pytest.approx(1.0)


def test_written_table_parses_back_to_the_computed_cells(written):
    rep, out = written
    parsed = table.parse_markdown((out / "table.md").read_text())
    cells = json.loads((out / "table.json").read_text())["cells"]
    assert len(cells) == len(rep.table.cells) == 7
    for c in cells:
        mean, half = parsed[(row_names.algo_label(c["algo"]), row_names.layout_label(c["layout"]))]
        assert mean == pytest.approx(c["mean"], abs=0.051)
        assert half == pytest.approx(c["halfwidth"], abs=0.051)
    # report.md carries the same table, the gains and the failed run.
    md = (out / "report.md").read_text()
    assert table.parse_markdown(md) == parsed
    assert "Relative gains over the heuristics" in md and "vs FM" in md and "vs CTA" in md
    assert "failed: `gtp_small/snac/seed_0`" in md
    assert "![PTG learning curves](curves_ptg.png)" in md
    rows = (out / "table.csv").read_text().splitlines()
    assert rows[0].split(",")[:4] == ["algo", "layout", "mean", "lo"]


def test_figures_are_valid_png_and_svg(written):
    from PIL import Image

    _, out = written
    for para in ("ptg", "gtp"):
        png = out / f"curves_{para}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        with Image.open(png) as im:
            im.verify()
        with Image.open(png) as im:
            assert im.size[0] > 300 and im.size[1] > 200
        root = ET.parse(out / f"curves_{para}.svg").getroot()
        assert root.tag.endswith("svg")


def test_a_rebuilt_report_writes_the_same_figures_byte_for_byte(written, tmp_path):
    # matplotlib salts an SVG's element ids at random: every rebuild of the committed report rewrote both SVGs
    _, out = written
    report.write_report([TINY], tmp_path, reps=REPS)
    for name in ("curves_ptg.svg", "curves_gtp.svg", "curves_ptg.png", "curves_gtp.png"):
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name


def test_gains_against_the_heuristics(written):
    rep, _ = written
    g = next(g for g in rep.gains if (g.algo, g.baseline, g.layout) == ("hseac", "fm", "ptg_small"))
    expect = 100 * (np.mean(_finals("ptg_small", "hseac")) / np.mean(_finals("ptg_small", "fm")) - 1)
    assert g.percent.point == pytest.approx(expect, rel=1e-9)
    assert g.percent.lo <= g.percent.point <= g.percent.hi
    assert not any(g.algo in ("fm", "pdm", "cta") for g in rep.gains)


def test_partial_runs_only_on_request_and_flagged():
    rep = report.build_report([TINY], reps=REPS, include_partial=True)
    assert ("snac", "gtp_small") in rep.table.cells and ("snac", "gtp_small") in rep.table.partial
    assert "43." in table.to_markdown(rep.table) and "*" in table.to_markdown(rep.table)
    assert "unfinished" in table.to_terminal(rep.table)


def test_last_k_rescoring_uses_progress(tmp_path):
    rep = report.build_report([TINY], reps=100, last=5)
    rows = (TINY / "ptg_small/iac/seed_1/progress.csv").read_text().splitlines()[1:]
    last5 = np.mean([float(r.split(",")[2]) for r in rows[-5:]])
    rec = next(r for r in rep.records if (r.layout, r.algo, r.seed) == ("ptg_small", "iac", 1))
    assert rec.score == pytest.approx(last5)


def test_runs_without_spec_are_identified_by_path_and_duplicates_refused(tmp_path):
    run = tmp_path / "a" / "ptg_small" / "iac" / "seed_7"
    shutil.copytree(TINY / "ptg_small/iac/seed_0", run)
    (run / "spec.json").unlink()
    (run / "config.json").unlink()
    recs = report.load_results([tmp_path / "a"])
    assert [(r.layout, r.algo, r.seed, r.status) for r in recs] == [("ptg_small", "iac", 7, "done")]
    shutil.copytree(run, tmp_path / "b" / "x" / "ptg_small" / "iac" / "seed_7")
    with pytest.raises(ValueError, match="found twice") as err:
        report.load_results([tmp_path / "a", tmp_path / "b"])
    assert "episodes" in str(err.value) and "move the other out" in str(err.value)
    # An unfinished copy of a finished run (e.g. a retry in another folder) gives way to it.
    (tmp_path / "b" / "x" / "ptg_small" / "iac" / "seed_7" / "final.json").unlink()
    for order in ([tmp_path / "a", tmp_path / "b"], [tmp_path / "b", tmp_path / "a"]):
        recs = report.load_results(order)
        assert [(r.status, r.path) for r in recs] == [("done", run)]


def test_training_runs_join_their_layouts_column_whatever_their_folder_is_called(tmp_path):
    # train_learning.sh keeps runs in <layout>_lr<lr>/<algo>/seed_<s>; config.json names the layout.
    run = tmp_path / "learn" / "ptg_small_lr1e-3" / "iac" / "seed_9"
    shutil.copytree(TINY / "ptg_small/iac/seed_0", run)
    (run / "spec.json").unlink(missing_ok=True)
    config = json.loads((run / "config.json").read_text())
    config.update(layout="ptg/small", algo="iac", seed=9)
    (run / "config.json").write_text(json.dumps(config))
    recs = report.load_results([tmp_path / "learn"])
    assert [(r.layout, r.algo, r.seed) for r in recs] == [("ptg_small", "iac", 9)]


def test_runs_with_options_beyond_the_paper_get_their_own_rows(tmp_path):
    # The same algo with and without distance features must not pool into one cell.
    root = tmp_path / "results"
    shutil.copytree(TINY / "gtp_small" / "hseac", root / "gtp_small" / "hseac")
    for seed, flags in ((0, {"distance_features": True}),
                        (1, {"distance_features": True, "zone_distance_features": True})):
        run = root / "gtp_small" / "hseac" / f"seed_{seed}"
        config = json.loads((run / "config.json").read_text())
        (run / "config.json").write_text(json.dumps({**config, **flags}))
    recs = report.load_results([root])
    assert sorted((r.algo, r.seed) for r in recs) == [("hseac", 2), ("hseac+dist", 0), ("hseac+dist+zone", 1)]
    t = report.build_report([root], reps=REPS).table
    assert t.algos == ["hseac", "hseac+dist", "hseac+dist+zone"]
    assert t.cell("hseac+dist", "gtp_small").point == pytest.approx(_finals("gtp_small", "hseac")[0])
    assert row_names.algo_label("hseac+dist+zone") == "HSEAC +dist +zone"
    assert row_names.variant_of("iac", {"distance_features": True, "zone_distance_features": True}) == "iac+dist"
    assert row_names.variant_of("hiac", {"goal_noop": False, "distance_features": True}) == "hiac+dist+nowait"
    assert row_names.variant_of("hiac", {"goal_noop": True}) == row_names.variant_of("hiac", {}) == "hiac"
    assert row_names.variant_of("iac", {"goal_noop": False}) == "iac"   # flat learners have no goals
    assert row_names.variant_of("hseac", {"expert": "coordinated", "distance_features": True}) == "hseac+dist+fromCN"
    assert row_names.variant_of("hseac", {"time_limit_bootstrap": True}) == "hseac+tlb"
    assert row_names.variant_of("iac", {"time_limit_bootstrap": False}) == "iac"
    assert row_names.variant_of("hiac", {"manager_entropy_coef": 0.001}) == "hiac+ment0.001"
    assert row_names.variant_of("hiac", {"manager_entropy_coef": 0.01}) == "hiac"   # the default: the plain row
    assert row_names.variant_of("iac", {"manager_entropy_coef": 0.001}) == "iac"   # flat learners have no manager
    assert (row_names.variant_of("hseac", {"lookahead": "rollout:future_samples=16", "lookahead_prior": 40.0})
            == "hseac+lookahead(future_samples=16)+lprior40")   # planning as an input: never pooled with a learner
    assert (row_names.variant_of("hseac", {"lookahead": "rollout", "lookahead_prior": 2000.0})
            != row_names.variant_of("hseac", {"lookahead": "rollout", "lookahead_prior": 80.0}))   # nor two priors
    assert row_names.variant_of("hseac", {"lookahead": "", "lookahead_prior": 0.0}) == "hseac"
    assert row_names.variant_of("iac", {"expert": "rollout"}) == "iac+fromRollout"
    assert row_names.variant_of("iac", {"expert": "rollout:candidates=2,horizon_s=300"}) == "iac+fromRollout(candidates=2,horizon_s=300)"
    assert row_names.variant_of("hseac", {"expert": "rollout", "init_from": "runs/a/checkpoints/latest.pt"}) == "hseac+fromRollout+warm"
    assert row_names.variant_of("iac", {"expert": ""}) == "iac"
    assert row_names.variant_of("iac", {"worker_noop": False, "distance_features": True}) == "iac+dist+nowait"
    assert row_names.variant_of("hseac", {"distance_features": True, "distance_prior": 50.0, "zone_distance_features": True,
                                      "goal_noop": False}) == "hseac+dist+prior+zone+nowait"
    assert row_names.variant_of("iac", {"distance_features": True, "distance_prior": 0.0}) == "iac+dist"
    assert row_names.variant_of("iac", {"distance_features": True, "coordination_features": True, "coordination_prior": 50.0,
                                    "worker_noop": False}) == "iac+dist+coord+cprior+nowait"
    assert row_names.ordered({"hseac+dist", "fm", "iac", "iac+dist", "hseac"}, row_names.ALGO_ORDER) == [
        "fm", "iac", "iac+dist", "hseac", "hseac+dist"]


def test_cli_prints_the_table_and_writes_the_folder(tmp_path, capsys):
    assert main(["report", str(TINY), "--reps", "300"]) == 0
    text = capsys.readouterr().out
    assert "HSEAC" in text and "PTG Small" in text and "±" in text
    out = tmp_path / "rep"
    assert main(["report", str(TINY), "-o", str(out), "--reps", "300", "--format", "markdown", "--no-curves"]) == 0
    assert table.parse_markdown(capsys.readouterr().out) == table.parse_markdown((out / "table.md").read_text())
    assert not list(out.glob("*.png"))
    assert main(["report", str(tmp_path / "nothing")]) == 1


def test_cli_names_every_run_the_table_leaves_out_and_why(tmp_path, capsys):
    results = tmp_path / "results"
    shutil.copytree(TINY, results)
    (results / "gtp_small/cta/seed_0/final.json").write_text("{torn")   # a killed writer, a bad copy
    (results / "gtp_small/cta/seed_1/final.json").unlink()             # unfinished
    assert main(["report", str(results), "--reps", "100", "--format", "csv"]) == 0
    captured = capsys.readouterr()
    assert "left out" not in captured.out   # stdout stays the table alone
    lines = captured.err.splitlines()
    assert lines[0] == "left out of the table (3 run(s)):"
    assert f"  {results}/gtp_small/cta/seed_0: final.json is not readable JSON" in lines
    assert f"  {results}/gtp_small/cta/seed_1: not finished (--include-partial scores it on its progress so far)" in lines
    assert any(line.startswith(f"  {results}/gtp_small/snac/seed_0: failed: ") for line in lines)


def test_cli_says_a_run_summary_folder_is_not_a_results_folder(tmp_path, capsys):
    out = tmp_path / "cta_run"
    assert main(["run", str(Path(__file__).parent / "data/layouts/valid/gtp_tiny.json"), "--policy", "cta",
                 "--episodes", "2", "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["report", str(out)]) == 1
    assert "holds a `warehouse run --out` summary, not run folders" in capsys.readouterr().err


def test_smoothing_and_binning():
    np.testing.assert_allclose(curves.smooth(np.array([1.0, 3.0, 5.0, 7.0]), 2), [1.0, 2.0, 4.0, 6.0])
    b = curves.binned(np.array([1.0, 2.0, 3.0, 4.0]), np.array([1.0, 2.0, 3.0, 4.0]), np.array([0.0, 2.0, 4.0, 6.0]))
    np.testing.assert_allclose(b[:2], [1.5, 3.5])
    assert np.isnan(b[2])


def test_learning_curves_rise_for_learners_and_stay_flat_for_heuristics():
    recs = report.load_results([TINY])
    cs = curves.learning_curves(recs, reps=200)
    assert set(cs) == {"ptg", "gtp"}
    by_algo = {c.algo: c for c in cs["ptg"]["ptg_small"]}
    assert by_algo["fm"].flat and np.ptp(by_algo["fm"].mean) == 0
    hseac = by_algo["hseac"]
    assert not hseac.flat and hseac.mean[-1] > hseac.mean[0]
    assert np.all(hseac.lo <= hseac.mean + 1e-9) and np.all(hseac.mean <= hseac.hi + 1e-9)


def test_single_seed_cells_say_so_instead_of_a_zero_interval(tmp_path):
    run = tmp_path / "r" / "ptg_small" / "iac" / "seed_0"
    shutil.copytree(TINY / "ptg_small/iac/seed_0", run)
    shutil.copytree(TINY / "ptg_small/fm/seed_0", tmp_path / "r" / "ptg_small" / "fm" / "seed_0")
    t = report.build_report([tmp_path / "r"], reps=100).table
    md = table.to_markdown(t)
    assert "(n=1)" in md and "± 0.0" not in md
    mean, half = table.parse_markdown(md)[("IAC", "PTG Small")]
    assert mean == pytest.approx(t.cell("iac", "ptg_small").point, abs=0.051) and np.isnan(half)


@pytest.mark.parametrize("fmt, probe", [("csv", "algo,layout,mean"), ("json", '"cells"'), ("latex", r"\pm"),
                                        ("markdown", "| HSEAC |")])
def test_cli_formats(fmt, probe, capsys):
    assert main(["report", str(TINY), "--reps", "200", "--format", fmt]) == 0
    assert probe in capsys.readouterr().out


def test_the_papers_table_in_the_code_is_the_one_docs_facts_cites():
    """paper_table.PAPER_TABLE (what report.md sets our cells beside) and docs/FACTS.md §2 hold the same means."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "FACTS.md").read_text()
    section = text.split("## §2.")[1].split("## §3.")[0]
    rows = [line.strip("|").split("|") for line in section.splitlines() if line.startswith("| ")]
    header, body = [c.strip() for c in rows[0]], rows[1:]
    layouts = [lay.lower().replace(" ", "_") for lay in header[1:]]
    cells = {}
    for row in body:
        algo = row[0].strip().split(" ")[0].lower()
        for lay, value in zip(layouts, row[1:]):
            if value.strip() != "–":
                cells[(algo, lay)] = float(value)
    assert len(cells) == 46   # FM and PDM on 4 layouts, CTA on 2, six learners on 6
    assert cells == {k: v[0] for k, v in paper_table.PAPER_TABLE.items()}


def test_a_heuristic_on_an_env_changed_by_env_kwargs_is_its_own_row_and_not_set_beside_the_paper(tmp_path):
    # a 3-AGV PTG Small was reported as "FM, PTG Small" and compared with the paper's FM there
    from warehouse.experiments.sweep import Grid, run_sweep

    for options in ({}, {"env_kwargs": {"n_agvs": 3, "n_orders": 6}}):
        grid = Grid(algos=("fm",), layouts=("ptg/small",), seeds=(0, 1), episodes=1, options=options)
        assert run_sweep(grid, tmp_path / ("env" if options else "plain"), workers=1, echo=None).ok
    rep = report.write_report([tmp_path / "plain", tmp_path / "env"], tmp_path / "out", reps=200, curves=False)
    assert set(rep.table.cells) == {("fm", "ptg_small"), ("fm+env(n_agvs=3,n_orders=6)", "ptg_small")}
    md = (tmp_path / "out" / "report.md").read_text()
    against = md.split("## Against the paper")[1].split("##")[0]
    assert "| FM | PTG Small |" in against and "env(" not in against
    assert "FM +env(n_agvs=3,n_orders=6)" in md
    # FM on another fleet is no gain over FM, and a heuristic's flat line in the curves, not a learning curve
    assert not [g for g in rep.gains if g.algo.startswith("fm")]
    (resized,) = [c for c in curves.learning_curves(rep.records, reps=50)["ptg"]["ptg_small"] if c.algo != "fm"]
    assert resized.flat


def test_variant_labels_split_outside_parentheses_and_latex_escapes_them():
    assert row_names.algo_label("fm+env(n_agvs=3,x=1e+20)+dist") == "FM +env(n_agvs=3,x=1e+20) +dist"
    assert row_names.variant_of("fm", {"options": {"policy_kwargs": {"routing": "sshape"}}}) == "fm+policy(routing=sshape)"
    assert row_names.variant_of("fm", {"options": {"env_kwargs": {"order_profile": {"a": [1, 2]}}}}) == \
        'fm+env(order_profile={"a":[1,2]})'
    from warehouse.experiments.bootstrap import Interval
    cell = {("rollout:horizon_s=300", "ptg_small"): Interval(point=1.0, lo=0.5, hi=1.5, n=2, ci=0.95)}
    tex = table.to_latex(table.Table(["rollout:horizon_s=300"], ["ptg_small"], cell, {}, {}))
    assert r"Rollout(horizon\_s=300)" in tex and "horizon_s" not in tex   # an unescaped _ broke the table


def test_synthetic_runs_never_pool_with_real_ones_and_are_named_as_made_up(tmp_path):
    # a synthetic sweep into a real results folder showed its made-up IAC curve as IAC's cell, unmarked
    mixed = tmp_path / "mixed"
    shutil.copytree(TINY, mixed)
    real = mixed / "ptg_small" / "hseac" / "seed_9"
    shutil.copytree(mixed / "ptg_small" / "hseac" / "seed_0", real)
    config = json.loads((real / "config.json").read_text())
    config.pop("runner", None)
    (real / "config.json").write_text(json.dumps(config))
    (real / "spec.json").write_text(json.dumps({**json.loads((real / "spec.json").read_text()), "seed": 9,
                                                "runner": None}))
    with pytest.raises(ValueError, match=r"hseac on ptg_small: the cell would pool runs of the synthetic runner"):
        report.load_results([mixed])
    report.write_report([TINY], tmp_path / "out", reps=REPS, curves=False)
    assert "are the synthetic runner's made-up figures" in (tmp_path / "out" / "report.md").read_text()


@pytest.mark.parametrize("n_layouts, n_algos, label", [(1, 7, "{}"), (4, 29, "HSEAC +dist +prior +coord +variant {}")])
def test_the_curve_legend_fits_the_figure_clear_of_the_plots_and_colours_agree_across_panels(n_layouts, n_algos,
                                                                                               label):
    # one layout with seven rows clipped the outer legend entries; two dozen variants ran over the plots;
    # each panel's colour cycle gave one row different colours in different panels
    import matplotlib.pyplot as plt

    x = np.arange(50.0)
    layouts = {f"ptg_l{j}": [curves.Curve(label.format(i), f"ptg_l{j}", x, x + i, x + i - 1, x + i + 1, 2, False)
                             for i in range(n_algos) if (i + j) % 2 == 0 or n_layouts == 1]
               for j in range(n_layouts)}
    fig = curves.curve_figure(layouts, "title")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.legends[0].get_window_extent(renderer)
    figure = fig.bbox
    assert box.x0 >= figure.x0 - 1 and box.x1 <= figure.x1 + 1 and box.y0 >= figure.y0 - 1
    lowest_plot = min(ax.get_tightbbox(renderer).y0 for ax in fig.axes if ax.get_visible())
    assert box.y1 <= lowest_plot + 1
    colour_of = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            assert colour_of.setdefault(line.get_label(), (line.get_color(), line.get_linestyle())) == \
                (line.get_color(), line.get_linestyle())
    plt.close(fig)


def test_the_report_writes_its_tables_atomically(tmp_path, monkeypatch):
    # a kill at the write of table.json left it empty, the previous report's gone
    out = tmp_path / "out"
    report.write_report([TINY], out, reps=REPS, curves=False)
    before = (out / "table.json").read_text()
    import warehouse.atomic as atomic

    real_replace = atomic.os.replace

    def killed_at_table_json(src, dst, *args, **kwargs):
        if str(dst).endswith("table.json"):
            raise KeyboardInterrupt   # the process dies before the rename
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(atomic.os, "replace", killed_at_table_json)
    with pytest.raises(KeyboardInterrupt):
        report.write_report([TINY], out, reps=REPS + 1, curves=False)
    assert (out / "table.json").read_text() == before


def test_report_md_states_the_window_and_the_confidence_level_it_was_given(written, tmp_path):
    # it said "last 50 episodes" whatever --last, and "95%" in two paragraphs whatever --ci
    rep = report.write_report([TINY], tmp_path, reps=200, ci=0.8, last=10, include_partial=True, curves=False)
    md = (tmp_path / "report.md").read_text()
    assert "95%" not in md and md.count("80%") >= 2
    assert "(the mean of its last 10 episodes)" in md and "scored on their last 10 episodes so far" in md
    assert rep.last == 10
    default = (written[1] / "report.md").read_text()
    assert "last 10" not in default and "95%" in default


@pytest.mark.parametrize("flag", ["--last", "--reps", "--smooth"])
def test_report_refuses_counts_below_one(flag, capsys):
    # --last -1 averaged every episode but the first, --last 0 meant the default, without a word
    with pytest.raises(SystemExit) as exc:
        main(["report", str(TINY), flag, "0"])
    assert exc.value.code == 2 and f"argument {flag}: must be at least 1, got 0" in capsys.readouterr().err


def test_a_plugin_heuristic_stays_a_heuristic_where_the_plugin_is_not_installed(tmp_path):
    # rows were classed by the registry of the machine making the report: without the plugin, its runs were
    # taken for a learner's, with a "gain" over FM and a learning curve
    def record(algo, seed, level, heuristic):
        rates = np.full(60, level + seed)
        return report.RunRecord(tmp_path / algo / str(seed), algo, "ptg_small", seed, "done", {"episodes": 60},
                                np.arange(1.0, 61.0), rates, score=float(rates[-50:].mean()), paradigm="ptg",
                                heuristic=heuristic)

    records = [record(a, s, lv, True) for a, lv in (("mine", 700.0), ("fm", 900.0)) for s in range(3)]
    t = table.build_table(records, reps=100)
    assert "mine" in t.algos and table.relative_gains(records, t) == []
    (mine,) = [c for c in curves.learning_curves(records, reps=50)["ptg"]["ptg_small"] if c.algo == "mine"]
    assert mine.flat
    learner = [record("hseac", s, 1000.0, False) for s in range(3)]
    assert {g.algo for g in table.relative_gains(records + learner, table.build_table(records + learner, reps=100))} \
        == {"hseac"}


def test_a_run_whose_score_is_not_finite_is_named_as_left_out_not_dropped_unseen(tmp_path):
    # final_summary writes NaN for a run of no episodes; the cell dropped the seed silently and read higher
    root = tmp_path / "r"
    for seed in (0, 1, 2):
        shutil.copytree(TINY / f"ptg_small/iac/seed_{seed}", root / f"ptg_small/iac/seed_{seed}")
    final = root / "ptg_small/iac/seed_0/final.json"
    final.write_text(final.read_text().replace(str(json.loads(final.read_text())["pick_rate_final"]), "NaN", 1))
    recs = report.load_results([root])
    assert [r.seed for r in recs if r.score is None] == [0]
    assert any("not finite" in line for line in report.left_out(recs))


def test_learning_curves_leave_out_the_runs_the_table_leaves_out(tmp_path):
    # a failed run's short curve pulled the mean down where it ended (n_seeds 3 against the table's 2)
    recs = report.load_results([TINY])
    curves_by = curves.learning_curves(recs, reps=50)
    snac = [c for c in curves_by["gtp"]["gtp_small"] if c.algo == "snac"]
    assert snac == [] and report.build_report([TINY], reps=50).table.cell("snac", "gtp_small") is None
    with_partial = report.load_results([TINY], include_partial=True)
    assert any(c.algo == "snac" for c in curves.learning_curves(with_partial, reps=50)["gtp"]["gtp_small"])


def test_one_seed_reads_as_one_seed_in_latex_and_in_the_gains(tmp_path):
    # LaTeX printed "$100.0 \\pm 0.0$" and a 1-vs-1 gain "+10.0% [+10.0, +10.0]", as if certain
    run = tmp_path / "r" / "ptg_small"
    shutil.copytree(TINY / "ptg_small/iac/seed_0", run / "iac" / "seed_0")
    shutil.copytree(TINY / "ptg_small/fm/seed_0", run / "fm" / "seed_0")
    rep = report.build_report([tmp_path / "r"], reps=100)
    tex = table.to_latex(rep.table)
    assert "(n=1)" in tex and "\\pm" not in tex
    [gain] = [g for g in rep.gains if g.algo == "iac"]
    assert report._fmt_gain(gain.percent).endswith("% (n=1)")
    assert report.gains_csv(rep.gains).splitlines()[0].endswith(",lo,hi,n") and report.gains_csv(rep.gains).splitlines()[1].endswith(",1")


def test_a_best_heuristic_at_zero_leaves_its_layout_out_of_the_aggregates_instead_of_failing(tmp_path):
    root = tmp_path / "r"
    for algo in ("fm", "iac"):
        for seed in (0, 1):
            shutil.copytree(TINY / f"ptg_small/{algo}/seed_{seed}", root / f"ptg_small/{algo}/seed_{seed}")
    for seed in (0, 1):
        final = root / f"ptg_small/fm/seed_{seed}/final.json"
        data = json.loads(final.read_text())
        final.write_text(json.dumps({**data, "pick_rate_final": 0.0}))
    t = report.build_report([root], reps=50).table
    assert t.baselines == {} and t.aggregates == {} and t.cell("iac", "ptg_small") is not None
    assert [g for g in report.build_report([root], reps=50).gains if g.baseline == "fm"] == []   # no "+inf%"
