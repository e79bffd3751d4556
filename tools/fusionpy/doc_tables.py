"""The markdown tables of README.md and docs/, each made from a result file that a measurement script
wrote (docs/results/*.json), so that no figure in them is typed by hand (tools/render_docs.py puts
them in place).

One function per kind of table, `KIND(data) -> str`; `TABLES` maps the kind named in a document's
marker to its function. The result files:
  runs           tools/collect_runs.py: `fusion eval` figures per model, sequence and world
                 (tools/evaluate_shipped.sh, tools/demo.sh)
  edges          tools/edge_report.py --json: frames beyond the heads, flagged, within 10 %
  spreads        experiments/calibrate_spreads.py: the spread factors and their coverage per world
  damaged        experiments/damage_scans.py report --json, one report per build (before, now)
  layer_bins     experiments/layer_bins_study.sh: thinned layers against the accuracy
  distance_bias  experiments/distance_bias.py --json: the mean Δd error per true-speed bin
  peers          bench/compare_peers.sh (FUSION_PEER_JSON): raw rounds of each runtime
  contention     bench/contention.sh (FUSION_CONTENTION_JSON): raw rounds beside each neighbour
  wide_heads     experiments/wide_heads_table.py: paper against wide heads on the validation worlds
  criteria       experiments/holdout_criteria.py --json: each acceptance criterion, its figures, met or not
  splits         several held-out splits side by side: each split's runs file (tools/collect_runs.py) and
                 its criteria file (NAME_criteria.json, experiments/holdout_criteria.py --json)
  spread_check   experiments/calibrate_spreads.py --check --json (one or several fits): ±2σ coverage per configuration and sequence
  widening       experiments/widening_coverage.py --json: ±2σ coverage and the wrong frames' AUROC without and
                 with a widening of the spreads (the contested frames' share, the cross-check), or
                 with the standstill (its drift and standing distance too)
  standstill_thresholds  experiments/standstill_thresholds.py --json: which frames each image threshold takes
"""
import collections
import math
import os
import statistics

from . import confidence_rank, held_out

# The runs' model names and how a table names them.
MODEL_LABELS = {
    "fusion": "fusion + ICP refinement (the Odometer's default)",
    "fusion_unrefined": "fusion network alone (`--refine none`)",
    "fusion_bf16": "fusion + ICP, bf16",
    "fusion_int8": "fusion + ICP, int8",
    "laser": "laser model + ICP refinement",
    "laser_unrefined": "laser network alone (`--refine none`)",
    "camera": "camera model alone",
    "icp": "ICP (point-to-line)",
    "icp_gated": "ICP, gated (`--icp-gate`)",
    "fusion_terrain_free": "fusion + ICP refinement on the terrain-free layer (`--network-scan layer --refine-scan terrain-free`)",
    "laser_terrain_free": "laser model + ICP refinement on the terrain-free layer",
    "fusion_where_terrain": "fusion + ICP refinement on the terrain-free layer where there is terrain (`--network-scan layer --refine-scan where-terrain`)",
    "icp_terrain_free": "ICP (point-to-line) on the terrain-free layer (`--icp-scan terrain-free`)",
    "icp_gated_terrain_free": "ICP, gated, on the terrain-free layer",
    "fusion_layer": "fusion + ICP refinement, both on the layer (`--network-scan layer --refine-scan layer`)",
    "fusion_no_fallback": "fusion + ICP refinement without the layer fallback (`--refine-fallback off`)",
    "fusion_no_deskew": "fusion + ICP refinement without de-skewing (`--deskew off`)",
    "fusion_unrefined_layer": "fusion network alone on the layer (`--network-scan layer`)",
    "laser_unrefined_layer": "laser network alone on the layer (`--network-scan layer`)",
    "fusion_reads_terrain_free": "fusion + ICP refinement, both on the terrain-free layer (`--network-scan terrain-free --refine-scan terrain-free`)",
    "fusion_reads_where_terrain": "fusion + ICP refinement, both on the terrain-free layer where there is terrain (`--network-scan where-terrain --refine-scan where-terrain`)",
    "fusion_unrefined_reads_terrain_free": "fusion network alone on the terrain-free layer",
    "fusion_unrefined_reads_where_terrain": "fusion network alone on the terrain-free layer where there is terrain",
    "laser_unrefined_reads_terrain_free": "laser network alone on the terrain-free layer",
    "laser_unrefined_reads_where_terrain": "laser network alone on the terrain-free layer where there is terrain",
}


class TableError(ValueError):
    """A result file that lacks what its table needs (the message names the field)."""


def field(d: dict, *keys):
    """d[k0][k1]...; a missing key raises TableError naming the path."""
    cur = d
    for n, k in enumerate(keys):
        if not isinstance(cur, dict) or k not in cur:
            raise TableError(f"expected field '{'.'.join(map(str, keys[:n + 1]))}', found none")
        cur = cur[k]
    return cur


def spread(values, digits: int) -> str:
    """mean (min–max) over worlds; the value alone for one world."""
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    mean = sum(values) / len(values)
    if len(values) == 1 or max(values) == min(values):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ({min(values):.{digits}f}–{max(values):.{digits}f})"


def share(n: int, d: int) -> str:
    return f"{100.0 * n / d:.1f} %" if d else "–"


def label(model: str) -> str:
    return MODEL_LABELS.get(model, model)


# ---- runs (tools/collect_runs.py) -------------------------------------------------------------

def _run_rows(data: dict):
    """(model, sequence, [world entries]) in the file's order; sequence 'pooled' last."""
    models = field(data, "models")
    for model, m in models.items():
        for seq, worlds in field(m, "sequences").items():
            yield model, seq, worlds


def runs(data: dict) -> str:
    """Every model on every sequence: t_rel, r_rel, σ_r, σ_t (mean and range over worlds), and the 2D
    oracle of the same ground truth under each sequence. Latency is not here: these runs share the
    machine with other work, and docs/performance.md measures speed on its own."""
    lines = ["| sequence | model | t_rel % | r_rel °/100 m | σ_r ° | σ_t m |", "|---|---|---|---|---|---|"]
    by_seq = collections.OrderedDict()
    for model, seq, worlds in _run_rows(data):
        by_seq.setdefault(seq, []).append((model, worlds))
    for seq, rows in by_seq.items():
        for model, worlds in rows:
            lines.append(f"| {seq} | {label(model)} | {spread([w['t_rel_percent'] for w in worlds], 2)} | "
                         f"{spread([w['r_rel_deg_per_100m'] for w in worlds], 2)} | "
                         f"{spread([w['sigma_r_deg'] for w in worlds], 3)} | {spread([w['sigma_t_m'] for w in worlds], 3)} |")
        worlds = rows[0][1]
        lines.append(f"| {seq} | 2D oracle (the floor of any planar estimator) | "
                     f"{spread([w['oracle_t_rel_percent'] for w in worlds], 2)} | "
                     f"{spread([w['oracle_r_rel_deg_per_100m'] for w in worlds], 2)} | 0 | 0 |")
    return "\n".join(lines)


# Rows of the runs tables that are not the shipped configuration but the one it replaced: in the
# full tables (runs), not in the headline (README).
NOT_IN_HEADLINE = {"fusion_layer", "fusion_unrefined_layer", "laser_unrefined_layer", "fusion_no_fallback",
                   "fusion_no_deskew"}


def runs_headline(data: dict) -> str:
    """t_rel % per sequence (columns) and model (rows), mean and range over worlds, the oracle last;
    the rows of NOT_IN_HEADLINE left out."""
    seqs, table = [], collections.OrderedDict()
    oracle = {}
    for model, seq, worlds in _run_rows(data):
        if model in NOT_IN_HEADLINE:
            continue
        if seq not in seqs:
            seqs.append(seq)
        table.setdefault(model, {})[seq] = spread([w["t_rel_percent"] for w in worlds], 2)
        oracle.setdefault(seq, spread([w["oracle_t_rel_percent"] for w in worlds], 2))
    lines = ["| t_rel % | " + " | ".join(seqs) + " |", "|---|" + "---|" * len(seqs)]
    for model, cells in table.items():
        lines.append(f"| {label(model)} | " + " | ".join(cells.get(s, "–") for s in seqs) + " |")
    lines.append("| 2D oracle (the floor) | " + " | ".join(oracle[s] for s in seqs) + " |")
    return "\n".join(lines)


# ---- edges (tools/edge_report.py --json) ------------------------------------------------------

def edges(reports: dict) -> str:
    """One row per run; the header names the edges when the reports carry them (edge_report.py's
    "edges": the same for every run of one report)."""
    first = next(iter(reports.values()), {}).get("edges")
    beyond = (f"frames beyond {first['translation_top_m']:g} m / {first['rotation_edge_deg']:.3g}°" if first
              else "frames beyond the heads")
    # A run is named by its folder, or by its last two path components where two runs share a folder
    # name (the same sequence run by two models: fusion/07-w0, fusion_unrefined/07-w0).
    base = {run: os.path.basename(os.path.normpath(run)) for run in reports}
    shared = {n for n, count in collections.Counter(base.values()).items() if count > 1}
    names = {run: (os.path.join(*os.path.normpath(run).split(os.sep)[-2:]) if n in shared else n)
             for run, n in base.items()}
    # Reports of edge_report.py since it ranks the confidence of wrong frames get two more columns:
    # the standing car's frames and that ranking's AUROC (fusionpy.confidence_rank).
    ranked = any("confidence_of_wrong_frames" in r for r in reports.values())
    lines = [f"| run | {beyond} | flagged | flagged or within 10 % | in-range frames flagged | "
             "Δd / Δθ within 2 spreads | t_rel % |" +
             (" standing frames: m integrated | wrong frames: confidence AUROC |" if ranked else ""),
             "|---|---|---|---|---|---|---|" + ("---|---|" if ranked else "")]
    for run, r in reports.items():
        b, i = field(r, "beyond"), field(r, "inside")
        t = "" if r.get("t_rel_percent") is None else f"{r['t_rel_percent']:.2f}"
        c = r.get("two_spread_coverage", {"frames": 0})
        cover = (f"{share(c['delta_d_within_2_spreads'], c['frames'])} / {share(c['delta_theta_within_2_spreads'], c['frames'])}"
                 if c["frames"] else "")
        name = names[run]
        row = (f"| {name} | {b['frames']} | {share(b['flagged'], b['frames'])} | "
               f"{share(b['flagged_or_within'], b['frames'])} | {share(i['flagged'], i['frames'])} | {cover} | {t} |")
        if ranked:
            st = r.get("standing") or {"frames": 0}
            rk = r.get("confidence_of_wrong_frames")
            auc = None if rk is None else confidence_rank.confidence_auroc(rk["wrong"], rk["right"])
            row += (f" {st['frames']}: {st['integrated_m']:.2f} |" if st["frames"] else " – |") + \
                   (f" {sum(rk['wrong'])} of {sum(rk['wrong']) + sum(rk['right'])}: {auc:.3f} |" if auc is not None else " – |")
        lines.append(row)
    return "\n".join(lines)


# ---- spreads (experiments/calibrate_spreads.py) -----------------------------------------------------

def spreads(data: dict) -> str:
    """The fitted factors σ = hypot(a·spread, b·Δd) per origin and coordinate, with the ±2σ coverage
    pooled and per world (min–max)."""
    lines = ["| origin, coordinate | a | b | frames | ±2σ coverage pooled | per world (min–max) |",
             "|---|---|---|---|---|---|"]
    for key, f in data.items():
        per_world = list(field(f, "coverage_by_world").values())
        lines.append(f"| {key.replace('_', ', ')} | {field(f, 'a'):.3f} | {field(f, 'b'):g} | {field(f, 'frames')} | "
                     f"{100 * field(f, 'pooled_coverage'):.1f} % | "
                     f"{100 * min(per_world):.1f}–{100 * max(per_world):.1f} % |")
    return "\n".join(lines)


# ---- spread_check (experiments/calibrate_spreads.py --check --json) ---------------------------------

CHECK_CONFIGURATIONS = {"fusion": "fusion + ICP refinement (the default)", "fusion_unrefined": "fusion network alone"}


def spread_check(data: dict) -> str:
    """data: {fit name: a --check result}, or one result. The ±2σ coverage of every estimated frame
    (all_d, all_theta) per configuration (the run folder's parent: fusion, fusion_unrefined) and
    sequence (the folder's name less its -wW), mean (min–max) over the worlds."""
    if "all_d" in data:
        data = {"": data}
    seqs, lines = [], []
    cells = {}
    for fit, check in data.items():
        for coord, label in (("d", "Δd"), ("theta", "Δθ")):
            for world, c in field(check, f"all_{coord}", "coverage_by_world").items():
                parent, _, name = world.rpartition("/")
                seq = name.rsplit("-w", 1)[0]
                if seq not in seqs:
                    seqs.append(seq)
                cells.setdefault((fit, parent, label), {}).setdefault(seq, []).append(100 * c)
    seqs.sort(key=lambda s: (s.split("-")[0], s))
    lines = ["| fit | configuration | coordinate | " + " | ".join(seqs) + " |", "|---" * (3 + len(seqs)) + "|"]
    for (fit, parent, label), by_seq in cells.items():
        lines.append(f"| {fit} | {CHECK_CONFIGURATIONS.get(parent, parent)} | {label} | " +
                     " | ".join(spread(by_seq.get(s, []), 1) + (" %" if by_seq.get(s) else "") for s in seqs) + " |")
    return "\n".join(lines)


# ---- damaged (experiments/damage_scans.py report --json) --------------------------------------------

def damaged(data: dict) -> str:
    """data: {build name: damage report}."""
    lines = ["| build | pairs touching a damaged scan | flagged | within 0.1 m and 0.2° | flagged or within | "
             "clean pairs flagged | t_rel % |", "|---|---|---|---|---|---|---|"]
    for build, r in data.items():
        t, c = field(r, "touching"), field(r, "clean")
        tr = "–" if r.get("t_rel_percent") is None else f"{r['t_rel_percent']:.2f}"
        lines.append(f"| {build} | {t['pairs']} | {t['flagged']} | {t['accurate']} | {t['flagged_or_accurate']} | "
                     f"{c['flagged']} of {c['pairs']} | {tr} |")
    return "\n".join(lines)


# ---- layer_bins (experiments/layer_bins_study.sh) ---------------------------------------------------

def layer_bins(data: dict) -> str:
    lines = ["| run | layer bins min / p50 | mean \\|Δd error\\| m | t_rel % | frames by status |", "|---|---|---|---|---|"]
    for run, r in data.items():
        status = ", ".join(f"{k} {v}" for k, v in field(r, "frames_by_status").items() if v)
        bins = f"{r['bins_min']} / {r['bins_p50']}" if "bins_min" in r else "–"
        tr = "–" if r.get("t_rel_percent") is None else f"{r['t_rel_percent']:.2f}"
        lines.append(f"| {run} | {bins} | {field(r, 'mean_abs_delta_d_error_m'):.3f} | {tr} | {status} |")
    return "\n".join(lines)


# ---- distance_bias (experiments/distance_bias.py --json) -----------------------------------

def distance_bias(data: dict) -> str:
    """Rows: true-Δd bins; per group: frames, mean signed error (m and % of the bin's mean true Δd)
    and mean absolute error (m)."""
    groups = field(data, "groups")
    names = list(groups)
    head = "| true Δd m | " + " | ".join(f"{g}: frames | mean error | mean \\|error\\| m" for g in names) + " |"
    lines = [head, "|---|" + "---|---|---|" * len(names)]
    for i, b in enumerate(field(groups[names[0]], "bins")):
        hi = "" if b["hi_m"] is None else f"{b['hi_m']:.2f}"
        cells = []
        for g in names:
            e = field(groups[g], "bins")[i]
            if not e["frames"]:
                cells += ["0", "–", "–"]
                continue
            rel = f" ({100 * e['mean_error_m'] / e['mean_true_m']:+.1f} %)" if e["mean_true_m"] > 0.05 else ""
            cells += [str(e["frames"]), f"{e['mean_error_m']:+.3f}{rel}", f"{e['mean_abs_error_m']:.3f}"]
        lines.append(f"| {b['lo_m']:.2f}–{hi} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


# ---- peers (bench/compare_peers.sh) -----------------------------------------------------------

PEER_LABELS = {"onnxruntime": "ONNX Runtime 1.30", "torch_frozen": "PyTorch 1.13 (frozen TorchScript)"}


def _peer_medians(data: dict):
    """{(peer, threads): (median mean ms, median p99 or None, rounds)} in the file's order."""
    table = collections.OrderedDict()
    for r in field(data, "rounds"):
        table.setdefault((r["peer"], int(r["threads"])), []).append(r)
    out = collections.OrderedDict()
    for key, rows in table.items():
        p99 = [r["p99_ms"] for r in rows if r.get("p99_ms") is not None and not math.isnan(r["p99_ms"])]
        out[key] = (statistics.median(r["mean_ms"] for r in rows), statistics.median(p99) if p99 else None,
                    [r["mean_ms"] for r in rows])
    return out


def _peer_label(peer: str) -> str:
    if peer.startswith("engine_"):
        isa, precision = peer[len("engine_"):].split("_", 1)
        return f"this engine, {precision} ({isa})"
    return PEER_LABELS.get(peer, peer)


def peers(data: dict) -> str:
    """Median ms per frame over the rounds, the range of the rounds, and the ratio ONNX Runtime / peer
    at the same thread count (> 1: faster than ONNX Runtime)."""
    med = _peer_medians(data)
    threads = sorted({t for _, t in med})
    lines = ["| runtime | " + " | ".join(f"{t} thread{'s' if t > 1 else ''}: ms (rounds) | ratio" for t in threads) + " |",
             "|---|" + "---|---|" * len(threads)]
    for peer in dict.fromkeys(p for p, _ in med):
        cells = []
        for t in threads:
            if (peer, t) not in med or ("onnxruntime", t) not in med:
                cells += ["–", "–"]
                continue
            ms, _, rounds = med[(peer, t)]
            ort = med[("onnxruntime", t)][0]
            cells += [f"{ms:.2f} ({min(rounds):.2f}–{max(rounds):.2f})", f"{ort / ms:.2f}x"]
        lines.append(f"| {_peer_label(peer)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def latency_headline(data: dict) -> str:
    """The engine's precisions and ONNX Runtime at 2 threads (the ECU case), one row each."""
    med = _peer_medians(data)
    lines = ["| paper-size frame, 2 threads | ms per frame | speed-up over ONNX Runtime |", "|---|---|---|"]
    ort = med.get(("onnxruntime", 2))
    if ort is None:
        raise TableError("expected rounds of peer 'onnxruntime' at 2 threads, found none")
    for (peer, t), (ms, _, _) in med.items():
        if t == 2 and (peer.startswith("engine_") or peer == "onnxruntime"):
            lines.append(f"| {_peer_label(peer)} | {ms:.2f} | {ort[0] / ms:.2f}x |")
    return "\n".join(lines)


# ---- contention (bench/contention.sh) ---------------------------------------------------------

def contention(data: dict) -> str:
    """Per runtime, threads and neighbour: the median over rounds of the mean, p50 and p99 ms, and
    p99 / p50 (the tail a frame deadline has to cover)."""
    table = collections.OrderedDict()
    for r in field(data, "rounds"):
        table.setdefault((r["runtime"], int(r["threads"]), r["condition"]), []).append(r)
    lines = ["| runtime | threads | neighbour | mean ms | p50 ms | p99 ms | p99 / p50 |", "|---|---|---|---|---|---|---|"]
    for (runtime, threads, condition), rows in table.items():
        m = {k: statistics.median(r[k] for r in rows) for k in ("mean_ms", "p50_ms", "p99_ms")}
        lines.append(f"| {runtime} | {threads} | {condition} | {m['mean_ms']:.2f} | {m['p50_ms']:.2f} | {m['p99_ms']:.2f} | "
                     f"{m['p99_ms'] / m['p50_ms']:.2f} |")
    return "\n".join(lines)


# ---- wide_heads (experiments/wide_heads_table.py) ---------------------------------------------------

def wide_heads(data: dict) -> str:
    """Per weights set and model, then the scan-matching baselines and the 2D oracle: mean t_rel of each
    group of validation worlds, and pooled over every group the frames beyond the paper's heads that
    are flagged or within 10 %, the in-range frames flagged, and the ±2σ coverage of Δd and Δθ on the
    estimated frames."""
    groups = list(field(data, "groups"))
    lines = ["| heads | model | " + " | ".join(f"t_rel % {g}" for g in groups) +
             " | beyond 2.7 m / 5.6°: frames | flagged or within 10 % | in range: flagged | ±2σ Δd / Δθ |",
             "|---|---|" + "---|" * len(groups) + "---|---|---|---|"]
    rows = [(name, model, m) for name, models in field(data, "sets").items() for model, m in models.items()]
    rows += [("–", model, m) for model, m in data.get("baselines", {}).items()]
    for name, model, m in rows:
        t = []
        total = collections.Counter()
        for g in groups:
            gm = field(m, "groups", g)
            t.append("–" if gm["t_rel_percent_mean"] is None else f"{gm['t_rel_percent_mean']:.2f}")
            total.update(field(gm, "edges"))
        lines.append(f"| {name} | {label(model)} | " + " | ".join(t) +
                     f" | {total['beyond_frames']} | {share(total['beyond_flagged_or_within'], total['beyond_frames'])}"
                     f" | {share(total['inside_flagged'], total['inside_frames'])}"
                     f" | {share(total['d_within_2_spreads'], total['covered_frames'])} / "
                     f"{share(total['theta_within_2_spreads'], total['covered_frames'])} |")
    if data.get("oracle"):
        lines.append("| – | 2D oracle (the floor) | " + " | ".join(
            "–" if data["oracle"].get(g) is None else f"{data['oracle'][g]:.2f}" for g in groups) + " | | | | |")
    return "\n".join(lines)


# ---- criteria (experiments/holdout_criteria.py) -----------------------------------------------------

def criteria(data: dict) -> str:
    lines = ["| criterion | measured | met |", "|---|---|---|"]
    checks = field(data, "checks")
    for c in checks:
        lines.append(f"| {c['criterion']} | {c['detail']} | {'yes' if c['pass'] else '**no**'} |")
    lines.append(f"| all | {sum(c['pass'] for c in checks)} of {len(checks)} met | |")
    return "\n".join(lines)


# ---- splits (several runs files and their criteria files) ----------------------------------------

SPLIT_SEQUENCES = held_out.SEQUENCES + ("pooled",)
# The scan-matching baselines a claim is made against: the better of those a split ran.
GATED_BASELINES = ("icp_gated", "icp_gated_terrain_free")


def _world_mean(data: dict, model: str, seq: str):
    worlds = field(data, "models", model, "sequences", seq)
    return sum(w["t_rel_percent"] for w in worlds) / len(worlds)


def splits(files: dict) -> str:
    """One row per held-out split, in the marker's order: the commit its runs were made at, the
    default's mean t_rel per sequence (mean over worlds), the network alone's, the better gated ICP
    baseline's and the oracle's pooled figure, and its criteria met. `files` maps NAME to a runs
    file and NAME_criteria to its criteria file."""
    lines = ["| split | run at | default: " + " | ".join(SPLIT_SEQUENCES) +
             " | network alone, pooled | better gated ICP, pooled | 2D oracle, pooled | criteria met |",
             "|---|---|" + "---|" * len(SPLIT_SEQUENCES) + "---|---|---|---|"]
    for name, data in files.items():
        if name.endswith("_criteria"):
            continue
        if name + "_criteria" not in files:
            raise TableError(f"expected {name}_criteria.json beside {name}.json, found none")
        checks = field(files[name + "_criteria"], "checks")
        gated = [_world_mean(data, m, "pooled") for m in GATED_BASELINES if m in field(data, "models")]
        if not gated:
            raise TableError(f"{name}: expected a model among {', '.join(GATED_BASELINES)}, found none")
        oracle = field(data, "models", "fusion", "sequences", "pooled")
        lines.append(f"| `{name}` | {field(data, 'commit')} | " +
                     " | ".join(f"{_world_mean(data, 'fusion', s):.2f}" for s in SPLIT_SEQUENCES) +
                     f" | {_world_mean(data, 'fusion_unrefined', 'pooled'):.2f} | {min(gated):.2f} | "
                     f"{sum(w['oracle_t_rel_percent'] for w in oracle) / len(oracle):.2f} | "
                     f"{sum(c['pass'] for c in checks)} of {len(checks)} |")
    return "\n".join(lines)


# ---- widening (experiments/widening_coverage.py) --------------------------------------------------

def widening(data: dict) -> str:
    label = data.get("widening", "contested share 0.5")
    groups = [g for g in field(data, "groups") if g["frames"]]
    ranked = any(g["off"].get("auroc") is not None for g in groups)   # files of before the AUROC have none
    # An option that changes the motion (the standstill): its drift and standing distance, when its
    # file says it does (data["motion"]); the spread widenings leave both as they were.
    moves = bool(data.get("motion")) and any(g["off"].get("t_rel_mean") is not None for g in groups)
    lines = [f"| worlds | runs | frames | Δd within ±2σ: without → {label} | Δθ: without → with |" +
             (" wrong frames | their confidence's AUROC: without → with |" if ranked else "") +
             (" t_rel % (mean of the runs): without → with | standing frames | m integrated over them: without → with |"
              if moves else ""),
             "|---|---|---|---|---|" + ("---|---|" if ranked else "") + ("---|---|---|" if moves else "")]
    for g in groups:
        row = (f"| {g['group']} | {g['runs']} | {g['frames']} | {100 * g['off']['d']:.1f} % → {100 * g['on']['d']:.1f} % | "
               f"{100 * g['off']['theta']:.1f} % → {100 * g['on']['theta']:.1f} % |")
        if ranked:
            a, b = g["off"].get("auroc"), g["on"].get("auroc")
            row += f" {g.get('wrong_frames')} | " + ("—" if a is None or b is None else f"{a:.3f} → {b:.3f}") + " |"
        if moves:
            a, b = g["off"].get("t_rel_mean"), g["on"].get("t_rel_mean")
            row += " " + ("—" if a is None or b is None else f"{a:.2f} → {b:.2f}") + " |"
            a, b = g["off"].get("standing_m"), g["on"].get("standing_m")
            row += f" {g.get('standing_frames')} | " + ("—" if a is None or b is None else f"{a:.2f} → {b:.2f}") + " |"
        lines.append(row)
    return "\n".join(lines)


# ---- standstill_thresholds (experiments/standstill_thresholds.py) -------------------------------

def standstill_thresholds(data: dict) -> str:
    share = lambda v: "–" if v is None else f"{100 * v:.1f} %"
    lines = [f"| image change ≤ (levels) | standing frames taken (of {field(data, 'standing')}) | "
             f"crawling (of {field(data, 'crawling')}) | moving frames taken (of {field(data, 'moving')}) |",
             "|---|---|---|---|"]
    for r in field(data, "thresholds"):
        lines.append(f"| {r['threshold']:.2f} | {share(r['standing_taken'])} | {share(r['crawling_taken'])} | "
                     f"{r['moving_taken']} |")
    return "\n".join(lines)


TABLES = {"runs": runs, "runs_headline": runs_headline, "edges": edges, "spreads": spreads, "spread_check": spread_check, "damaged": damaged,
          "layer_bins": layer_bins, "distance_bias": distance_bias, "peers": peers, "latency_headline": latency_headline, "contention": contention,
          "wide_heads": wide_heads, "criteria": criteria, "splits": splits, "widening": widening,
          "standstill_thresholds": standstill_thresholds}
