"""tools/drop_frames.py, tools/edge_report.py and experiments/calibrate_spreads.py, the tools of the
edges-of-the-domain measurements: dropping keeps the kept frames' files, times and poses in order
and refuses to overwrite; the report sorts frames beyond and inside the heads' range and counts
flagged and accurate ones, and histograms the confidence of wrong and right frames (whose AUROC
fusionpy.confidence_rank computes); the calibration recovers a known factor; bad files are named.
Run: /usr/bin/python3 -m pytest tests/python
"""
import csv
import os
import subprocess
import sys
from pathlib import Path

import edge_report

TOOLS = Path(__file__).resolve().parents[2] / "tools"
EXPERIMENTS = TOOLS.parent / "experiments"


def make_sequence(root: Path, frames: int) -> None:
    seq = root / "sequences" / "07"
    (seq / "velodyne").mkdir(parents=True)
    (seq / "image_2").mkdir()
    for i in range(frames):
        (seq / "velodyne" / f"{i:06d}.bin").write_bytes(bytes([i]) * 16)
        (seq / "image_2" / f"{i:06d}.png").write_bytes(bytes([i]) * 8)
    (seq / "times.txt").write_text("".join(f"{0.1 * i:.6e}\n" for i in range(frames)))
    (seq / "calib.txt").write_text("P0: 1\n")
    (root / "poses").mkdir()
    (root / "poses" / "07.txt").write_text("".join(f"1 0 0 0 0 1 0 0 0 0 1 {i}\n" for i in range(frames)))


def run_tool(name: str, *args) -> subprocess.CompletedProcess:
    script = TOOLS / name if (TOOLS / name).exists() else EXPERIMENTS / name
    return subprocess.run([sys.executable, str(script), *map(str, args)], capture_output=True, text=True,
                          env={"PYTHONPATH": str(TOOLS)})


def test_drop_frames_keeps_the_others_in_order(tmp_path):
    make_sequence(tmp_path / "src", 12)
    r = run_tool("drop_frames.py", tmp_path / "src", "07", tmp_path / "out", "--every", 5)
    assert r.returncode == 0, r.stderr
    kept = [i for i in range(12) if i not in (4, 9)]
    seq = tmp_path / "out" / "sequences" / "07"
    assert sorted(p.name for p in (seq / "velodyne").iterdir()) == [f"{n:06d}.bin" for n in range(len(kept))]
    for n, i in enumerate(kept):
        assert (seq / "velodyne" / f"{n:06d}.bin").read_bytes() == bytes([i]) * 16
        assert (seq / "image_2" / f"{n:06d}.png").read_bytes() == bytes([i]) * 8
    times = [float(t) for t in (seq / "times.txt").read_text().split()]
    assert times == [float(f"{0.1 * i:.6e}") for i in kept]
    poses = (tmp_path / "out" / "poses" / "07.txt").read_text().splitlines()
    assert [p.split()[-1] for p in poses] == [str(i) for i in kept]


def test_drop_frames_refuses_bad_arguments_and_an_existing_folder(tmp_path):
    make_sequence(tmp_path / "src", 6)
    (tmp_path / "exists").mkdir()
    r = run_tool("drop_frames.py", tmp_path / "src", "07", tmp_path / "exists", "--every", 3)
    assert r.returncode != 0 and "exists" in r.stderr
    r = run_tool("drop_frames.py", tmp_path / "src", "07", tmp_path / "o1", "--every", 1)
    assert r.returncode != 0 and "--every" in r.stderr
    (tmp_path / "src" / "sequences" / "07" / "velodyne" / "000002.bin").unlink()
    r = run_tool("drop_frames.py", tmp_path / "src", "07", tmp_path / "o2", "--every", 4)
    assert r.returncode != 0 and "000002.bin" in r.stderr


def write_frames(path: Path, rows) -> None:
    path.mkdir()
    with open(path / "frames.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "delta_d", "delta_theta", "delta_d_gt", "delta_theta_gt", "status", "faults", "origin"])
        for i, r in enumerate(rows, start=1):
            w.writerow([i, *r])


def test_edge_report_counts_beyond_and_inside(tmp_path):
    rad = 3.14159265358979 / 180
    write_frames(tmp_path / "run", [
        (3.5, 0.0, 3.6, 0.0, "fusion", "motion_out_of_range", "icp"),   # beyond, flagged and within 10 %
        (2.6, 0.0, 3.6, 0.0, "fusion", "none", "network"),              # beyond, read short, not flagged
        (3.4, 0.0, 3.6, 0.0, "fusion", "none", "icp"),                  # beyond, within 10 %
        (1.0, 8 * rad, 1.0, 8.2 * rad, "fusion", "motion_out_of_range", "constant_velocity"),  # a sharp turn
        (1.0, 0.0, 1.0, 0.0, "fusion", "none", "network"),              # inside
        (2.0, 0.0, 2.0, 0.0, "fusion", "frames_missing|motion_out_of_range", "icp"),  # inside, flagged
        (0.75, 0.0, 0.01, 0.0, "fusion", "none", "network"),            # a standing car read moving
        (0.0, 0.0, 0.0, 0.0, "held", "timestamp_gap", "unknown"),        # a standing car, held
    ])
    r = edge_report.report(edge_report.read_frames(str(tmp_path / "run")), 2.7, 5.6 * rad)
    assert r["beyond"] == {"frames": 4, "flagged": 2, "within_10_percent": 3, "flagged_or_within": 3}
    assert r["inside"] == {"frames": 4, "flagged": 1}
    assert r["standing"]["frames"] == 2 and abs(r["standing"]["integrated_m"] - 0.75) < 1e-12
    assert abs(r["standing"]["true_m"] - 0.01) < 1e-12
    assert r["flagged_by_origin"]["icp/fusion"]["frames"] == 2
    assert abs(r["flagged_by_origin"]["icp/fusion"]["abs_d_err"] - 0.05) < 1e-12
    assert r["edges"]["translation_top_m"] == 2.7 and abs(r["edges"]["rotation_edge_deg"] - 5.6) < 1e-9
    # The same frames at the shipped heads' edges (4.0 m, 10°): nothing lies beyond them.
    wide = edge_report.report(edge_report.read_frames(str(tmp_path / "run")), 4.0, 10 * rad)
    assert wide["beyond"]["frames"] == 0 and wide["inside"] == {"frames": 8, "flagged": 3}


def test_edge_report_names_a_bad_file(tmp_path):
    write_frames(tmp_path / "run", [(1.0, 0.0, "", "", "fusion", "none", "network")])
    r = run_tool("edge_report.py", tmp_path / "run")
    assert r.returncode != 0 and "frames.csv" in r.stderr and "delta_d_gt" in r.stderr
    r = run_tool("edge_report.py", tmp_path / "missing")
    assert r.returncode != 0 and "missing" in r.stderr


def write_calibration_run(run, frames, reported=None):
    """RUN/frames.csv of estimated icp-origin frames, each (delta_d, delta_theta, delta_d_gt,
    delta_theta_gt, translation spread, rotation spread); `reported`: each frame's reported spreads
    (translation_spread_m, rotation_spread_rad), else none are written."""
    run.mkdir()
    cols = ["frame", "delta_d", "delta_theta", "delta_d_gt", "delta_theta_gt", "status", "faults", "origin",
            "translation_ordinal_spread_m", "rotation_ordinal_spread_rad"]
    with open(run / "frames.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols + (["translation_spread_m", "rotation_spread_rad"] if reported else []))
        for i, (d, t, d_gt, t_gt, s_d, s_t) in enumerate(frames):
            w.writerow([i, d, t, d_gt, t_gt, "fusion", "none", "icp", s_d, s_t] + (list(reported[i]) if reported else []))


def test_calibrate_spreads_recovers_the_factor_and_names_a_bad_file(tmp_path):
    """Errors drawn as 0.5 x the spread times a normal deviate: the fitted a is near 0.5 with b 0."""
    import random
    import calibrate_spreads
    rng = random.Random(1)
    frames = []
    for _ in range(4000):
        s_d, s_t = rng.uniform(0.01, 0.1), rng.uniform(0.0005, 0.002)
        frames.append((1.0 + 0.5 * s_d * rng.gauss(0, 1), 0.5 * s_t * rng.gauss(0, 1), 1.0, 0.0, s_d, s_t))
    write_calibration_run(tmp_path / "run", frames)
    data = calibrate_spreads.read([str(tmp_path / "run")])
    rows = data["icp"]
    a = calibrate_spreads.smallest_factor(rows, "d", 0.0)
    assert 0.45 < a < 0.55, a
    assert abs(calibrate_spreads.coverage(rows, "d", a, 0.0) - 0.95) < 0.01
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "frames.csv").write_text("frame,delta_d,status,faults,origin\n1,0.5,fusion,none,icp\n")
    r = run_tool("calibrate_spreads.py", bad)
    assert r.returncode != 0 and "frames.csv" in r.stderr and "ordinal spreads" in r.stderr


def test_calibrate_spreads_never_fits_a_zero_factor(tmp_path):
    """Errors that grow with the distance alone: a b that covers 95 % by itself would give a = 0 (sigma 0
    for a standing car), so the fit keeps a smaller b with a > 0; errors of 0 leave no candidate at all,
    which is refused naming the grid."""
    import json
    import random
    rng = random.Random(2)
    frames = [(d + 0.03 * d * rng.gauss(0, 1), 1e-4 * ((i % 7) - 3), d, 0.0, rng.uniform(0.01, 0.1), 0.001)
              for i, d in enumerate(rng.uniform(0.5, 3.0) for _ in range(3000))]
    write_calibration_run(tmp_path / "run", frames)
    r = run_tool("calibrate_spreads.py", tmp_path / "run", "--json", tmp_path / "fit.json")
    assert r.returncode == 0, r.stderr
    fit = json.loads((tmp_path / "fit.json").read_text())["icp_d"]
    assert fit["a"] > 0.0 and fit["b"] <= 0.02, fit
    assert fit["pooled_coverage"] >= 0.95
    write_calibration_run(tmp_path / "exact", [(1.0, 1e-4 * ((i % 7) - 3), 1.0, 0.0, 0.02, 0.001) for i in range(50)])
    r = run_tool("calibrate_spreads.py", tmp_path / "exact")
    assert r.returncode != 0 and "covers 95 % of the frames alone" in r.stderr, r.stderr


def test_calibrate_spreads_checks_a_fit_on_other_runs(tmp_path):
    """--check fits nothing: a fit's factors applied to runs it never saw give their coverage, the same
    as the fit's own on its runs, and doubling the errors lowers it; a fit file without a and b is
    refused naming the entry."""
    import json
    import random
    rng = random.Random(3)

    def frames(scale):
        out = []
        for _ in range(2000):
            s_d, s_t = rng.uniform(0.01, 0.1), rng.uniform(0.0005, 0.002)
            out.append((1.0 + scale * s_d * rng.gauss(0, 1), scale * s_t * rng.gauss(0, 1), 1.0, 0.0, s_d, s_t))
        return out
    write_calibration_run(tmp_path / "fit_run", frames(0.5))
    write_calibration_run(tmp_path / "same", frames(0.5))
    write_calibration_run(tmp_path / "worse", frames(1.0))
    assert run_tool("calibrate_spreads.py", tmp_path / "fit_run", "--json", tmp_path / "fit.json").returncode == 0
    r = run_tool("calibrate_spreads.py", tmp_path / "same", tmp_path / "worse", "--check", tmp_path / "fit.json",
                 "--json", tmp_path / "check.json")
    assert r.returncode == 0, r.stderr
    check = json.loads((tmp_path / "check.json").read_text())["icp_d"]
    by_world = {os.path.basename(k): v for k, v in check["coverage_by_world"].items()}
    assert abs(by_world["same"] - 0.95) < 0.02, by_world
    assert by_world["worse"] < 0.8, by_world
    (tmp_path / "broken.json").write_text(json.dumps({"icp_d": {"a": 0.5}}))
    r = run_tool("calibrate_spreads.py", tmp_path / "same", "--check", tmp_path / "broken.json")
    assert r.returncode != 0 and "icp_d" in r.stderr and "a and b" in r.stderr, r.stderr


def test_calibrate_spreads_widened_keeps_the_widening_as_a_floor(tmp_path):
    """--widened: a reported spread above the runs' calibration (a = 1, b = 0 here) is the Odometer's
    widening and stays a floor. A tenth of the frames have errors 20 times their ordinal spread,
    each with a reported spread that covers it: the plain fit needs a far larger factor to cover
    them, the widened fit covers them by their floors and keeps the factor of the others (errors of
    0.5 spread), and a frame whose reported spread is the calibrated one has no floor."""
    import json
    import random
    import calibrate_spreads
    rng = random.Random(4)
    frames, reported = [], []
    for i in range(3000):
        s_d, s_t = rng.uniform(0.01, 0.1), rng.uniform(0.0005, 0.002)
        wide = i % 10 == 0
        k = 20.0 if wide else 0.5
        frames.append((1.0 + k * s_d * rng.gauss(0, 1), k * s_t * rng.gauss(0, 1), 1.0, 0.0, s_d, s_t))
        reported.append((21.0 * s_d * 3 if wide else s_d, 21.0 * s_t * 3 if wide else s_t))
    write_calibration_run(tmp_path / "run", frames, reported)
    (tmp_path / "runs_fit.json").write_text(json.dumps({k: {"a": 1.0, "b": 0.0} for k in ("icp_d", "icp_theta")}))
    for args, name in (((), "plain.json"), (("--widened", tmp_path / "runs_fit.json"), "widened.json")):
        r = run_tool("calibrate_spreads.py", tmp_path / "run", *args, "--json", tmp_path / name)
        assert r.returncode == 0, r.stderr
    plain = json.loads((tmp_path / "plain.json").read_text())["icp_d"]
    widened = json.loads((tmp_path / "widened.json").read_text())["icp_d"]
    assert plain["a"] > 1.0, plain
    assert 0.3 < widened["a"] < 0.6, widened
    assert calibrate_spreads.widening_floor(0.05, 0.05, 2.0, (1.0, 0.0)) == 0.0
    assert calibrate_spreads.widening_floor(0.2, 0.05, 2.0, (1.0, 0.0)) == 0.2
    (tmp_path / "no_icp.json").write_text(json.dumps({"network_d": {"a": 1.0, "b": 0.0}}))
    r = run_tool("calibrate_spreads.py", tmp_path / "run", "--widened", tmp_path / "no_icp.json")
    assert r.returncode != 0 and "icp_d" in r.stderr, r.stderr


def test_calibrate_spreads_check_pools_city_and_highway_per_configuration(tmp_path):
    """--check pools the runs named SEQ-wN as the held-out criteria do: per configuration folder, 07 and
    10 as the city, 01 and 01-fast as the highway; a run of another sequence joins no group."""
    import json
    (tmp_path / "fusion").mkdir()
    covered = [(1.0, 0.0, 1.0, 0.0, 0.05, 0.001)] * 10
    missed = [(2.0, 0.0, 1.0, 0.0, 0.05, 0.001)] * 10
    write_calibration_run(tmp_path / "fusion" / "07-w0", covered)
    write_calibration_run(tmp_path / "fusion" / "10-w1", missed)
    write_calibration_run(tmp_path / "fusion" / "01-fast-w0", covered)
    write_calibration_run(tmp_path / "fusion" / "04-w0", missed)
    (tmp_path / "fit.json").write_text(json.dumps({k: {"a": 1.0, "b": 0.0} for k in ("icp_d", "icp_theta")}))
    runs = [tmp_path / "fusion" / n for n in ("07-w0", "10-w1", "01-fast-w0", "04-w0")]
    r = run_tool("calibrate_spreads.py", *runs, "--check", tmp_path / "fit.json", "--json", tmp_path / "check.json")
    assert r.returncode == 0, r.stderr
    groups = json.loads((tmp_path / "check.json").read_text())["groups"]
    assert groups == {"fusion city": {"d": {"frames": 20, "covered": 10}, "theta": {"frames": 20, "covered": 20}},
                      "fusion highway": {"d": {"frames": 10, "covered": 10}, "theta": {"frames": 10, "covered": 10}}}, groups


def test_distance_bias_bins_by_true_distance_and_skips_held_frames(tmp_path):
    import distance_bias
    run = tmp_path / "run"
    run.mkdir()
    (run / "frames.csv").write_text("frame,delta_d,delta_d_gt,status\n1,0.30,0.20,fusion\n2,0.10,0.20,held\n"
                                    "3,2.50,2.65,fusion\n4,2.60,2.66,laser_only\n")
    bins = distance_bias.bias(distance_bias.read_frames(str(run)))
    slow = next(b for b in bins if b["lo_m"] == 0.05)
    fast = next(b for b in bins if b["lo_m"] == 2.6)
    assert slow["frames"] == 1 and abs(slow["mean_error_m"] - 0.10) < 1e-9
    assert fast["frames"] == 2 and abs(fast["mean_error_m"] - (-0.105)) < 1e-9
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "frames.csv").write_text("frame,delta_d\n1,0.5\n")
    r = run_tool("distance_bias.py", f"x={bad}")
    assert r.returncode != 0 and "frames.csv" in r.stderr and "delta_d_gt" in r.stderr


def test_distance_calibration_inverts_a_shrinkage_common_to_all_worlds():
    import distance_calibration_study as study
    frames = [(gt, 0.2 + 0.8 * gt) for gt in (i * 0.01 for i in range(271))]   # slow read long, fast short
    g = study.fit(frames)
    for gt in (0.3, 1.0, 2.0, 2.5):
        assert abs(study.calibrate(g, 0.2 + 0.8 * gt) - gt) < 0.01, gt


def test_widening_coverage_sums_per_group_and_names_a_bad_run(tmp_path):
    def report(d_within):
        return {f"validation/val-0{i}": {"two_spread_coverage": {"frames": 10, "delta_d_within_2_spreads": d_within,
                                                                   "delta_theta_within_2_spreads": 9}} for i in (4, 6)} | {
            "fresh/fresh-07-w1": {"two_spread_coverage": {"frames": 20, "delta_d_within_2_spreads": 15,
                                                          "delta_theta_within_2_spreads": 18}},
            "fresh/fresh-01-fast-w0": {"two_spread_coverage": {"frames": 5, "delta_d_within_2_spreads": 2,
                                                               "delta_theta_within_2_spreads": 5}}}
    import json
    (tmp_path / "off.json").write_text(json.dumps(report(8)))
    (tmp_path / "on.json").write_text(json.dumps(report(10)))
    r = run_tool("widening_coverage.py", tmp_path / "off.json", tmp_path / "on.json", "--json", tmp_path / "out.json",
                 "--widening", "cross-check share 0.5")
    assert r.returncode == 0, r.stderr
    out = json.loads((tmp_path / "out.json").read_text())
    assert out["widening"] == "cross-check share 0.5"
    groups = {g["group"]: g for g in out["groups"]}
    fit = groups["validation, the spread fit's worlds"]
    assert fit["runs"] == 2 and fit["frames"] == 20 and fit["off"]["d"] == 0.8 and fit["on"]["d"] == 1.0
    assert groups["fresh, city (07, 10)"]["frames"] == 20 and groups["fresh, highway (01, 01-fast)"]["off"]["d"] == 0.4
    assert fit["wrong_frames"] is None and fit["on"]["auroc"] is None   # reports without the histograms
    ranked = {k: v | {"confidence_of_wrong_frames": {"bins": 2, "wrong": [1, 0], "right": [1, 2]}}
              for k, v in report(10).items()}
    (tmp_path / "ranked.json").write_text(json.dumps(ranked))
    r = run_tool("widening_coverage.py", tmp_path / "ranked.json", tmp_path / "ranked.json", "--json", tmp_path / "out.json")
    assert r.returncode == 0, r.stderr
    fit = {g["group"]: g for g in json.loads((tmp_path / "out.json").read_text())["groups"]}["validation, the spread fit's worlds"]
    # two runs pooled: 2 wrong frames in the low bin, 2 + 4 right ones: (2 * (4 + 0.5 * 2)) / (2 * 6)
    assert fit["wrong_frames"] == 2 and abs(fit["on"]["auroc"] - 10 / 12) < 1e-12
    (tmp_path / "bad.json").write_text(json.dumps({"fresh/other-07": {"two_spread_coverage": {"frames": 1}}}))
    r = run_tool("widening_coverage.py", tmp_path / "bad.json", tmp_path / "bad.json")
    assert r.returncode == 1 and "fresh/other-07" in r.stderr and "fresh-NN-wW" in r.stderr


def test_edge_report_mean_confidence_standing_and_moving(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    with open(run / "frames.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "delta_d", "delta_theta", "delta_d_gt", "delta_theta_gt", "status", "faults", "confidence"])
        w.writerows([[1, 0.9, 0.0, 0.01, 0.0, "fusion", "none", 0.4],    # standing, read moving
                     [2, 0.0, 0.0, 0.0, 0.0, "held", "timestamp_gap", 0.0],  # standing, held: no confidence counted
                     [3, 1.0, 0.0, 1.0, 0.0, "fusion", "none", 0.5],
                     [4, 1.1, 0.0, 1.0, 0.0, "fusion", "none", 0.7]])
    st = edge_report.report(edge_report.read_frames(str(run)), 4.0, 0.17)["standing"]
    assert st["frames"] == 2 and abs(st["integrated_m"] - 0.9) < 1e-12
    assert abs(st["mean_confidence_standing"] - 0.4) < 1e-12 and abs(st["mean_confidence_moving"] - 0.6) < 1e-12
    # Without a confidence column (an older run): no means, the counts stay.
    write_frames(tmp_path / "old", [(0.9, 0.0, 0.01, 0.0, "fusion", "none", "network")])
    old = edge_report.report(edge_report.read_frames(str(tmp_path / "old")), 4.0, 0.17)["standing"]
    assert old["frames"] == 1 and old["mean_confidence_standing"] is None


def test_confidence_auroc_ranks_wrong_frames_below_right_ones():
    from fusionpy.confidence_rank import confidence_auroc, is_wrong
    assert confidence_auroc([3, 0, 0], [0, 0, 5]) == 1.0      # every wrong frame below every right one
    assert confidence_auroc([0, 0, 3], [5, 0, 0]) == 0.0      # the reverse
    assert confidence_auroc([0, 2, 0], [0, 4, 0]) == 0.5      # one bin: all ties
    assert abs(confidence_auroc([1, 1], [1, 1]) - 0.5) < 1e-12
    assert confidence_auroc([0, 0], [1, 1]) is None            # no wrong frame: nothing to rank
    right = {"delta_d": 1.04, "delta_d_gt": 1.0, "delta_theta": 0.0, "delta_theta_gt": 0.0}
    assert not is_wrong(right)
    assert is_wrong(right | {"delta_d": 1.2})                     # 0.2 m off a 1 m frame
    assert is_wrong(right | {"delta_theta": 0.003})               # 0.17° off a straight frame
    assert not is_wrong(right | {"delta_theta": 0.101, "delta_theta_gt": 0.1})   # 1 % off a sharp turn


def test_edge_report_histograms_the_confidence_of_wrong_and_right_frames(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    with open(run / "frames.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "delta_d", "delta_theta", "delta_d_gt", "delta_theta_gt", "status", "faults", "confidence"])
        w.writerows([[1, 1.5, 0.0, 1.0, 0.0, "fusion", "none", 0.1],    # wrong, low confidence
                     [2, 1.0, 0.0, 1.0, 0.0, "fusion", "none", 0.9],    # right, high
                     [3, 1.0, 0.0, 1.0, 0.0, "fusion", "none", 1.0],    # right, the top bin
                     [4, 0.0, 0.0, 1.0, 0.0, "held", "timestamp_gap", 0.0]])  # held: not ranked
    rk = edge_report.report(edge_report.read_frames(str(run)), 4.0, 0.17)["confidence_of_wrong_frames"]
    assert sum(rk["wrong"]) == 1 and sum(rk["right"]) == 2
    assert rk["wrong"][5] == 1 and rk["right"][45] == 1 and rk["right"][rk["bins"] - 1] == 1
    from fusionpy.confidence_rank import confidence_auroc
    assert confidence_auroc(rk["wrong"], rk["right"]) == 1.0


def test_widening_coverage_reports_drift_and_standing_distance_of_an_option_that_moves(tmp_path):
    import json
    from fusionpy import doc_tables

    def report(t_rel, standing_m):
        return {f"validation/val-0{i}": {"two_spread_coverage": {"frames": 10, "delta_d_within_2_spreads": 9,
                                                                   "delta_theta_within_2_spreads": 9},
                                         "t_rel_percent": t_rel + i, "standing": {"frames": 5, "integrated_m": standing_m}}
                for i in (4, 6)}
    (tmp_path / "off.json").write_text(json.dumps(report(2.0, 1.5)))
    (tmp_path / "on.json").write_text(json.dumps(report(1.0, 0.25)))
    r = run_tool("widening_coverage.py", tmp_path / "off.json", tmp_path / "on.json", "--json", tmp_path / "out.json",
                 "--widening", "the standstill", "--changes-motion")
    assert r.returncode == 0, r.stderr
    out = json.loads((tmp_path / "out.json").read_text())
    g = out["groups"][0]
    assert out["motion"] is True and g["standing_frames"] == 10
    assert abs(g["off"]["t_rel_mean"] - 7.0) < 1e-12 and abs(g["on"]["t_rel_mean"] - 6.0) < 1e-12
    assert abs(g["off"]["standing_m"] - 3.0) < 1e-12 and abs(g["on"]["standing_m"] - 0.5) < 1e-12
    table = doc_tables.widening(out)
    assert "7.00 → 6.00" in table and "3.00 → 0.50" in table and "| 10 |" in table
    # A spread widening (no --changes-motion) keeps the table of the coverage alone.
    assert "t_rel" not in doc_tables.widening(out | {"motion": False})
    # A report without t_rel gives None, not a mean of fewer runs.
    partial = report(2.0, 1.5)
    del partial["validation/val-04"]["t_rel_percent"]
    (tmp_path / "partial.json").write_text(json.dumps(partial))
    r = run_tool("widening_coverage.py", tmp_path / "partial.json", tmp_path / "on.json", "--json", tmp_path / "out.json")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "out.json").read_text())["groups"][0]["off"]["t_rel_mean"] is None
