"""tools/render_docs.py and fusionpy.doc_tables: the docs' tables made from small result files whose
figures are known (means, ranges, medians and ratios worked out by hand), a stale table found by
--check, bad markers and result files named in the error; and the repository's own README and docs
in step with docs/results/."""
import json
import os
import subprocess
import sys

import pytest

from fusionpy import doc_tables

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
RENDER = os.path.join(REPO, "tools", "render_docs.py")


def world(t_rel, oracle=1.0, p50=None):
    return {"t_rel_percent": t_rel, "r_rel_deg_per_100m": t_rel / 2, "sigma_r_deg": 0.05, "sigma_t_m": 0.02,
            "oracle_t_rel_percent": oracle, "oracle_r_rel_deg_per_100m": 0.5, "push_p50_ms": p50}


RUNS = {"command": "fixture", "models": {
    "fusion": {"sequences": {"07": [world(2.0, p50=5.0), world(3.0, p50=7.0)], "pooled": [world(4.0), world(4.0)]}},
    "icp": {"sequences": {"07": [world(1.5), world(2.5)], "pooled": [world(1.0), world(2.0)]}}}}

PEERS = {"rounds": [
    {"round": 1, "peer": "onnxruntime", "threads": 2, "mean_ms": 30.0, "p99_ms": 33.0},
    {"round": 2, "peer": "onnxruntime", "threads": 2, "mean_ms": 20.0, "p99_ms": 22.0},
    {"round": 3, "peer": "onnxruntime", "threads": 2, "mean_ms": 40.0, "p99_ms": 44.0},
    {"round": 1, "peer": "engine_avx512_fp32", "threads": 2, "mean_ms": 10.0, "p99_ms": None},
    {"round": 2, "peer": "engine_avx512_fp32", "threads": 2, "mean_ms": 12.0, "p99_ms": None},
    {"round": 3, "peer": "engine_avx512_fp32", "threads": 2, "mean_ms": 11.0, "p99_ms": None}]}


def run(args, cwd=REPO):
    return subprocess.run([sys.executable, RENDER] + args, capture_output=True, text=True, cwd=cwd)


def test_runs_table_gives_mean_and_range_over_worlds_and_the_oracle():
    t = doc_tables.runs(RUNS)
    assert "| 07 | fusion + ICP refinement (the Odometer's default) | 2.50 (2.00–3.00) | 1.25 (1.00–1.50) |" in t
    assert "| pooled | ICP (point-to-line) | 1.50 (1.00–2.00) |" in t
    assert "| 07 | 2D oracle (the floor of any planar estimator) | 1.00 | 0.50 |" in t


def test_headline_has_one_column_per_sequence():
    t = doc_tables.runs_headline(RUNS).splitlines()
    assert t[0] == "| t_rel % | 07 | pooled |"
    assert t[2] == "| fusion + ICP refinement (the Odometer's default) | 2.50 (2.00–3.00) | 4.00 |"
    assert t[-1] == "| 2D oracle (the floor) | 1.00 | 1.00 |"


def test_peer_ratio_is_median_over_median():
    t = doc_tables.peers(PEERS)
    # ONNX Runtime median 30, the engine's 11: 30 / 11 = 2.73x; the rounds' range beside the median.
    assert "| this engine, fp32 (avx512) | 11.00 (10.00–12.00) | 2.73x |" in t
    assert "| ONNX Runtime 1.30 | 30.00 (20.00–40.00) | 1.00x |" in t
    assert "| this engine, fp32 (avx512) | 11.00 | 2.73x |" in doc_tables.latency_headline(PEERS)


def test_contention_p99_over_p50():
    data = {"rounds": [{"runtime": "engine", "threads": 2, "condition": c, "mean_ms": m, "p50_ms": p, "p99_ms": q}
                       for c, m, p, q in (("quiet", 10, 10, 12), ("quiet", 11, 10, 14), ("quiet", 12, 11, 13))]}
    assert "| engine | 2 | quiet | 11.00 | 10.00 | 13.00 | 1.30 |" in doc_tables.contention(data)


def test_distance_bias_rows_are_bins_and_columns_groups():
    def b(lo, hi, n, err, true):
        return {"lo_m": lo, "hi_m": hi, "frames": n, "mean_error_m": err, "mean_abs_error_m": abs(err) * 2,
                "mean_true_m": true} if n else {"lo_m": lo, "hi_m": hi, "frames": 0}
    data = {"groups": {"alone": {"bins": [b(0.0, 0.5, 10, 0.02, 0.25), b(0.5, None, 0, 0, 0)]},
                       "default": {"bins": [b(0.0, 0.5, 10, -0.005, 0.25), b(0.5, None, 0, 0, 0)]}}}
    t = doc_tables.distance_bias(data).splitlines()
    assert t[2] == "| 0.00–0.50 | 10 | +0.020 (+8.0 %) | 0.040 | 10 | -0.005 (-2.0 %) | 0.010 |"
    assert t[3] == "| 0.50– | 0 | – | – | 0 | – | – |"


def test_spread_check_gives_coverage_per_configuration_and_sequence():
    """Worlds of one sequence pool into mean (min-max); 01 sorts before 01-fast; a result without the
    all-origins entries is refused naming the field."""
    check = {"all_d": {"coverage_by_world": {"fusion/01-fast-w0": 0.7, "fusion/01-w0": 0.9, "fusion/01-w1": 0.95,
                                             "fusion_unrefined/01-w0": 0.96}},
             "all_theta": {"coverage_by_world": {"fusion/01-w0": 0.8}}}
    table = doc_tables.spread_check({"shipped": check})
    assert table.splitlines()[0] == "| fit | configuration | coordinate | 01 | 01-fast |"
    assert "| shipped | fusion + ICP refinement (the default) | Δd | 92.5 (90.0–95.0) % | 70.0 % |" in table
    assert "| shipped | fusion network alone | Δd | 96.0 % | – |" in table
    assert "| shipped | fusion + ICP refinement (the default) | Δθ | 80.0 % | – |" in table
    with pytest.raises(doc_tables.TableError, match="all_theta"):
        doc_tables.spread_check({"all_d": check["all_d"]})


def test_missing_field_names_it():
    with pytest.raises(doc_tables.TableError, match="'models'"):
        doc_tables.runs({})


def fixture_doc(tmp_path, body):
    os.makedirs(tmp_path / "r", exist_ok=True)
    (tmp_path / "r" / "runs.json").write_text(json.dumps(RUNS))
    (tmp_path / "r" / "peers.json").write_text(json.dumps(PEERS))
    doc = tmp_path / "doc.md"
    doc.write_text(body)
    return doc


def test_render_fills_the_block_and_check_then_passes(tmp_path):
    doc = fixture_doc(tmp_path, "# x\n<!-- table: runs_headline r/runs.json -->\nold\n<!-- end table -->\ntext after\n")
    assert run(["--check", "--root", str(tmp_path), str(doc)]).returncode == 1   # stale: "old"
    r = run(["--root", str(tmp_path), str(doc)])
    assert r.returncode == 0, r.stderr
    text = doc.read_text()
    assert "old" not in text and "| 2D oracle (the floor) | 1.00 | 1.00 |" in text and text.endswith("text after\n")
    assert run(["--check", "--root", str(tmp_path), str(doc)]).returncode == 0


def test_several_files_become_one_table(tmp_path):
    for name, t in (("before", 6.55), ("after", 2.31)):
        (tmp_path / f"{name}.json").write_text(json.dumps({"touching": {"pairs": 30, "flagged": 1, "accurate": 2,
                                                                        "flagged_or_accurate": 3},
                                                           "clean": {"pairs": 369, "flagged": 0}, "t_rel_percent": t}))
    doc = tmp_path / "doc.md"
    doc.write_text("<!-- table: damaged before.json,after.json -->\n<!-- end table -->\n")
    assert run(["--root", str(tmp_path), str(doc)]).returncode == 0
    text = doc.read_text()
    assert "| before | 30 | 1 | 2 | 3 | 0 of 369 | 6.55 |" in text and "| after |" in text


@pytest.mark.parametrize("body, message", [
    ("<!-- table: nonsense r/runs.json -->\n<!-- end table -->\n", "expected a kind among"),
    ("<!-- table: runs r/absent.json -->\n<!-- end table -->\n", "cannot read r/absent.json"),
    ("<!-- table: runs r/peers.json -->\n<!-- end table -->\n", "expected field 'models'"),
    ("<!-- table: runs r/runs.json -->\nno end marker\n", "found 1 markers and 0 complete blocks"),
])
def test_bad_markers_and_files_are_named(tmp_path, body, message):
    doc = fixture_doc(tmp_path, body)
    r = run(["--root", str(tmp_path), str(doc)])
    assert r.returncode == 1 and message in r.stderr and "doc.md" in r.stderr


def test_repository_docs_match_their_result_files():
    r = run(["--check"])
    assert r.returncode == 0, r.stderr


def test_widening_table_gives_coverage_without_and_with_the_share():
    data = {"command": "c", "groups": [
        {"group": "validation, the spread fit's worlds", "runs": 9, "frames": 200,
         "off": {"d": 0.9, "theta": 0.8}, "on": {"d": 0.95, "theta": 0.85}},
        {"group": "fresh, city (07, 10)", "runs": 4, "frames": 0, "off": None, "on": None}]}
    table = doc_tables.widening(data)
    assert "| validation, the spread fit's worlds | 9 | 200 | 90.0 % → 95.0 % | 80.0 % → 85.0 % |" in table
    assert "fresh" not in table   # a group without frames has no row
    assert "without → contested share 0.5" in table   # a file of before the widening was named
    table = doc_tables.widening(data | {"widening": "cross-check share 0.5"})
    assert "Δd within ±2σ: without → cross-check share 0.5" in table


def test_edges_table_adds_the_standing_frames_and_the_ranking_where_the_reports_have_them():
    run = {"beyond": {"frames": 10, "flagged": 1, "within_10_percent": 2, "flagged_or_within": 3},
           "inside": {"frames": 100, "flagged": 0}, "two_spread_coverage": {"frames": 0}, "t_rel_percent": 2.5}
    old = doc_tables.edges({"fusion/07-w0": run})
    assert "AUROC" not in old and old.splitlines()[2].endswith("| 2.50 |")
    ranked = run | {"standing": {"frames": 62, "integrated_m": 0.94, "true_m": 0.18},
                    "confidence_of_wrong_frames": {"bins": 2, "wrong": [1, 0], "right": [0, 3]}}
    table = doc_tables.edges({"fusion/07-w0": ranked, "fusion/10-w0": run})
    assert "| standing frames: m integrated | wrong frames: confidence AUROC |" in table.splitlines()[0]
    assert table.splitlines()[2].endswith("| 2.50 | 62: 0.94 | 1 of 4: 1.000 |")
    assert table.splitlines()[3].endswith("| 2.50 | – | – |")   # a run of an older report


def test_splits_table_gives_each_split_its_means_the_better_gated_baseline_and_criteria_met():
    def split(commit, default, gated_layer, gated_free=None):
        models = {"fusion": {"sequences": {s: [world(default + i), world(default + i + 2, oracle=3.0)]
                                           for i, s in enumerate(doc_tables.SPLIT_SEQUENCES)}},
                  "fusion_unrefined": {"sequences": {"pooled": [world(9.0), world(11.0)]}},
                  "icp_gated": {"sequences": {"pooled": [world(gated_layer), world(gated_layer)]}}}
        if gated_free is not None:
            models["icp_gated_terrain_free"] = {"sequences": {"pooled": [world(gated_free), world(gated_free)]}}
        return {"commit": commit, "models": models}
    criteria = {"checks": [{"criterion": "a", "pass": True, "detail": ""}, {"criterion": "b", "pass": False, "detail": ""}]}
    table = doc_tables.splits({"old": split("abc1234", 1.0, 8.0), "old_criteria": criteria,
                               "new": split("def5678", 2.0, 8.0, 6.5), "new_criteria": criteria})
    rows = table.splitlines()
    # The default's mean over two worlds: (d + i) and (d + i + 2) give d + i + 1 on sequence i.
    assert rows[2] == "| `old` | abc1234 | 2.00 | 3.00 | 4.00 | 5.00 | 6.00 | 10.00 | 8.00 | 2.00 | 1 of 2 |"
    assert rows[3] == "| `new` | def5678 | 3.00 | 4.00 | 5.00 | 6.00 | 7.00 | 10.00 | 6.50 | 2.00 | 1 of 2 |"
    with pytest.raises(doc_tables.TableError, match="expected lone_criteria.json beside lone.json"):
        doc_tables.splits({"lone": split("abc1234", 1.0, 8.0)})
