r"""Reports of a sweep's rows (``nsmo sweep``): detection-rate curves with confidence intervals, latency, false alarms.

Functions on the rows (columns of NumPy arrays, :func:`read_rows`) that compute, and separate ones that draw:

* :func:`detection_curves` — per observer, link and magnitude: runs, detected within ``within`` s of the onset, the
  rate and its Wilson score interval (95 %), and the same over every link;
* :func:`smallest_detected` — the smallest magnitude from which every larger one is detected at ``rate`` or more;
* :func:`latency_table`, :func:`false_alarms_per_hour`, :func:`accuracy` — the latency distribution of the detected
  contacts, the false-alarm seconds per hour of contact-free motion, and the estimate's error RMS and half-pulse
  latency against the true disturbance, per observer on identical draws;
* :func:`isolation_table` — with an ``[isolation]`` table: per observer and link, over the contacts detected at
  ``min_ratio`` times the thresholds or more, how often the link is right and the estimate resolved, the point's and
  the force's errors (medians), and the same over the links from ``distal`` on;
* :func:`plot_detection` draws the curves; :func:`write_sweep_report` writes ``report.md``, ``detection.png`` and
  ``summary.json`` into the sweep folder.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .._files import atomic_write, atomic_write_text
from ..errors import ConfigError, NsmoError

__all__ = ["accuracy", "arrow", "detection_curves", "false_alarms_per_hour", "isolation_table", "isolation_text",
           "latency_table",
           "observer_winners",
           "observers_of", "plot_detection",
           "read_rows", "smallest_detected", "sweep_summary", "wilson", "write_sweep_report"]

#: The detection criterion of the reports: a flag within this long of the contact's onset, s.
WITHIN_S = 0.05
#: The detection rate :func:`smallest_detected` asks for.
RATE = 0.95
MAGNITUDE, GROUP = "p.event.force", "p.event.frame"


def arrow():
    """``(pyarrow, pyarrow.parquet)``, or an NsmoError saying how to install them (``nsmo[sweep]``)."""
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise NsmoError("a sweep's rows are Parquet files, written and read through pyarrow: "
                        "pip install 'nsmo[sweep]' (or pyarrow)") from None
    return pyarrow, pyarrow.parquet


def read_rows(folder) -> dict:
    """Every row saved in a sweep folder, as columns (NumPy arrays; strings as object arrays), sorted by index."""
    pa, pq = arrow()

    parts = sorted((Path(folder) / "rows").glob("part-*.parquet"))
    if not parts:
        return {}
    table = pa.concat_tables([pq.read_table(p) for p in parts])
    cols = {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}
    _, first = np.unique(cols["index"], return_index=True)    # sorted by index, each run once (a compaction that
    return {k: v[first] for k, v in cols.items()}             # stopped half-way leaves some twice)


def observers_of(rows: dict) -> list[str]:
    """The observers whose figures the rows hold, in column order."""
    return [c[:-len(".detected")] for c in rows if c.endswith(".detected")]


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a rate k/n (95 % for z = 1.96); (0, 1) for n = 0."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _valid(rows: dict) -> np.ndarray:
    """Runs that worked and had a contact."""
    return (rows["error"] == "") & (rows["contact_s"] > 0)


def detection_curves(rows: dict, *, within: float = WITHIN_S, magnitude: str = MAGNITUDE, group: str = GROUP) -> list:
    """Rows ``{observer, group, magnitude, runs, detected, rate, lo, hi}``: per observer, group (e.g. the link) and
    magnitude (e.g. the push's force), the runs with a contact, those detected within ``within`` s, the rate and its
    Wilson interval; ``group`` ``"all"`` pools the groups."""
    if magnitude not in rows:
        raise ConfigError("sweep rows", magnitude, None, "a swept magnitude column (a [grid] parameter)")
    ok = _valid(rows)
    mags = rows[magnitude]
    groups = rows[group] if group in rows else np.full(len(mags), "all", dtype=object)
    out = []
    for obs in observers_of(rows):
        hit = (rows[f"{obs}.detected"] > 0.5) & (rows[f"{obs}.latency_s"] <= within + 1e-9)
        for g in [*dict.fromkeys(groups.tolist()), "all"] if group in rows else ["all"]:
            sel_g = ok & ((groups == g) if g != "all" else True)
            for m in sorted(set(mags[ok].tolist())):
                sel = sel_g & (mags == m)
                n, k = int(sel.sum()), int((hit & sel).sum())
                lo, hi = wilson(k, n)
                out.append({"observer": obs, "group": g, "magnitude": float(m), "runs": n, "detected": k,
                            "rate": k / n if n else math.nan, "lo": lo, "hi": hi})
    return out


def smallest_detected(curves: list, rate: float = RATE) -> dict:
    """``{observer: {group: row of the curve or None}}``: the smallest magnitude whose rate, and every larger
    magnitude's, is at least ``rate`` (``None`` if even the largest misses it)."""
    out: dict = {}
    for c in curves:
        out.setdefault(c["observer"], {}).setdefault(c["group"], [])
        out[c["observer"]][c["group"]].append(c)
    for obs, groups in out.items():
        for g, rows in groups.items():
            rows = sorted(rows, key=lambda r: r["magnitude"])
            best = None
            for r in reversed(rows):
                if r["runs"] and r["rate"] >= rate:
                    best = r
                else:
                    break
            groups[g] = best
    return out


def latency_table(rows: dict) -> dict:
    """Per observer, the latency of the detected contacts (s): count, median, 90th and 99th percentile, largest."""
    ok = _valid(rows)
    out = {}
    for obs in observers_of(rows):
        lat = rows[f"{obs}.latency_s"][ok & (rows[f"{obs}.detected"] > 0.5)]
        out[obs] = {"detected": int(len(lat)), **({k: float(np.percentile(lat, q)) for k, q in
                                                   (("median", 50), ("p90", 90), ("p99", 99), ("max", 100))}
                                                  if len(lat) else {})}
    return out


def false_alarms_per_hour(rows: dict) -> dict:
    """Per observer, false-alarm seconds per hour of contact-free motion (after the warm-up), over every run."""
    ok = rows["error"] == ""
    quiet = float(rows["quiet_s"][ok].sum())
    return {obs: (float(rows[f"{obs}.false_alarm_s"][ok].sum()) / quiet * 3600.0 if quiet > 0 else math.nan)
            for obs in observers_of(rows)}


def accuracy(rows: dict) -> dict:
    """Per observer against the true disturbance: the median error RMS (N m) and the median half-pulse latency (s,
    onset to half the true peak on the most loaded joint), over the runs with a contact."""
    ok = _valid(rows)
    nan = np.full(len(ok), math.nan)

    def median(x):
        x = x[ok]
        return float(np.nanmedian(x)) if np.isfinite(x).any() else math.nan

    return {obs: {"rms_Nm_median": median(rows.get(f"{obs}.rms_Nm", nan)),      # a sweep may not keep these two
                  "half_s_median": median(rows.get(f"{obs}.half_s", nan))} for obs in observers_of(rows)}


def observer_winners(rows: dict) -> dict:
    """Per comparison (detection rate within 50 ms over every run with a contact, false alarms per hour, median
    latency, median error RMS, median half-pulse latency), the best observer and every observer's figure, as text:
    ``"kalman (0.81; smo 0.80, momentum 0.74)"``; ties name every observer that shares the best figure."""
    ok = _valid(rows)
    lat, acc, fa = latency_table(rows), accuracy(rows), false_alarms_per_hour(rows)
    figures = {
        f"detected within {WITHIN_S * 1e3:.0f} ms (share of all contacts; higher is better)": (
            {o: float(((rows[f"{o}.detected"] > 0.5) & (rows[f"{o}.latency_s"] <= WITHIN_S + 1e-9))[ok].mean())
             for o in observers_of(rows)}, max, ".3f"),
        "false alarms (s per hour of contact-free motion; lower is better)": (fa, min, ".1f"),
        "median latency of the detected contacts (ms; lower is better)": (
            {o: lat[o].get("median", math.nan) * 1e3 for o in lat}, min, ".1f"),
        "median error RMS against the true disturbance (N m; lower is better)": (
            {o: acc[o]["rms_Nm_median"] for o in acc}, min, ".4f"),
        "median half-pulse latency (ms; lower is better)": ({o: acc[o]["half_s_median"] * 1e3 for o in acc}, min, ".1f"),
    }
    out = {}
    for what, (vals, pick, spec) in figures.items():
        shown = {o: format(v, spec) for o, v in vals.items()}
        finite = [shown[o] for o, v in vals.items() if np.isfinite(v)]
        best = pick(finite, key=float) if finite else None
        names = [o for o in vals if shown[o] == best]
        others = ", ".join(f"{o} {shown[o]}" for o in vals if o not in names)
        out[what] = "–" if best is None else (", ".join(names) + f" ({best}" + (f"; {others})" if others else ", a tie)"))
    return out


def _isolation_stats(rows: dict, obs: str, sel: np.ndarray) -> dict:
    def med(x):
        x = x[np.isfinite(x)]
        return float(np.median(x)) if len(x) else math.nan

    c = {m: rows[f"{obs}.iso_{m}"][sel] for m in ("resolved", "link_ok", "point_err_m", "force_err", "angle_deg")}
    res = c["resolved"] > 0.5
    n = int(sel.sum())
    return {"contacts": n, "link_ok": float(c["link_ok"].mean()) if n else math.nan,
            "resolved": float(res.mean()) if n else math.nan,
            "point_err_m": med(c["point_err_m"]), "force_err": med(np.abs(c["force_err"])),
            "angle_deg": med(c["angle_deg"]),
            "resolved_link_ok": float(c["link_ok"][res].mean()) if res.any() else math.nan,
            "resolved_point_err_m": med(c["point_err_m"][res]), "resolved_force_err": med(np.abs(c["force_err"][res])),
            "resolved_angle_deg": med(c["angle_deg"][res])}


def isolation_table(rows: dict, *, min_ratio: float = 3.0, distal: int = 2) -> dict:
    """Contact isolation against the truth, per observer: ``{"by_link": {link index: figures}, "distal": figures}``
    over the runs whose contact the observer detected at ``min_ratio`` times its thresholds or more (links from index
    ``distal`` on, 0-based, in ``"distal"``). Figures: ``contacts``, the share with the link right (``link_ok``) and
    resolved, the medians of the point error (m), of the peak force's relative error and of the force's angle (°);
    and the same over the resolved estimates alone (``resolved_*``)."""
    ok = _valid(rows)
    out = {}
    for obs in observers_of(rows):
        if f"{obs}.iso_link_ok" not in rows:
            continue
        base = ok & (rows[f"{obs}.detected"] > 0.5) & (rows[f"{obs}.peak_ratio"] >= min_ratio) & (rows["link"] >= 0)
        links = sorted({int(x) for x in rows["link"][base]})
        out[obs] = {"by_link": {k: _isolation_stats(rows, obs, base & (rows["link"] == k)) for k in links},
                    "distal": _isolation_stats(rows, obs, base & (rows["link"] >= distal))}
    return out


def sweep_summary(rows: dict, meta: dict | None = None, run=None) -> dict:
    """The figures of ``summary.json``: runs done and failed, the smallest force detected, latency, false alarms,
    accuracy; with the sweep's record (``sweep.json``) and the call that ran it where given."""
    done = len(rows.get("index", []))
    failed = int(sum(1 for e in rows.get("error", []) if e))
    out = {"name": (meta or {}).get("name"), "runs": (meta or {}).get("runs"), "done": done, "failed": failed}
    if run is not None:
        out.update(engine=run.engine, workers=run.workers, ran=run.ran, wall_s=run.wall_s)
    if done and done > failed:
        if MAGNITUDE in rows:
            smallest = smallest_detected(detection_curves(rows))
            out["smallest_detected"] = {obs: {g: None if r is None else {k: r[k] for k in ("magnitude", "runs", "detected", "lo", "hi")}
                                              for g, r in groups.items()} for obs, groups in smallest.items()}
        out.update(latency_s=latency_table(rows), false_alarm_s_per_hour=false_alarms_per_hour(rows),
                   accuracy=accuracy(rows), run_s_median=float(np.median(rows["wall_s"])))
        if "link" in rows:
            out["isolation"] = {o: {"by_link": {str(k): v for k, v in t["by_link"].items()}, "distal": t["distal"]}
                                for o, t in isolation_table(rows).items()}
    return out


def _fmt(x, spec=".3g") -> str:
    return "–" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, spec)


def report_text(rows: dict, meta: dict | None = None, run=None) -> str:
    """``report.md``: the sweep's figures as Markdown tables (:func:`sweep_summary`)."""
    s = sweep_summary(rows, meta, run)
    lines = [f"# Sweep {s['name']}", "", f"{s['done']} of {s['runs']} runs done, {s['failed']} failed."]
    if "latency_s" not in s:
        return "\n".join(lines) + "\n"
    obs = list(s["latency_s"])
    if "smallest_detected" in s:
        groups = list(next(iter(s["smallest_detected"].values())))
        lines += ["", f"Smallest force detected in ≥ {RATE:.0%} of the runs within {WITHIN_S * 1e3:.0f} ms (and at "
                  "every larger force), with the detected share and its 95 % Wilson interval there:", "",
                  "| link | " + " | ".join(obs) + " |", "|---" * (len(obs) + 1) + "|"]
        for g in groups:
            cells = []
            for o in obs:
                r = s["smallest_detected"][o][g]
                cells.append("none" if r is None else f"{r['magnitude']:g} N ({r['detected']}/{r['runs']}, "
                                                      f"{r['lo']:.2f}–{r['hi']:.2f})")
            lines.append(f"| {g} | " + " | ".join(cells) + " |")
    lines += ["", "| observer | false alarms (s/h) | latency median / p90 / max (ms) | error RMS median (N m) | "
              "half-pulse latency median (ms) |", "|---|---|---|---|---|"]
    for o in obs:
        la, acc = s["latency_s"][o], s["accuracy"][o]
        lat = " / ".join(_fmt(la.get(k, math.nan) * 1e3, ".0f") for k in ("median", "p90", "max"))
        lines.append(f"| {o} | {_fmt(s['false_alarm_s_per_hour'][o], '.1f')} | {lat} | "
                     f"{_fmt(acc['rms_Nm_median'])} | {_fmt(acc['half_s_median'] * 1e3, '.0f')} |")
    if "isolation" in s:
        lines += ["", isolation_text(s["isolation"])]
    return "\n".join(lines) + "\n"


def _iso_cells(f: dict) -> str:
    pct = lambda x: "–" if not np.isfinite(x) else f"{100 * x:.0f} %"        # noqa: E731
    return (f"{f['contacts']} | {pct(f['link_ok'])} | {pct(f['resolved'])} | {_fmt(f['point_err_m'] * 100, '.1f')} | "
            f"{pct(f['force_err'])} | {_fmt(f['angle_deg'], '.1f')} | {pct(f['resolved_link_ok'])} | "
            f"{_fmt(f['resolved_point_err_m'] * 100, '.1f')} | {pct(f['resolved_force_err'])} | "
            f"{_fmt(f['resolved_angle_deg'], '.1f')} |")


def isolation_text(table: dict) -> str:
    """:func:`isolation_table`'s figures (as ``summary.json`` keeps them) as a Markdown table."""
    lines = ["Contact isolation (contacts detected at ≥ 3× the thresholds; links numbered from 1; medians; "
             "\"resolved\": the estimates that passed the checks):", "",
             "| observer | link | contacts | link right | resolved | point error (cm) | force error | angle (°) | "
             "resolved: link right | point (cm) | force | angle (°) |", "|---" * 12 + "|"]
    for obs, t in table.items():
        for k, f in t["by_link"].items():
            lines.append(f"| {obs} | {int(k) + 1} | " + _iso_cells(f))
        lines.append(f"| {obs} | **3 and beyond** | " + _iso_cells(t["distal"]))
    return "\n".join(lines)


def plot_detection(curves: list, path, title: str = "detection rate") -> Path:
    """The detection-rate curves, one panel per group, one line per observer with its Wilson interval."""
    from ._figure import save, subplots

    groups = list(dict.fromkeys(c["group"] for c in curves))
    observers = list(dict.fromkeys(c["observer"] for c in curves))
    ncols = min(3, len(groups))
    nrows = math.ceil(len(groups) / ncols)
    fig, axes = subplots(nrows, ncols, height=2.8)
    for ax, g in zip(axes.flat, groups):
        for o in observers:
            rs = sorted((c for c in curves if c["group"] == g and c["observer"] == o and c["runs"]),
                        key=lambda c: c["magnitude"])
            m = np.array([c["magnitude"] for c in rs])
            rate = np.array([c["rate"] for c in rs])
            err = np.clip([[c["rate"] - c["lo"] for c in rs], [c["hi"] - c["rate"] for c in rs]], 0.0, None)
            ax.errorbar(m, rate, yerr=err, marker="o", ms=3, capsize=2, label=o)
        ax.axhline(RATE, color="0.6", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_ylim(-0.03, 1.03)
        ax.set_title(str(g), fontsize=10)
        ax.set_ylabel("detected")
    for ax in list(axes.flat)[len(groups):]:
        ax.set_visible(False)
    axes.flat[0].legend()
    return atomic_write(path, lambda tmp: save(fig, tmp, title, xlabel="peak force [N]"), suffix=".png")


def write_sweep_report(folder, run=None) -> str:
    """Write ``report.md``, ``summary.json`` and (with a swept force) ``detection.png`` into a sweep folder from its
    rows; returns the report's text."""
    folder = Path(folder)
    meta_path = folder / "sweep.json"
    if not meta_path.is_file():
        raise ConfigError(str(folder), "--report", str(folder), "a sweep folder (it has no sweep.json)")
    meta = json.loads(meta_path.read_text())
    rows = read_rows(folder)
    text = report_text(rows, meta, run)
    atomic_write_text(folder / "report.md", text)
    atomic_write_text(folder / "summary.json", json.dumps(sweep_summary(rows, meta, run), indent=2) + "\n")
    if rows and MAGNITUDE in rows and _valid(rows).any():
        plot_detection(detection_curves(rows), folder / "detection.png",
                       f"{meta.get('name')}: detected within {WITHIN_S * 1e3:.0f} ms")
    return text
