"""experiments/holdout_criteria.py and its table (fusionpy.doc_tables.criteria): each criterion is
met or not from the figures of a small synthetic result file, and the table says so.
Run: /usr/bin/python3 -m pytest tests/python
"""
import json
import os
import subprocess
import sys

from fusionpy import doc_tables

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "experiments", "holdout_criteria.py")


def entry(t_rel, sigma_t=0.05, sigma_r=0.05, oracle=2.0):
    return {"t_rel_percent": t_rel, "r_rel_deg_per_100m": 1.0, "sigma_r_deg": sigma_r, "sigma_t_m": sigma_t,
            "oracle_t_rel_percent": oracle, "oracle_r_rel_deg_per_100m": 1.0, "push_p50_ms": None}


def holdout(default_01=2.5, alone_07=2.4):
    seqs = ("01", "07", "10", "01-fast")
    models = {}
    for m, t in (("fusion", 2.5), ("fusion_unrefined", 2.4), ("laser_unrefined", 3.0), ("camera", 9.0),
                 ("icp", 40.0), ("icp_gated", 10.0), ("fusion_bf16", 2.5), ("fusion_int8", 2.51)):
        models[m] = {"sequences": {s: [entry(t), entry(t)] for s in seqs}}
    models["fusion"]["sequences"]["01"] = [entry(default_01), entry(default_01)]
    models["fusion_unrefined"]["sequences"]["07"] = [entry(alone_07), entry(alone_07)]
    return {"models": models}


def edges(beyond, within, inside, flagged, covered=100, d_in=95, th_in=95):
    rep = {}
    for model in ("fusion", "fusion_unrefined"):
        for s in ("01", "07", "10", "01-fast"):
            for w in (0, 1):
                rep[f"out/{model}/{s}-w{w}"] = {
                    "beyond": {"frames": beyond, "flagged": 0, "within_10_percent": within, "flagged_or_within": within},
                    "inside": {"frames": inside, "flagged": flagged},
                    "two_spread_coverage": {"frames": covered, "delta_d_within_2_spreads": d_in,
                                            "delta_theta_within_2_spreads": th_in}}
    return rep


def run(tmp_path, hold, shipped, paper):
    for name, data in (("h.json", hold), ("s.json", shipped), ("p.json", paper)):
        (tmp_path / name).write_text(json.dumps(data))
    env = dict(os.environ, PYTHONPATH=os.path.join(HERE, "..", "..", "tools"))
    paper_arg = [] if paper is None else [tmp_path / "p.json"]
    r = subprocess.run([sys.executable, SCRIPT, tmp_path / "h.json", tmp_path / "s.json", *paper_arg,
                        "--json", tmp_path / "out.json"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    return {c["criterion"]: c for c in json.loads((tmp_path / "out.json").read_text())["checks"]}, r.stdout


def test_each_criterion_follows_its_figures(tmp_path):
    checks, out = run(tmp_path, holdout(), edges(10, 10, 100, 0), edges(10, 10, 100, 0))
    assert all(c["pass"] for c in checks.values()), out
    checks, out = run(tmp_path, holdout(default_01=3.5, alone_07=3.1), edges(10, 9, 100, 2, d_in=80),
                      edges(10, 10, 100, 0))
    assert not checks["highway 01: default <= 1.5x oracle"]["pass"]          # 3.5 > 1.5 x 2.0
    assert checks["highway 01: network alone <= 2x oracle"]["pass"]
    assert not checks["city 07: network alone <= laser_unrefined in t_rel_percent"]["pass"]   # 3.1 > 3.0
    assert not checks["fusion: frames beyond the shipped heads (4.0 m, 10°) flagged or within 10 % >= 95 %"]["pass"]
    assert not checks["fusion: in-range frames flagged < 1 %"]["pass"]       # 2 of 100
    assert not checks["fusion city: ±2σ coverage of Δd within 90-98 %"]["pass"]
    assert checks["fusion city: ±2σ coverage of Δθ within 90-98 %"]["pass"]
    assert "FAIL" in out and "criteria met" in out


def test_the_table_marks_what_is_not_met(tmp_path):
    checks, _ = run(tmp_path, holdout(default_01=3.5), edges(10, 10, 100, 0), edges(10, 10, 100, 0))
    table = doc_tables.criteria({"checks": list(checks.values())})
    assert "| highway 01: default <= 1.5x oracle | 3.50 % against 1.5 x 2.00 % | **no** |" in table
    assert table.splitlines()[-1].startswith(f"| all | {sum(c['pass'] for c in checks.values())} of {len(checks)} met")


def test_without_the_paper_heads_report_their_criteria_are_not_measured_nor_met(tmp_path):
    checks, out = run(tmp_path, holdout(), edges(10, 10, 100, 0), None)
    paper = [c for name, c in checks.items() if "paper's heads" in name]
    assert len(paper) == 2 and not any(c["pass"] for c in paper)
    assert all("not measured" in c["detail"] for c in paper)
    assert checks["fusion: frames beyond the shipped heads (4.0 m, 10°) flagged or within 10 % >= 95 %"]["pass"]
