"""experiments/wide_heads_table.py and fusionpy.doc_tables.wide_heads: per weights set and model, the
mean t_rel of each group of validation worlds and the edge figures pooled over the groups' runs,
from small `fusion eval --json` and edge_report.py files whose figures are worked out by hand; a
missing sequence or run is named."""
import json
import os

import pytest

import wide_heads_table as wht
from fusionpy import doc_tables


def eval_json(root, model, t_rel):
    return {"sequences": [{"estimate": os.path.join(root, model, name, "poses.txt"), "frames": 10,
                           "official": {"t_rel_percent": t_rel[name], "r_rel_deg_per_100m": 1.0, "segments": 3},
                           "oracle_2d": {"t_rel_percent": 1.0, "r_rel_deg_per_100m": 0.5, "segments": 3},
                           "sigma_t_m": 0.1, "sigma_r_deg": 0.05} for name in t_rel]}


def edge(beyond, flagged_or_within, inside, inside_flagged, covered, d_in, theta_in):
    return {"beyond": {"frames": beyond, "flagged": 0, "within_10_percent": flagged_or_within,
                       "flagged_or_within": flagged_or_within},
            "inside": {"frames": inside, "flagged": inside_flagged}, "flagged_by_origin": {},
            "two_spread_coverage": {"frames": covered, "delta_d_within_2_spreads": d_in,
                                    "delta_theta_within_2_spreads": theta_in}, "t_rel_percent": 1.0}


def write_set(root, t_shift=0.0, models=("fusion",)):
    names = [n for g in wht.GROUPS.values() for n in g]
    t_rel = {n: 2.0 + i + t_shift for i, n in enumerate(names)}      # city 2..5, fast 6..9, turns 10
    edges = {}
    os.makedirs(root, exist_ok=True)
    for model in models:
        for n in names:
            fast = n in wht.GROUPS["fast"]
            edges[os.path.join(root, model, n)] = edge(10 if fast else 0, 9 if fast else 0, 90, 1, 100, 95, 90)
        with open(os.path.join(root, f"eval_{model}.json"), "w") as fh:
            json.dump(eval_json(root, model, t_rel), fh)
    with open(os.path.join(root, "edges.json"), "w") as fh:
        json.dump(edges, fh)


def test_groups_average_their_sequences_and_edges_pool_over_runs(tmp_path):
    write_set(str(tmp_path / "paper"), models=("fusion", "icp"))
    write_set(str(tmp_path / "wide"), t_shift=-1.0)
    data = wht.build([f"paper={tmp_path / 'paper'}", f"wide={tmp_path / 'wide'}"], ["fusion"], ("icp",))
    g = data["sets"]["paper"]["fusion"]["groups"]
    assert g["city"]["t_rel_percent_mean"] == pytest.approx(3.5)
    assert g["fast"]["t_rel_percent_mean"] == pytest.approx(7.5)
    assert g["fast"]["edges"]["beyond_frames"] == 40 and g["city"]["edges"]["beyond_frames"] == 0
    t = doc_tables.wide_heads(data).splitlines()
    # 4 fast runs: 40 frames beyond, 36 flagged or within; 9 runs x 90 in range, 9 flagged (1.1 %)
    assert t[2] == ("| paper | fusion + ICP refinement (the Odometer's default) | 3.50 | 7.50 | 10.00 | 40 | 90.0 % | "
                    "1.1 % | 95.0 % / 90.0 % |")
    assert t[3].startswith("| wide | fusion + ICP refinement (the Odometer's default) | 2.50 | 6.50 | 9.00 |")
    assert t[4].startswith("| – | ICP (point-to-line) | 3.50 | 7.50 | 10.00 | 40 |")     # once, from the first set
    assert t[5] == "| – | 2D oracle (the floor) | 1.00 | 1.00 | 1.00 | | | | |"
    assert len(t) == 6


def test_a_missing_sequence_or_run_is_named(tmp_path):
    write_set(str(tmp_path / "paper"))
    path = tmp_path / "paper" / "edges.json"
    edges = json.loads(path.read_text())
    del edges[os.path.join(str(tmp_path / "paper"), "fusion", "val-turns")]
    path.write_text(json.dumps(edges))
    with pytest.raises(SystemExit) as e:
        wht.build([f"paper={tmp_path / 'paper'}"], ["fusion"])
    assert "edges.json: expected the run" in str(e.value.code) and "val-turns" in str(e.value.code)


def test_relief_group_only_when_asked_and_unknown_groups_named(tmp_path):
    """The relief worlds join as a fourth group with --groups; by default the three groups stay."""
    write_set(str(tmp_path / "paper"))
    data = wht.build([f"paper={tmp_path / 'paper'}"], ["fusion"], (), ("city", "fast", "turns", "relief"))
    g = data["sets"]["paper"]["fusion"]["groups"]
    assert g["relief"]["t_rel_percent_mean"] == pytest.approx(11.5)      # the relief worlds: 11 and 12
    assert doc_tables.wide_heads(data).splitlines()[0].count("t_rel %") == 4
    assert "relief" not in wht.build([f"paper={tmp_path / 'paper'}"], ["fusion"])["groups"]
    with pytest.raises(SystemExit) as e:
        wht.build([f"paper={tmp_path / 'paper'}"], ["fusion"], (), ("city", "hills"))
    assert "--groups" in str(e.value.code) and "hills" in str(e.value.code)
