"""`warehouse validate | compile | render`, in process."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from warehouse.cli import main
from warehouse.compile import load_compiled

REPO = Path(__file__).resolve().parents[1]
VALID = REPO / "tests/data/layouts/valid"
INVALID = REPO / "tests/data/layouts/invalid"


def test_validate_ok(capsys):
    files = [str(p) for p in sorted((REPO / "layouts").rglob("*.json"))]
    assert main(["validate", *files]) == 0
    out = capsys.readouterr().out
    assert out.count(": ok") == len(files)


@pytest.mark.parametrize("change, words", [
    ({"popularity": {"model": "abc", "assignment": "random", "classes": [
        {"name": "A", "share_of_items": 0.2, "share_of_picks": 0.8},
        {"name": "B", "share_of_items": 0.5, "share_of_picks": 0.2}]}},
     "/popularity/classes: ABC classes' share_of_items sum to 0.7, not 1"),
    ({"lines_per_order": {"distribution": "shifted_poisson", "mean": 0.5, "shift": 1}},
     "/lines_per_order/mean: mean 0.5 is below the smallest count (shift 1)"),
    ({"source": {"colour": "a note for no field"}}, "/source/colour: source note for 'colour', which is not a field"),
])
def test_validate_checks_an_order_profile_file_on_its_own(tmp_path, capsys, change, words):
    # it checked the schema only: these surfaced when a layout first used the file
    doc = {**json.loads((REPO / "layouts/orders/ptg-paper-5-lines.json").read_text()), **change}
    doc["$schema"] = str(REPO / "schemas/orders.schema.json")
    path = tmp_path / "orders.json"
    path.write_text(json.dumps(doc))
    assert main(["validate", str(path)]) == 1
    assert f"{path}::{words}" in capsys.readouterr().err


@pytest.mark.parametrize("edit, words", [
    (lambda text: text.replace('"cell_size_m": 1.0', '"cell_size_m": 1e400'), "the number 1e400 is too large"),
    (lambda text: "\ufeff" + text, "starts with a byte-order mark (BOM): save it as UTF-8 without one"),
])
def test_numbers_past_a_float_and_a_bom_are_named(tmp_path, capsys, edit, words):
    # 1e400 became inf and a traceback in the compiler's JSON output; the BOM got json's "decode using utf-8-sig"
    doc = json.loads((VALID / "gtp_tiny.json").read_text())
    doc["geometry"]["cell_size_m"] = 1.0
    path = tmp_path / "wh.json"
    path.write_text(edit(json.dumps(doc)), encoding="utf-8")
    assert main(["validate", str(path)]) == 1
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


@pytest.mark.parametrize("block, field, value", [
    ("geometry", "cell_size_m", 1e308),    # a traceback from distance_matrix
    ("time_model", "step_s", 1e-320),      # pick_rate inf, then a TypeError while printing
])
def test_absurd_physical_values_are_refused_by_the_schema(tmp_path, capsys, block, field, value):
    doc = json.loads((VALID / "gtp_tiny.json").read_text())
    doc[block][field] = value
    path = tmp_path / "wh.json"
    path.write_text(json.dumps(doc))
    assert main(["validate", str(path)]) == 1
    assert f"/{block}/{field}:" in capsys.readouterr().err


def test_validate_bad_prints_best_match_only(capsys):
    bad = INVALID / "zero_workers.json"
    assert main(["validate", str(VALID / "gtp_tiny.json"), str(bad)]) == 1
    captured = capsys.readouterr()
    assert "gtp_tiny.json: ok" in captured.out
    lines = captured.err.strip().splitlines()
    assert lines == [f"{bad}::/workers: zero workers: at least one agv and (for ptg) one picker are needed"]
    assert "Traceback" not in captured.err


def test_validate_verbose_prints_every_problem(capsys):
    bad = INVALID / "embedded_orders_bad_mode.json"
    doc = json.loads(bad.read_text())
    assert main(["validate", str(bad)]) == 1
    short = capsys.readouterr().err.strip().splitlines()
    assert short[0].startswith(f"{bad}::/orders/release/mode: ")
    assert main(["--verbose", "validate", str(bad)]) == 1
    assert len(capsys.readouterr().err.strip().splitlines()) >= 1
    assert doc["orders"]["release"]["mode"] == "sometimes"


def test_validate_many_problems_hint(tmp_path, capsys):
    doc = json.loads((VALID / "ptg_tiny.json").read_text())
    doc["geometry"]["sections"][0]["aisles"] = 0
    doc["workers"]["agv"]["count"] = -1
    doc["paradigm"] = "ptg"
    path = tmp_path / "two.json"
    path.write_text(json.dumps(doc))
    assert main(["validate", str(path)]) == 1
    err = capsys.readouterr().err
    assert "more problem(s)" in err and "--verbose" in err
    for argv in (["-v", "validate", str(path)], ["validate", "--verbose", str(path)]):
        assert main(argv) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 2 and all(line.startswith(f"{path}::/") for line in err)
    assert main(["validate", str(path)]) == 1
    assert "more problem(s)" in capsys.readouterr().err


def test_validate_json_format(capsys):
    bad = INVALID / "queue_exceeds_items.json"
    assert main(["validate", "--format", "json", str(bad)]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report[str(bad)][0]["rule"] == "queue-exceeds-items"
    assert report[str(bad)][0]["pointer"] == "/orders/release/size"


def test_malformed_json_names_line_and_column(capsys):
    bad = INVALID / "malformed_json.json"
    assert main(["validate", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}::/: invalid JSON at line" in err and "column" in err


@pytest.mark.parametrize("edit, words", [
    # the parser's "Expecting property name enclosed in double quotes" for all three
    (lambda t: t.replace('"paradigm": "gtp",', '"paradigm": "gtp", // the robots', 1), 'JSON has no comments: put notes in a "$comment" key'),
    (lambda t: t.replace('"column_width": 2\n', '"column_width": 2,\n', 1), "a comma before '}': JSON allows none after the last item"),
    (lambda t: t.replace('"name": "gtp-tiny"', "'name': \"gtp-tiny\"", 1), "JSON strings take double quotes"),
    # a "count" in each worker block: the key alone did not say which
    (lambda t: t.replace('"count": 2\n    },\n    "picker"', '"count": 2,\n      "count": 3\n    },\n    "picker"', 1),
     "duplicate key 'count' in the object that opens at line 16, column 12"),
])
def test_a_first_time_authors_json_slips_are_named(tmp_path, capsys, edit, words):
    text = (VALID / "gtp_tiny.json").read_text()
    bad = tmp_path / "bad.json"
    bad.write_text(edit(text))
    assert bad.read_text() != text
    assert main(["validate", str(bad)]) == 1
    assert words in capsys.readouterr().err


@pytest.mark.parametrize("block, field, value, words", [
    # units slips the schema's generous bounds let through: a valid layout of a warehouse no one has
    ("picker", "speed_m_s", 5.0, "5 is unusual for a person's walking speed (the usual range is 0.3 to 3); km/h"),
    ("picker", "pick_time_s", 0.13, "0.13 is unusual for seconds per order-line"),
    ("section", "aisle_spacing_m", 250.0, "250 is unusual for metres between aisle centres"),
])
def test_unusual_values_are_noted_without_failing(tmp_path, capsys, block, field, value, words):
    doc = json.loads((VALID / "ptg_tiny.json").read_text())
    target = doc["workers"][block] if block != "section" else doc["geometry"]["sections"][0]
    target[field] = value
    if field == "aisle_spacing_m":
        target["aisle_width_m"] = 1.25
    path = tmp_path / "slip.json"
    path.write_text(json.dumps(doc))
    assert main(["validate", str(path)]) == 0
    out, err = capsys.readouterr()
    assert f"{path}: ok" in out and f"note: {path}::/" in err and words in err
    assert main(["compile", str(path), "-o", str(tmp_path / "slip.npz")]) == 0
    assert words in capsys.readouterr().err


def test_gtp_workers_speeds_are_noted_as_unread_and_shipped_layouts_have_no_notes(tmp_path, capsys):
    from warehouse.compile.cache import resolve_layout_path, shipped_layouts
    from warehouse.spec import load_spec, where_of
    from warehouse.spec.plausibility import unusual_values

    for name in shipped_layouts():
        spec = load_spec(resolve_layout_path(name))
        assert unusual_values(spec, where_of(spec)) == [], name
    doc = json.loads((VALID / "gtp_tiny.json").read_text())
    doc["workers"]["picker"]["speed_m_s"] = 1.3
    path = tmp_path / "gtp.json"
    path.write_text(json.dumps(doc))
    assert main(["validate", str(path)]) == 0
    assert "GTP moves a worker one cell a step and never reads speed_m_s" in capsys.readouterr().err


def test_missing_file_is_exit_1(capsys, tmp_path):
    assert main(["validate", str(tmp_path / "nope.json")]) == 1
    assert "file not found" in capsys.readouterr().err


def test_compile_writes_npz_and_json_summary(tmp_path, capsys):
    out = tmp_path / "small.npz"
    assert main(["compile", str(REPO / "layouts/gtp/small.json"), "-o", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["grid"] == [25, 22]
    assert summary["item_locations"] == 160 and summary["delivery_locations"] == 10
    assert summary["zones"] == 10 and summary["workers"] == {"agv": 8, "picker": 4}
    assert summary["nodes"] == 550 and summary["edges"] > 0 and summary["seconds"] >= 0
    layout = load_compiled(out)
    assert layout.n_items == 160
    with np.load(out, allow_pickle=False) as npz:
        meta = json.loads(str(npz["metadata"][0]))
    assert meta["counts"]["item_locations"] == 160 and meta["source_hash"] == summary["source_hash"]


def test_compile_text_summary_and_default_output(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["compile", str(REPO / "layouts/ptg/large.json")]) == 0
    text = capsys.readouterr().out
    assert "1276 item locations" in text and "22 zones" in text and "grid 18 x 66" in text and "8 picker" in text
    assert (tmp_path / "large.npz").is_file()


def test_failed_compile_keeps_existing_output(tmp_path, capsys):
    out = tmp_path / "out.npz"
    out.write_bytes(b"previous contents")
    assert main(["compile", "-v", str(INVALID / "partition_overlap.json"), "-o", str(out)]) == 1
    assert out.read_bytes() == b"previous contents"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.npz"]
    assert "partition" in capsys.readouterr().err


def test_compile_refuses_an_output_that_is_not_npz_and_keeps_the_layout(tmp_path, capsys):
    # `compile my.json -o my.json` replaced the layout with a zip archive
    layout = tmp_path / "my.json"
    layout.write_text((VALID / "gtp_tiny.json").read_text())
    before = layout.read_bytes()
    assert main(["compile", str(layout), "-o", str(layout)]) == 1
    assert layout.read_bytes() == before and "must be a .npz file (got 'my.json')" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my.json"]


def test_compile_to_missing_folder_is_exit_1(tmp_path, capsys):
    assert main(["compile", str(VALID / "gtp_tiny.json"), "-o", str(tmp_path / "no" / "x.npz")]) == 1
    assert "cannot write" in capsys.readouterr().err


def test_render_png(tmp_path, capsys):
    out = tmp_path / "layout.png"
    assert main(["render", str(REPO / "layouts/ptg/disjoint.json"), "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    npz = tmp_path / "tiny.npz"
    assert main(["compile", str(VALID / "gtp_tiny.json"), "-o", str(npz)]) == 0
    assert main(["render", str(npz), "-o", str(tmp_path / "tiny.svg"), "--no-labels"]) == 0
    assert (tmp_path / "tiny.svg").read_text().lstrip().startswith("<?xml")


def test_render_refuses_a_format_it_cannot_write_before_drawing(tmp_path, capsys):
    out = tmp_path / "layout.txt"
    assert main(["render", str(REPO / "layouts/ptg/disjoint.json"), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "cannot write .txt images" in err and "png" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_layout_name_lists_the_shipped_ones(capsys):
    assert main(["render", "ptg/mediun", "-o", "x.png"]) == 1
    err = capsys.readouterr().err
    assert "ptg/mediun" in err and "nor a shipped layout" in err and "ptg/medium" in err and "gtp/small" in err


def test_usage_errors_exit_2(capsys):
    for argv in (["validate"], ["compile"], ["render", "x.json"], ["compile", "a.json", "--bogus"]):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2


def test_python_dash_m_matches(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    bad = subprocess.run([sys.executable, "-m", "warehouse", "validate", str(INVALID / "depot_aisle_range.json")],
                         capture_output=True, text=True, env=env, check=False)
    assert bad.returncode == 1 and "/geometry/depots/0/aisle" in bad.stderr and "Traceback" not in bad.stderr
    good = subprocess.run([sys.executable, "-m", "warehouse", "validate", str(VALID / "ptg_tiny.json")],
                          capture_output=True, text=True, env=env, check=False)
    assert good.returncode == 0, good.stderr


def test_rgb_array_without_matplotlib_figure():
    from warehouse.compile import compile_file
    from warehouse.render.layout import rgb_array
    L = compile_file(VALID / "gtp_tiny.json")
    img = rgb_array(L, scale=4)
    assert img.shape == (L.grid_shape[0] * 4, L.grid_shape[1] * 4, 3) and img.dtype == np.uint8


def test_validate_checks_compiled_npz(tmp_path, capsys):
    good = tmp_path / "tiny.npz"
    assert main(["compile", str(VALID / "gtp_tiny.json"), "-o", str(good)]) == 0
    bad = tmp_path / "bad.npz"
    bad.write_bytes(good.read_bytes()[:500])
    capsys.readouterr()
    assert main(["validate", str(good)]) == 0
    assert main(["validate", str(bad)]) == 1
    assert f"{bad}::/: not a readable compiled layout" in capsys.readouterr().err
