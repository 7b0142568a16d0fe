#!/usr/bin/env python3
"""Tables of the paper-reproduction and reduced-horizon study (standard library only).

  horizon_table.py stress  DIR...          stress.json of `fgscaffold stress` run folders -> markdown + CSV
  horizon_table.py ingrowth DIR...         ingrowth at days 30/60/90/120/150 of `evaluate` folders
  horizon_table.py bands DIR...            mean pore stimulus-band fractions over day windows
  horizon_table.py curves DIR... --svg F   ingrowth curves of the runs with the paper's points
  horizon_table.py rings DIR...            ingrowth by radius (regional.csv rings): centre r < 3.75 mm,
                                           middle 3.75-7.5 mm (facing the marrow canal), outer 7.5-10.5 mm
                                           (facing the cortical wall), at days 30/60/90/150
  horizon_table.py seeds DIR...            mean and sample SD over every replicate of the runs, per design
  horizon_table.py horizon DIR...          ingrowth at the horizons, Spearman rho against day 150, time
                                           per horizon (from the run's progress log, see --logs)
  horizon_table.py tornado ROOT --base DIR one-at-a-time sensitivity: ingrowth at --day of ROOT/<factor>_low/<d>
                                           and ROOT/<factor>_high/<d> against DIR/<d>, per design (--designs),
                                           factors by largest effect; --svg F draws one tornado per design

Every subcommand prints a markdown table and, with --csv FILE, writes the same numbers as CSV.
Run folders are named by their design (the evaluation.json / stress.json "design" field).
"""
import argparse
import csv
import json
import math
import os
import re
import sys


def read_json(path):
    with open(path) as f:
        return json.load(f)


def read_timeseries(folder):
    """Rows of replicate 0 of timeseries.csv, keyed by day (int) -> dict of floats."""
    rows = {}
    with open(os.path.join(folder, "timeseries.csv")) as f:
        for r in csv.DictReader(f):
            if int(r["replicate"]) != 0:
                continue
            rows[int(r["day"])] = {k: float(v) for k, v in r.items() if v != ""}
    return rows


def write_csv(path, header, rows):
    if not path:
        return
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out)


def fmt(x, nd=1):
    return f"{x:.{nd}f}"


# --- ranks and Spearman ---------------------------------------------------------------------------

def average_ranks(values):
    """Ranks 1..n, ties given the mean of the ranks they span."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        mean_rank = (i + j) / 2.0 + 1.0
        for k in range(i, j + 1):
            ranks[order[k]] = mean_rank
        i = j + 1
    return ranks


def pearson(a, b):
    n = len(a)
    ma, mb = sum(a) / n, sum(b) / n
    sab = sum((x - ma) * (y - mb) for x, y in zip(a, b))
    saa = sum((x - ma) ** 2 for x in a)
    sbb = sum((y - mb) ** 2 for y in b)
    if saa == 0.0 or sbb == 0.0:
        return float("nan")
    return sab / math.sqrt(saa * sbb)


def spearman(a, b):
    """Spearman rho as the Pearson correlation of the average ranks (correct with ties)."""
    return pearson(average_ranks(a), average_ranks(b))


# --- progress log: elapsed seconds at each day ----------------------------------------------------

DAY_RE = re.compile(r"day (\d+)/(\d+)\s+ingrowth\s+[-0-9.]+ %\s+elapsed ([0-9.]+) s")


def elapsed_by_day(log_path):
    """Day -> seconds since the day loop started, from `evaluate`'s progress lines (non-tty mode)."""
    out = {}
    if not log_path or not os.path.exists(log_path):
        return out
    with open(log_path, errors="replace") as f:
        for line in f.read().replace("\r", "\n").split("\n"):
            m = DAY_RE.search(line)
            if m:
                out[int(m.group(1))] = float(m.group(3))
    return out


# --- subcommands ----------------------------------------------------------------------------------

def cmd_stress(args):
    header = ["run", "element mm", "scaffold max", "scaffold p99.9", "scaffold p99", "element max",
              "element p99.9", "element p99", "peak quadrant", "peak height mm", "free dofs", "CG iterations",
              "solve s"]
    rows = []
    for d in args.dirs:
        s = read_json(os.path.join(d, "stress.json"))
        sv, ev, so = s["scaffold_von_mises"], s["element_von_mises"], s["solver"]
        name = os.path.basename(d.rstrip("/"))
        if s.get("design", name) != name and not name.startswith(s["design"]):  # a variant design
            name = s["design"]
        rows.append([name, s["element_mm"], fmt(sv["max_MPa"]), fmt(sv["p999_MPa"]),
                     fmt(sv["p99_MPa"]), fmt(ev["max_MPa"]), fmt(ev["p999_MPa"]), fmt(ev["p99_MPa"]),
                     sv["peak_quadrant"], fmt(sv["peak_height_mm"]) if "peak_height_mm" in sv else "-",
                     so["free_dofs"], so["iterations"], fmt(so["solve_s"])])
    print(md_table(header, rows))
    write_csv(args.csv, header, rows)


PAPER_INGROWTH = {  # mechanobiology.md section 1, read off the paper's Figure 6 (approximate)
    "axial_type2": [3.5, 21, 39, 59, 77],
    "axial_uniform": [3.5, 17, 35, 52, 69],
    "axial_type1": [3.5, 14, 28, 43, 60],
}


def paper_ingrowth(name):
    """The paper's points of a design, or of the design a variant is named after ("axial_type1_cellgraded")."""
    return next((v for k, v in PAPER_INGROWTH.items() if name == k or name.startswith(k + "_")), None)


def cmd_ingrowth(args):
    days = [30, 60, 90, 120, 150]
    header = ["design"] + [f"d{d}" for d in days] + ["immature d150", "paper d30-d150"]
    if args.solves:
        header.append("fe_solves")
    rows = []
    for d in args.dirs:
        ev = read_json(os.path.join(d, "evaluation.json"))
        ts = read_timeseries(d)
        name = ev["design"]
        paper = paper_ingrowth(name)
        base = os.path.basename(d.rstrip("/"))
        if base not in (name, "."):
            name += f" ({base})"
        else:  # a folder per variant holding one folder per design: name the variant
            name += f" ({run_label(d)})"
        paper_s = ("3–4 / " + " / ".join(fmt(p, 0) for p in paper[1:])) if paper else "radial: close to each other"
        nd = args.digits
        rows.append([name] + [fmt(ts[day]["ingrowth_percent"], nd) if day in ts else "-" for day in days] +
                    [fmt(ts[150]["immature_percent"], nd) if 150 in ts else "-", paper_s] +
                    ([str(ev["fe_solves"])] if args.solves else []))
    print(md_table(header, rows))
    write_csv(args.csv, header, rows)


BANDS = ["resorption", "mature_bone", "immature_bone", "cartilage", "fibrous"]


def cmd_bands(args):
    windows = [(int(a), int(b)) for a, b in (w.split("-") for w in args.windows.split(","))]
    header = ["design", "days"] + BANDS + ["mean S"]
    rows = []
    for d in args.dirs:
        ev = read_json(os.path.join(d, "evaluation.json"))
        ts = read_timeseries(d)
        for a, b in windows:
            # Band fractions are meaningful on the FE-update days; average over those in the window.
            sel = [r for day, r in ts.items() if a <= day <= b and r.get("fe_update", 0) > 0 and
                   "pore_band_fibrous" in r]
            if not sel:
                sel = [r for day, r in ts.items() if a <= day <= b and "pore_band_fibrous" in r]
            if not sel:
                continue
            mean = lambda k: sum(r[k] for r in sel) / len(sel)
            base = os.path.basename(d.rstrip("/"))
            label = ev["design"] + ("" if base in (ev["design"], ".") else f" ({base})")
            rows.append([label, f"{a}-{b}"] + [fmt(100 * mean("pore_band_" + k)) for k in BANDS] +
                        [fmt(mean("mean_stimulus_pores"), 4)])
    print("band fractions in % of pore elements, mean over the FE updates in each window")
    print(md_table(header, rows))
    write_csv(args.csv, header, rows)


def cmd_horizon(args):
    horizons = [int(h) for h in args.horizons.split(",")]
    ref = max(horizons)
    names, values, times, setups = [], {h: [] for h in horizons}, {h: [] for h in horizons}, []
    for d in args.dirs:
        ev = read_json(os.path.join(d, "evaluation.json"))
        ts = read_timeseries(d)
        names.append(ev["design"])
        log = os.path.join(args.logs, args.log_name.format(design=ev["design"])) if args.logs else None
        el = elapsed_by_day(log)
        tim = ev.get("timing_s", {})
        setups.append(tim.get("setup", float("nan")))
        for h in horizons:
            values[h].append(ts[h]["ingrowth_percent"])
            times[h].append(el.get(h, float("nan")))
    header = ["design"] + [f"d{h}" for h in horizons]
    rows = [[n] + [fmt(values[h][i]) for h in horizons] for i, n in enumerate(names)]
    print(f"ingrowth [% of pore volume] at each horizon, {len(names)} designs")
    print(md_table(header, rows))
    write_csv(args.csv, header, rows)

    def mean_finite(xs):
        xs = [x for x in xs if not math.isnan(x)]
        return sum(xs) / len(xs) if xs else float("nan")

    # Time: the runs share a loaded machine, so their absolute wall times scatter; the fraction of a
    # run's own 150-day day loop spent up to day h is the robust figure. Reduced-horizon cost =
    # setup + day loop up to h (outputs excluded).
    header2 = ["horizon [days]", f"Spearman rho vs d{ref}", "same best design", "top-3 overlap",
               "day loop up to h, s (median)", "fraction of the full day loop (median)",
               "est. s at the median full run"]
    rows2 = []
    best_ref = max(range(len(names)), key=lambda i: values[ref][i])
    top3_ref = set(sorted(range(len(names)), key=lambda i: -values[ref][i])[:3])

    def median(xs):
        xs = sorted(x for x in xs if not math.isnan(x))
        if not xs:
            return float("nan")
        m = len(xs) // 2
        return xs[m] if len(xs) % 2 else 0.5 * (xs[m - 1] + xs[m])

    full_med = median([times[ref][i] + setups[i] for i in range(len(names))])
    for h in horizons:
        rho = spearman(values[h], values[ref])
        best = max(range(len(names)), key=lambda i: values[h][i])
        top3 = set(sorted(range(len(names)), key=lambda i: -values[h][i])[:3])
        frac = median([times[h][i] / times[ref][i] for i in range(len(names))])
        rows2.append([h, fmt(rho, 3), "yes" if best == best_ref else f"no ({names[best]})",
                      f"{len(top3 & top3_ref)}/3", fmt(median(times[h])), fmt(frac, 2),
                      fmt(median(setups) + frac * (full_med - median(setups)))])
    print()
    print(md_table(header2, rows2))
    print(f"median setup (closure + lattice) {fmt(median(setups))} s; median full run (setup + 150-day loop) "
          f"{fmt(full_med)} s")
    if args.rho_csv:
        write_csv(args.rho_csv, header2, rows2)


COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f"]


def cmd_curves(args):
    """SVG of the ingrowth curves of the given runs, with the paper's points for the axial designs."""
    W, H, L, R, T, B = 760, 480, 70, 190, 40, 60
    series = []
    for d in args.dirs:
        ev = read_json(os.path.join(d, "evaluation.json"))
        ts = read_timeseries(d)
        days = sorted(ts)
        series.append((ev["design"], days, [ts[k]["ingrowth_percent"] for k in days]))
    xmax = max(max(s[1]) for s in series)
    ymax = max(80.0, max(max(s[2]) for s in series))
    ymax = 10.0 * math.ceil(ymax / 10.0)
    X = lambda x: L + (W - L - R) * x / xmax
    Y = lambda y: H - B - (H - T - B) * y / ymax
    o = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" '
         f'font-size="12"><rect width="{W}" height="{H}" fill="white"/>',
         f'<text x="{L}" y="22" font-size="14">Bone ingrowth (mature bone, % of scaffold pore volume); '
         f'markers: paper (approx.)</text>']
    for k in range(0, int(xmax) + 1, 30):
        o.append(f'<line x1="{X(k):.1f}" y1="{Y(0):.1f}" x2="{X(k):.1f}" y2="{Y(ymax):.1f}" stroke="#ddd"/>'
                 f'<text x="{X(k):.1f}" y="{Y(0) + 16:.1f}" text-anchor="middle">{k}</text>')
    for k in range(0, int(ymax) + 1, 10):
        o.append(f'<line x1="{X(0):.1f}" y1="{Y(k):.1f}" x2="{X(xmax):.1f}" y2="{Y(k):.1f}" stroke="#ddd"/>'
                 f'<text x="{X(0) - 6:.1f}" y="{Y(k) + 4:.1f}" text-anchor="end">{k}</text>')
    o.append(f'<text x="{(X(0) + X(xmax)) / 2:.1f}" y="{H - 20}" text-anchor="middle">day</text>')
    for i, (name, days, vals) in enumerate(series):
        c = COLOURS[i % len(COLOURS)]
        dash = ' stroke-dasharray="6,3"' if name.startswith("radial") else ""
        pts = " ".join(f"{X(x):.1f},{Y(y):.1f}" for x, y in zip(days, vals))
        o.append(f'<polyline points="{pts}" fill="none" stroke="{c}" stroke-width="2"{dash}/>')
        for j, pv in enumerate(paper_ingrowth(name) or []):
            o.append(f'<circle cx="{X(30 * (j + 1)):.1f}" cy="{Y(pv):.1f}" r="4" fill="none" stroke="{c}" '
                     f'stroke-width="2"/>')
        ly = T + 20 + 20 * i
        o.append(f'<line x1="{W - R + 15}" y1="{ly}" x2="{W - R + 45}" y2="{ly}" stroke="{c}" '
                 f'stroke-width="2"{dash}/><text x="{W - R + 50}" y="{ly + 4}">{name}</text>')
    o.append("</svg>")
    with open(args.svg, "w") as f:
        f.write("\n".join(o) + "\n")
    print(f"wrote {args.svg}")


RING_GROUPS = [("centre", 0.0, 3.75), ("middle", 3.75, 7.5), ("outer", 7.5, 1e9)]


def run_label(d):
    """The variant of a run folder <variant>/<design>: its parent's name."""
    return os.path.basename(os.path.dirname(os.path.abspath(d)))


def cmd_rings(args):
    days = [30, 60, 90, 150]
    header = ["run"] + [f"d{d} {g}" for d in days for g in ["all"] + [n for n, _, _ in RING_GROUPS]]
    rows = []
    for d in args.dirs:
        pore, mature = {}, {}
        with open(os.path.join(d, "regional.csv")) as f:
            for r in csv.DictReader(f):
                if r["kind"] != "ring" or int(r["replicate"]) != 0:
                    continue
                day, lo = int(r["day"]), float(r["lo_mm"])
                for name, a, b in [("all", 0.0, 1e9)] + RING_GROUPS:
                    if a <= lo < b:
                        pore[day, name] = pore.get((day, name), 0) + int(r["pore_sites"])
                        mature[day, name] = mature.get((day, name), 0) + int(r["mature_sites"])
        row = [f"{os.path.basename(d.rstrip('/'))} ({run_label(d)})"]
        for day in days:
            for name in ["all"] + [n for n, _, _ in RING_GROUPS]:
                p = pore.get((day, name), 0)
                row.append(fmt(100.0 * mature[day, name] / p) if p else "-")
        rows.append(row)
    print(md_table(header, rows))
    write_csv(args.csv, header, rows)


def cmd_seeds(args):
    days = [30, 60, 90, 120, 150]
    by_design = {}
    for d in args.dirs:
        ev = read_json(os.path.join(d, "evaluation.json"))
        with open(os.path.join(d, "timeseries.csv")) as f:
            for r in csv.DictReader(f):
                key = (ev["design"], d, int(r["replicate"]))
                by_design.setdefault(ev["design"], {}).setdefault(key, {})[int(r["day"])] = float(
                    r["ingrowth_percent"])
    header = ["design", "replicates"] + [f"d{d} mean" for d in days] + [f"d{d} SD" for d in days]
    rows = []
    for name, reps in by_design.items():
        row_m, row_s = [], []
        for day in days:
            v = [ts[day] for ts in reps.values() if day in ts]
            if len(v) < 2:
                row_m.append(fmt(v[0]) if v else "-")
                row_s.append("-")
                continue
            m = sum(v) / len(v)
            row_m.append(fmt(m))
            row_s.append(fmt(math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)), 2))
        rows.append([name, str(len(reps))] + row_m + row_s)
    print(md_table(header, rows))
    write_csv(args.csv, header, rows)


def cmd_tornado(args):
    """Ingrowth change at args.day of each factor's low and high level against the baseline run."""
    root = args.dirs[0]
    designs = args.designs.split(",")
    factors = sorted({n.rsplit("_", 1)[0] for n in os.listdir(root) if n.endswith(("_low", "_high"))})

    def at_day(folder):
        ts = read_timeseries(folder)
        return ts[args.day]["ingrowth_percent"] if args.day in ts else None

    header = ["design", "factor", "low", "high", f"baseline d{args.day}", f"d{args.day} low", f"d{args.day} high",
              "largest |change|"]
    rows, panels = [], []
    for d in designs:
        base = at_day(os.path.join(args.base, d))
        bars = []
        for f in factors:
            v = {lv: (at_day(os.path.join(root, f"{f}_{lv}", d)) if os.path.isdir(os.path.join(root, f"{f}_{lv}", d))
                      else None) for lv in ("low", "high")}
            if v["low"] is None and v["high"] is None:
                continue
            dl = v["low"] - base if v["low"] is not None else 0.0
            dh = v["high"] - base if v["high"] is not None else 0.0
            bars.append((f, dl, dh, v))
        bars.sort(key=lambda b: -max(abs(b[1]), abs(b[2])))
        for f, dl, dh, v in bars:
            rows.append([d, f, fmt(dl, 2) if v["low"] is not None else "-", fmt(dh, 2) if v["high"] is not None else "-",
                         fmt(base), fmt(v["low"]) if v["low"] is not None else "-",
                         fmt(v["high"]) if v["high"] is not None else "-", fmt(max(abs(dl), abs(dh)), 2)])
        panels.append((d, base, bars))
    print(md_table(header, rows))
    write_csv(args.csv, header, rows)
    if args.svg:
        write_tornado_svg(args.svg, panels, args.day)


def write_tornado_svg(path, panels, day):
    """One tornado per design: bars of the change in ingrowth [points] at the low (blue) and high (orange) level."""
    row_h, L, R, T, pw = 22, 150, 30, 50, 330
    nmax = max((len(b) for _, _, b in panels), default=1)
    H = T + row_h * nmax + 60
    W = L + (pw + L) * len(panels) + R - L
    span = max([0.5] + [max(abs(b[1]), abs(b[2])) for _, _, bars in panels for b in bars])
    span = math.ceil(span * 2) / 2
    o = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="DejaVu Sans, sans-serif" font-size="12">',
         f'<rect width="{W}" height="{H}" fill="white"/>',
         f'<text x="{W / 2}" y="20" text-anchor="middle" font-size="15">Change in day-{day} ingrowth [percentage points], '
         'one value at a time: <tspan fill="#1f77b4">low</tspan> / <tspan fill="#ff7f0e">high</tspan> level</text>']
    for i, (d, base, bars) in enumerate(panels):
        x0 = L + i * (pw + L)
        X = lambda v: x0 + pw / 2 + (pw / 2) * v / span
        o.append(f'<text x="{x0 + pw / 2}" y="{T - 12}" text-anchor="middle" font-size="13">{d} (baseline {base:.1f} %)</text>')
        for k, (f, dl, dh, v) in enumerate(bars):
            y = T + k * row_h
            o.append(f'<text x="{x0 - 6}" y="{y + 15}" text-anchor="end">{f.replace("_", " ")}</text>')
            for val, colour, off in ((dl, "#1f77b4", 2), (dh, "#ff7f0e", 11)):
                a, b = sorted((X(0), X(val)))
                o.append(f'<rect x="{a:.1f}" y="{y + off}" width="{max(b - a, 0.5):.1f}" height="8" fill="{colour}"/>')
        yb = T + row_h * nmax + 4
        o.append(f'<line x1="{X(0):.1f}" y1="{T - 4}" x2="{X(0):.1f}" y2="{yb}" stroke="black"/>')
        o.append(f'<line x1="{x0}" y1="{yb}" x2="{x0 + pw}" y2="{yb}" stroke="black"/>')
        for t in (-span, -span / 2, 0, span / 2, span):
            o.append(f'<line x1="{X(t):.1f}" y1="{yb}" x2="{X(t):.1f}" y2="{yb + 4}" stroke="black"/>')
            o.append(f'<text x="{X(t):.1f}" y="{yb + 17}" text-anchor="middle">{t:+.1f}</text>')
    o.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(o) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("stress", "ingrowth", "bands", "horizon", "curves", "rings", "seeds", "tornado"):
        p = sub.add_parser(name)
        p.add_argument("dirs", nargs="+")
        p.add_argument("--csv", default="")
        if name == "ingrowth":
            p.add_argument("--digits", type=int, default=1, help="decimals of the ingrowth values")
            p.add_argument("--solves", action="store_true", help="add each run's FE solves (evaluation.json)")
        if name == "bands":
            p.add_argument("--windows", default="6-30,31-60,61-90,91-150")
        if name == "horizon":
            p.add_argument("--horizons", default="30,45,60,90,150")
            p.add_argument("--logs", default="", help="folder holding the runs' progress logs")
            p.add_argument("--log-name", default="eval_{design}.log", help="a run's log file in --logs")
            p.add_argument("--rho-csv", default="")
        if name == "curves":
            p.add_argument("--svg", required=True)
        if name == "tornado":
            p.add_argument("--base", required=True, help="folder of the baseline runs, one per design")
            p.add_argument("--designs", required=True, help="comma-separated design folders")
            p.add_argument("--day", type=int, default=60)
            p.add_argument("--svg", default="")
    args = ap.parse_args()
    {"stress": cmd_stress, "ingrowth": cmd_ingrowth, "bands": cmd_bands, "horizon": cmd_horizon,
     "curves": cmd_curves, "rings": cmd_rings, "seeds": cmd_seeds, "tornado": cmd_tornado}[args.cmd](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
