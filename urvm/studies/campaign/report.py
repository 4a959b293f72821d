"""The report of a campaign: ``report.md`` and its figures, computed from ``results.parquet``.

``write_report(out_dir)`` writes::

    out_dir/report.md                what was run, distributions, paired improvements,
                                     worst cases with the command that reproduces each,
                                     failures, sensitivities
    out_dir/fig_error_areas.png      box plots of the position and orientation error areas per controller
    out_dir/fig_sensitivity.png      each error area against each varied parameter (one colour per controller)

Statistics (all over the runs with status ``ok``):

* quantiles by linear interpolation (``numpy.quantile``);
* the **paired improvement** of the reference controller (the base scenario's
  ``reference_controller``) over another one on the same case (sample and grid point), as in
  the paper's section 4.4: ``100 (1 - area_ref / area_other)`` percent;
* the **sensitivity** of a metric to a parameter is Spearman's rank correlation ``rho``, the
  Pearson correlation of the ranks (ties get their mean rank), computed per controller; ``n/a``
  when the parameter or the metric does not vary. ``rho`` near +1: the metric grows with the
  parameter.

Only matplotlib's Agg canvas is used (no pyplot state, no display needed).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from urvm.studies.output import fmt, write_report as _write_text

__all__ = ["REPORT_METRICS", "spearman", "write_report"]

#: Metrics the report discusses: column -> label with unit.
REPORT_METRICS = {
    "position_error.area_m_s": "position error area (m·s)",
    "orientation_error.area_rad_s": "orientation error area (rad·s)",
    "position_error.peak_m": "peak position error (m)",
    "orientation_error.peak_rad": "peak orientation error (rad)",
    "command.force.rms_N": "RMS commanded force (N)",
    "command.moment.rms_Nm": "RMS commanded moment (N·m)",
}
_AREAS = ("position_error.area_m_s", "orientation_error.area_rad_s")


# ------------------------------------------------------------------------------ statistics
def _ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n, ties given their mean rank."""
    order = np.argsort(x, kind="mergesort")
    ranks = np.empty(len(x), dtype=float)
    sx = x[order]
    i = 0
    while i < len(x):
        j = i
        while j + 1 < len(x) and sx[j + 1] == sx[i]:
            j += 1
        ranks[order[i : j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    return ranks


def spearman(x, y) -> float:
    """Spearman's rank correlation of two samples (NaN pairs dropped); NaN when one is constant.

    >>> round(spearman([1, 2, 3, 4], [10, 20, 25, 100]), 12)
    1.0
    >>> round(spearman([1, 2, 3], [3, 2, 1]), 12)
    -1.0
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if len(x) < 3:
        return math.nan
    rx, ry = _ranks(x), _ranks(y)
    rx -= rx.mean()
    ry -= ry.mean()
    den = math.sqrt(float(rx @ rx) * float(ry @ ry))
    if den == 0:
        return math.nan
    return float(rx @ ry) / den


def _fmt_param(v) -> str:
    if isinstance(v, float):
        return format(v, ".4g")
    return str(v)


# ------------------------------------------------------------------------------ figures
def _canvas(width, height):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _maybe_log(ax, arrays) -> None:
    """A log y axis when the values span more than a factor 20 (e.g. no control next to controlled runs)."""
    values = [np.asarray(a, dtype=float) for a in arrays]
    values = np.concatenate([v[np.isfinite(v)] for v in values]) if values else np.array([])
    if len(values) and values.min() > 0 and values.max() / values.min() > 20:
        ax.set_yscale("log")


def _fig_areas(ok, controllers, path: Path) -> None:
    fig = _canvas(4.0 + 0.9 * len(controllers), 4.2)
    for k, (col, label) in enumerate(((c, REPORT_METRICS[c]) for c in _AREAS)):
        ax = fig.add_subplot(1, 2, k + 1)
        data = [ok.loc[ok["controller"] == c, col].dropna().to_numpy() if col in ok else np.array([]) for c in controllers]
        ax.boxplot([d if len(d) else [np.nan] for d in data], showfliers=True)
        ax.set_xticks(range(1, len(controllers) + 1), controllers, rotation=30, ha="right")
        for i, d in enumerate(data):
            if len(d):
                jitter = np.linspace(-0.12, 0.12, len(d)) if len(d) > 1 else np.zeros(1)
                ax.plot(i + 1 + jitter, d, ".", ms=3, alpha=0.5, color="tab:blue")
        _maybe_log(ax, data)
        ax.set_title(label, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Error areas per controller (one point per run)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)


def _fig_sensitivity(ok, controllers, params, path: Path) -> None:
    fig = _canvas(8.0, 2.3 * max(len(params), 1) + 0.6)
    colours = [f"C{i}" for i in range(10)]
    for r, p in enumerate(params):
        for k, col in enumerate(_AREAS):
            ax = fig.add_subplot(len(params), 2, 2 * r + k + 1)
            for i, c in enumerate(controllers):
                sub = ok[ok["controller"] == c]
                if col in sub:
                    ax.plot(sub[p].to_numpy(dtype=float), sub[col].to_numpy(dtype=float), ".", color=colours[i % 10],
                            label=c, ms=4)
            if col in ok:
                _maybe_log(ax, [ok[col].to_numpy(dtype=float)])
            ax.set_xlabel(p, fontsize=8)
            ax.set_ylabel(REPORT_METRICS[col], fontsize=7)
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
            if r == 0 and k == 0:
                ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)


# ------------------------------------------------------------------------------ report
def _meta(out_dir: Path, table) -> dict:
    import pyarrow.parquet as pq

    meta = {}
    path = out_dir / "results.parquet"
    if path.is_file():
        md = pq.read_schema(path).metadata or {}
        meta = json.loads(md.get(b"urvm", b"{}"))
    if table is not None:
        for key in ("param_columns", "metric_columns", "scenario_arg"):
            if key in table.attrs:
                meta.setdefault(key, table.attrs[key])
    return meta


def _numeric(df, col) -> bool:
    import pandas as pd

    return col in df and pd.api.types.is_numeric_dtype(df[col])


def _command(meta: dict, row) -> str:
    from urvm.studies.campaign.spec import reproduce_command

    command = reproduce_command(meta.get("scenario_arg") or "paper", row["controller"], json.loads(row["overrides"] or "[]"))
    if row.get("engine") == "compiled":  # the run's own engine, so that the command gives its numbers bit for bit
        command += " --engine compiled"
    return command


def _engines(df) -> str:
    """``compiled`` / ``python``, and how many runs fell back to the Python loop."""
    if "engine" not in df:
        return "python"
    asked = sorted(set(df["engine"]) - {""}) or ["none (no run computed)"]
    text = ", ".join(f"`{e}`" for e in asked)
    if "engine_used" in df:
        fell = int(((df["engine"] == "compiled") & (df["engine_used"] == "python")).sum())
        if fell:
            text += f" ({fell} runs the compiled engine cannot run went to the python loop; see their warnings)"
    return text


def write_report(out_dir, table=None) -> Path:
    """Write ``report.md`` and its figures for the campaign in ``out_dir``; return the report's path.

    Parameters
    ----------
    out_dir : path
        A campaign's output folder (it holds ``results.parquet``).
    table : pandas.DataFrame, optional
        The table, if already in memory (default: read ``results.parquet``).
    """
    from urvm.studies.campaign.results import read_results

    out = Path(out_dir)
    df = read_results(out) if table is None else table
    meta = _meta(out, table)
    camp = meta.get("campaign") or {}
    params = [p for p in meta.get("param_columns") or df.attrs.get("param_columns", []) if p in df]
    numeric_params = [p for p in params if _numeric(df, p) and df[p].nunique(dropna=True) > 1]
    controllers = list(dict.fromkeys(df["controller"]))
    ok = df[df["status"] == "ok"]
    failed = df[df["status"] != "ok"]
    ref = meta.get("reference_controller")

    lines = [f"# Campaign `{camp.get('name', '?')}`", ""]
    if camp.get("description"):
        lines += [camp["description"], ""]
    n_cases = df.groupby(["sample", "grid_index"]).ngroups
    lines += [
        f"* base scenario: `{meta.get('scenario_arg', camp.get('scenario'))}`"
        + (f" with `{' '.join(camp.get('overrides', []))}`" if camp.get("overrides") else ""),
        f"* controllers: {', '.join(f'`{c}`' for c in controllers)}",
        f"* runs: {len(df)} ({len(ok)} ok, {len(failed)} failed) = {n_cases} cases x {len(controllers)} controllers; "
        f"{camp.get('samples', '?')} samples, seed {camp.get('seed', '?')}",
        f"* engine: {_engines(df)}",
        f"* table: `results.parquet` (one row per run; schema in docs/campaigns.md), urvm {meta.get('urvm_version', '?')}",
        "",
    ]
    walls = df["wall_s"].to_numpy(dtype=float) if "wall_s" in df else np.array([])
    walls = walls[np.isfinite(walls)]
    if len(walls):
        shared = df[df["design_key"] != ""] if "design_key" in df else df.iloc[:0]
        designs = shared.drop_duplicates("design_key")["design_s"].to_numpy(dtype=float)
        designs = designs[np.isfinite(designs)]
        lines += [f"Run wall time: median {fmt(np.median(walls))} s, max {fmt(walls.max())} s, total {fmt(walls.sum(), '.1f')} s"
                  + (f"; {len(designs)} shared controller designs, {fmt(designs.sum(), '.1f')} s in all." if len(designs) else "."),
                  ""]
    last = meta.get("last_invocation") or {}
    if last:
        lines += [f"Last invocation: {last.get('new_runs', 0)} runs computed, {last.get('skipped', 0)} found in `parts/`, "
                  f"{last.get('designs', 0)} controller designs, {last.get('workers', 0)} workers, "
                  f"{fmt(last.get('wall_s'), '.1f')} s.", ""]

    # --- what varied
    vary, grid = camp.get("vary") or {}, camp.get("grid") or {}
    if vary or grid or "random_seed" in params:
        lines += ["## Variations", "", "| key | how | observed range |", "| --- | --- | --- |"]
        for key, spec in vary.items():
            how = spec.get("distribution", "uniform") + " " + ", ".join(f"{k} {v}" for k, v in spec.items() if k != "distribution")
            lines.append(f"| `{key}` | {how} | {_range(df, key)} |")
        for key, values in grid.items():
            lines.append(f"| `{key}` | grid {values} | {len(values)} values |")
        if "random_seed" in params and "random_seed" not in vary:
            lines.append("| `random_seed` | one per sample, from the campaign seed | |")
        lines.append("")

    # --- distributions
    lines += ["## Error areas per controller", "",
              "| controller | ok | failed | position area (m·s) median | p90 | max | orientation area (rad·s) median | p90 | max |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c in controllers:
        sub = ok[ok["controller"] == c]
        cells = [f"`{c}`", str(len(sub)), str(int((failed["controller"] == c).sum()))]
        for col in _AREAS:
            v = sub[col].dropna().to_numpy() if col in sub else np.array([])
            cells += [fmt(np.quantile(v, q)) if len(v) else "n/a" for q in (0.5, 0.9)] + [fmt(v.max()) if len(v) else "n/a"]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    if len(ok) and all(c in ok for c in _AREAS):
        _fig_areas(ok, controllers, out / "fig_error_areas.png")
        lines += ["![error areas](fig_error_areas.png)", ""]

    # --- paired improvements (section 4.4 on every case)
    if ref in controllers and len(controllers) > 1 and len(ok):
        lines += [f"## Improvement of `{ref}` over the others, case by case", "",
                  "`100 (1 - area_ref / area_other)` on the same sample and grid point (positive: "
                  f"`{ref}` has the smaller area), as in the paper's section 4.4.", "",
                  "| over | cases | position % median | min | max | better in | orientation % median | min | max | better in |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        piv = {col: ok.pivot_table(index=["sample", "grid_index"], columns="controller", values=col, aggfunc="first")
               for col in _AREAS if col in ok}
        for c in controllers:
            if c == ref:
                continue
            cells, n = [f"`{c}`"], 0
            for col in _AREAS:
                p = piv.get(col)
                if p is None or ref not in p or c not in p:
                    cells += ["n/a"] * 4
                    continue
                pair = p[[ref, c]].dropna()
                pair = pair[pair[c] != 0]
                imp = 100.0 * (1.0 - pair[ref].to_numpy() / pair[c].to_numpy())
                n = len(imp)
                if n:
                    cells += [fmt(np.median(imp), ".1f"), fmt(imp.min(), ".1f"), fmt(imp.max(), ".1f"),
                              f"{int((imp > 0).sum())}/{n}"]
                else:
                    cells += ["n/a"] * 4
            cells.insert(1, str(n))
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")

    # --- worst cases
    k = int(camp.get("worst_cases", 5))
    if k > 0 and len(ok) and _AREAS[0] in ok:
        lines += ["## Worst cases", "",
                  f"The {k} runs with the largest position error area per controller, and the command that reproduces "
                  "each one alone.", ""]
        for c in controllers:
            sub = ok[ok["controller"] == c].sort_values(_AREAS[0], ascending=False).head(k)
            if not len(sub):
                continue
            lines += [f"### `{c}`", "", "| run | position area (m·s) | orientation area (rad·s) | "
                      + " | ".join(f"`{p}`" for p in params) + " |", "| --- | --- | --- |" + " --- |" * len(params)]
            for _, row in sub.iterrows():
                lines.append(f"| {int(row['index'])} | {fmt(row[_AREAS[0]])} | {fmt(row.get(_AREAS[1]))} | "
                             + " | ".join(_fmt_param(row[p]) for p in params) + " |")
            lines += ["", "```sh"] + [_command(meta, row) for _, row in sub.iterrows()] + ["```", ""]

    # --- failures
    if len(failed):
        lines += ["## Failed runs", "", f"{len(failed)} runs failed; each is recorded with its error and did not stop the "
                  "campaign. Runs lost by the cluster are retried by the next invocation; the others only with "
                  "`rerun_failed=True`.", ""]
        for _, row in failed.head(50).iterrows():
            err = str(row["error"]).strip().replace("\n", " ")
            lines += [f"* run {int(row['index'])} `{row['controller']}`: {err[:300]}", "",
                      f"  `{_command(meta, row)}`", ""]
        if len(failed) > 50:
            lines += [f"... and {len(failed) - 50} more (see the `error` column of the table).", ""]

    # --- sensitivity
    if numeric_params and len(ok):
        metrics = [m for m in REPORT_METRICS if m in ok]
        lines += ["## Sensitivity", "",
                  "Spearman rank correlation of each metric with each varied parameter, per controller "
                  "(+1: the metric grows with the parameter; n/a: no variation).", ""]
        for c in controllers:
            sub = ok[ok["controller"] == c]
            if len(sub) < 3:
                continue
            lines += [f"**`{c}`** ({len(sub)} runs)", "", "| parameter | " + " | ".join(REPORT_METRICS[m] for m in metrics) + " |",
                      "| --- |" + " --- |" * len(metrics)]
            for p in numeric_params:
                lines.append(f"| `{p}` | " + " | ".join(fmt(spearman(sub[p], sub[m]), "+.2f") for m in metrics) + " |")
            lines.append("")
        _fig_sensitivity(ok, controllers, numeric_params, out / "fig_sensitivity.png")
        lines += ["![sensitivity](fig_sensitivity.png)", ""]

    path = out / "report.md"
    _write_text(path, "\n".join(lines).rstrip() + "\n")
    return path


def _range(df, key) -> str:
    if not _numeric(df, key):
        return ""
    v = df[key].dropna().to_numpy(dtype=float)
    return f"{v.min():.4g} .. {v.max():.4g}" if len(v) else ""
