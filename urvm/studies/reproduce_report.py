"""The paper's reported figures and claims, and the reproduction's report text (``report.md``,
the terminal headline, the readings table): pure functions of a ``summary.json`` dict.

Split from :mod:`urvm.studies.reproduce` (which runs the study and re-exports these names).
"""

from __future__ import annotations

import math

from urvm.studies.output import fmt

#: The paper's three claims a readings row judges (sections 4.3-4.4), key -> the claim.
CLAIMS = {
    "combined_best_position": "the combined controller has the smallest position error area of the three (Fig. 10)",
    "combined_best_orientation": "the combined controller has the smallest orientation error area of the three (Fig. 10)",
    "smc_better_than_hinf": "the SMC has smaller position and orientation error areas than H-infinity (Fig. 7; "
                            "\"slightly\" is not judged: the paper gives no number, the percentages are shown)",
}

#: Identifier of the summary.json layout (docs/results.md).
SUMMARY_SCHEMA = "urvm.reproduce/1"

#: What Soylu, Buckham & Podhorodeski report (sections 4.3 and 4.4). Quoted, never computed with.
PAPER = {
    "source": "Soylu, Buckham & Podhorodeski, sections 4.3-4.4",
    "hinf": {"gamma": 0.2955, "order": 17},
    "improvements": {
        "smc": {"position_pct": 35.0, "orientation_pct": 47.0},
        "hinf": {"position_pct": 49.0, "orientation_pct": 49.0},
    },
    "claims": {
        "combined_best": "the combined H-infinity-sliding-mode controller outperforms the other two (Fig. 10)",
        "smc_better_than_hinf": "the sliding-mode controller gives slightly better performance than H-infinity (Fig. 7)",
    },
}

_PAPER_FIGURES = {
    "fig4": "Figure 4: Forces and moments occur at the connection point due to the manipulator motion.",
    "fig5": "Figure 5: The compensation forces and moments.",
    "fig6": "Figure 6: the URV's translational motion along X, Y and Z axis with respect to the earth reference "
            "frame with the sliding mode controller off and on, respectively.",
    "fig7": "Figure 7: Position and orientation error of the URV due to the manipulator disturbance forces and moments "
            "(H-infinity controller).",
    "fig9": "Figure 9: Position and orientation error of the URV ... for the combined H-infinity-sliding-mode controller.",
    "fig10": "Figure 10: Euclidean norm of position and orientation error for each controller.",
}


# ------------------------------------------------------------------------------ report
def headline(summary: dict) -> list[str]:
    """A few lines for a terminal: our gamma, order, improvements and ranking beside the paper's."""
    comp, paper, hinf = summary["comparison"], summary["paper"], summary["hinf"]
    ref = comp.get("reference")
    lines = [f"H-infinity: gamma {fmt(hinf.get('gamma'), '.4g')} (paper {paper['hinf']['gamma']}), "
             f"order {fmt(hinf.get('order'), 'd')} (paper {paper['hinf']['order']})"]
    for other in ("smc", "hinf"):
        imp = comp["improvements"].get(other)
        if imp is None:
            continue
        pp = paper["improvements"][other]
        lines.append(f"{ref} over {other}: position {fmt(imp['position_pct'], '+.1f')} % (paper {pp['position_pct']:.0f} %), "
                     f"orientation {fmt(imp['orientation_pct'], '+.1f')} % (paper {pp['orientation_pct']:.0f} %)")
    for w in ("position", "orientation"):
        lines.append(f"ranking by {w} error area: " + " < ".join(comp["ranking"][w]))
    agree = {k: v for k, v in summary["agreement"].items() if isinstance(v, bool)}
    differ = [k for k, v in agree.items() if not v]
    if agree:
        lines.append("the paper's ranking holds" if not differ else "differs from the paper: " + ", ".join(differ))
    if summary.get("reading"):
        lines.append(f"reading: {summary['reading']}")
    for row in summary.get("readings", []):
        if len(summary["readings"]) > 1:
            lines.append(f"  {row['reading']}: " + ", ".join(f"{k} {fmt(v)}" for k, v in row["holds"].items()))
    return lines


def _pct(d, key):
    return fmt((d or {}).get(key), "+.1f")


def readings_table(rows: list[dict]) -> list[str]:
    """The readings table of report.md (markdown lines)."""
    lines = ["| reading | H∞ γ | H∞ order (running) | outer γ | comb/smc pos | comb/smc ori | comb/hinf pos | "
             "comb/hinf ori | smc/hinf pos | smc/hinf ori | combined best pos | combined best ori | SMC better than H∞ |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        h, c, imp, ok = row.get("hinf") or {}, row.get("combined") or {}, row.get("improvements", {}), row["holds"]
        name = f"**`{row['reading']}`**" if row.get("selected") else f"`{row['reading']}`"
        if row.get("runs") and row["runs"][0].endswith("+ff"):
            name += " (+ff runs)"
        lines.append(
            f"| {name} | {fmt(h.get('gamma'), '.4g')} | {fmt(h.get('order'), 'd')} ({fmt(h.get('running_order'), 'd')}) | "
            f"{fmt(c.get('gamma'), '.4g')} | "
            + " | ".join(_pct(imp.get(k), f"{w}_pct") for k in ("combined_over_smc", "combined_over_hinf", "smc_over_hinf")
                         for w in ("position", "orientation"))
            + " | " + " | ".join(fmt(ok.get(k)) for k in CLAIMS) + " |"
        )
    return lines


def integrator_text(note: dict | None) -> list[str]:
    """The near-integrator of w_p over the run, in words, from :func:`integrator_note`."""
    if not note or note.get("custom_weight"):
        return []
    T = note["duration_s"]
    lines = [
        f"The performance weight w_p = 10(s+10)/(1000s+1) has its pole at s = {note['w_p_pole']:.4g} 1/s, a time constant "
        f"of {note['w_p_time_constant_s']:.4g} s. Over the {T:g} s run a mode at that pole keeps "
        f"exp({note['w_p_pole']:.4g} × {T:g}) = {note['w_p_mode_kept_over_run']:.3f} of its value: it acts as an integrator, "
        f"and |w_p| is {note['w_p_gain_dc']:.4g} at s = 0 and still {note['w_p_gain_at_1_over_T']:.4g} at ω = 1/T: the design "
        "asks for integral action against a steady error, which it can provide only through modes that slow.",
    ]
    if note.get("slowest_closed_loop_pole") is not None:
        lines.append(f"The slowest pole of the design's closed loop (the augmented plant's, weights included) is at "
                     f"s = {note['slowest_closed_loop_pole']:.3g} 1/s"
                     + (" (w_p's own pole)." if abs(note["slowest_closed_loop_pole"] - note["w_p_pole"]) < 1e-9 else "."))
    if note.get("loop_slowest_pole") is not None:
        tc = note.get("loop_time_constant_s")
        lines.append(
            f"The slowest pole of the vehicle–controller loop G–K (without the weights) is at s = {note['loop_slowest_pole']:.3g} 1/s"
            + (f" (time constant {tc:.4g} s)" if tc else "")
            + f": in {T:g} s that mode completes {100 * note['loop_mode_settled_over_run']:.2g} % of its way. A steady input "
            "disturbance (the pilot's steady reaction torque) excites it, and what the loop removes of it through that "
            "mode it removes at that rate: "
            + ("over the run the integral action has had time to act." if note["loop_mode_settled_over_run"] > 0.95 else
               "over the run the integral action has not had the time to finish, and against that disturbance the loop "
               "behaves largely as a finite-gain one.")
        )
    if note.get("hinf_orientation_peak_rad") is not None:
        lines.append(
            f"In the H∞ run the orientation error peaks at {math.degrees(note['hinf_orientation_peak_rad']):.3g}° "
            f"(t = {note['hinf_orientation_t_peak_s']:.3g} s) and ends at {math.degrees(note['hinf_orientation_final_rad']):.3g}° "
            f"({100 * note['hinf_orientation_final_rad'] / note['hinf_orientation_peak_rad']:.3g} % of the peak)."
            if note["hinf_orientation_peak_rad"] > 0 else "In the H∞ run the orientation error stays zero."
        )
    return lines


def render_report(summary: dict) -> str:
    """``report.md`` from a summary: our numbers and figures next to the paper's."""
    sc = summary["scenario"]
    runs = summary["runs"]
    comp = summary["comparison"]
    paper = summary["paper"]
    hinf = summary["hinf"]
    ref = comp.get("reference") or sc.get("reference_controller")
    lines = [
        f"# Reproduction of Soylu, Buckham & Podhorodeski, section 4 — scenario `{sc['name']}`",
        "",
        f"{sc.get('description', '')}",
        "",
        f"Simulated {sc['duration']:g} s per run (dt {sc['dt']:g} s, control period {sc['control_dt']:g} s), "
        f"model error: added mass {sc['model_error']['added_mass']:+.0%}, drag {sc['model_error']['damping']:+.0%}; "
        f"urvm {summary['urvm_version']}; total wall time {summary.get('wall_time_s', 0):.1f} s with "
        f"{summary['workers']} worker(s) on {summary['machine']['cpu']} ({summary['machine']['cores']} cores).",
        "",
        "Every urvm number below is computed from the runs in `runs/`; the paper's column is quoted from its text.",
        "",
    ]
    if summary.get("reading"):
        lines += [f"## The reading: `{summary['reading']}`", "",
                  "The interpretive choices of this run (`urvm/studies/readings.py`; docs/reproduction.md):", "",
                  "| choice | option | the paper's words |", "| --- | --- | --- |"]
        for c in summary.get("reading_choices", []):
            words = "the text is silent" if c["silent"] else " / ".join(f"\"{q}\"" for q in c["quotes"])
            lines.append(f"| {c['choice']} | `{c['option']}`{'' if c['is_paper'] else ' (not the paper reading)'} | "
                         f"{words.replace('|', '/')} |")
        lines.append("")
    lines += [
        "## The paper's numbers and ours",
        "",
        "| quantity | paper | urvm |",
        "| --- | --- | --- |",
        f"| H∞ performance level γ | {paper['hinf']['gamma']} | {fmt(hinf.get('gamma'), '.4g')} |",
        f"| H∞ controller order | {paper['hinf']['order']} | {fmt(hinf.get('order'), 'd')} |",
    ]
    for other in ("smc", "hinf"):
        imp = comp["improvements"].get(other, {})
        for w in ("position", "orientation"):
            lines.append(
                f"| improvement of {ref} over {other}, {w} error area | {paper['improvements'][other][f'{w}_pct']:.0f} % | "
                f"{fmt(imp.get(f'{w}_pct'), '.1f')} % |"
            )
    agree = summary["agreement"]
    for w in ("position", "orientation"):
        lines.append(f"| combined controller best ({w}) | yes | {fmt(agree.get(f'combined_best_{w}'))} |")
    for w in ("position", "orientation"):
        lines.append(f"| SMC better than H∞ ({w}) | yes (\"slightly\") | {fmt(agree.get(f'smc_better_than_hinf_{w}'))} |")
    lines += [
        "",
        "Improvement = 100 (1 − area of the combined run / area of the other run), the areas being ∫‖e‖dt under "
        "the curves of Fig. 10 (section 4.4).",
        "",
        "## Every run",
        "",
        "| run | ∫‖e_p‖dt [m·s] | peak ‖e_p‖ [m] | final ‖e_p‖ [m] | ∫‖e_o‖dt [rad·s] | peak ‖e_o‖ [deg] | "
        "RMS ‖F_cmd‖ [N] | RMS ‖M_cmd‖ [N·m] | peak ‖F_cmd‖ [N] | peak ‖M_cmd‖ [N·m] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, run in runs.items():
        m = run["metrics"]
        if m is None:
            lines.append(f"| {name} | diverged: {run['diverged']['message']} |" + " |" * 8)
            continue
        p, o, c = m["position_error"], m["orientation_error"], m["command"]
        lines.append(
            f"| {name} | {p['area_m_s']:.4g} | {p['peak_m']:.4g} | {p['final_m']:.4g} | {o['area_rad_s']:.4g} | "
            f"{math.degrees(o['peak_rad']):.4g} | {c['force']['rms_N']:.4g} | {c['moment']['rms_Nm']:.4g} | "
            f"{c['force']['peak_N']:.4g} | {c['moment']['peak_Nm']:.4g} |"
        )
    lines += ["", "Ranking by position error area (best first): " + ", ".join(comp["ranking"]["position"]),
              "", "Ranking by orientation error area (best first): " + ", ".join(comp["ranking"]["orientation"]), ""]
    if comp["improvements"]:
        lines += [f"### Improvement of {ref} over each run", "", "| over | position [%] | orientation [%] |", "| --- | --- | --- |"]
        for other, imp in comp["improvements"].items():
            lines.append(f"| {other} | {fmt(imp['position_pct'], '.1f')} | {fmt(imp['orientation_pct'], '.1f')} |")
        lines.append("")
    if comp.get("improvements_with_feedforward"):
        lines += [f"### Improvement of {ref}+ff over each run with the feedforward", "",
                  "| over | position [%] | orientation [%] |", "| --- | --- | --- |"]
        for other, imp in comp["improvements_with_feedforward"].items():
            lines.append(f"| {other} | {fmt(imp['position_pct'], '.1f')} | {fmt(imp['orientation_pct'], '.1f')} |")
        lines.append("")
    if comp["feedforward"]:
        lines += ["### What the coupling feedforward adds", "", "| controller | position [%] | orientation [%] |",
                  "| --- | --- | --- |"]
        for base, imp in comp["feedforward"].items():
            lines.append(f"| {base} → {base}+ff | {fmt(imp['position_pct'], '.1f')} | {fmt(imp['orientation_pct'], '.1f')} |")
        lines.append("")
    first = next((r["metrics"] for r in runs.values() if r["metrics"] is not None), None) or {}
    if first.get("junction"):
        lines += ["### Junction wrench (Fig. 4)", "", "| run | arm | RMS ‖F‖ [N] | peak ‖F‖ [N] | RMS ‖M‖ [N·m] | peak ‖M‖ [N·m] |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for name, run in runs.items():
            for arm, j in (run["metrics"] or {}).get("junction", {}).items():
                lines.append(f"| {name} | {arm} | {j['force']['rms_N']:.4g} | {j['force']['peak_N']:.4g} | "
                             f"{j['moment']['rms_Nm']:.4g} | {j['moment']['peak_Nm']:.4g} |")
        lines.append("")
    if hinf.get("gamma") is not None:
        d_on = bool((sc.get("gains") or {}).get("hinf", {}).get("input_disturbance"))
        lines += ["## H∞ alone" + (" with the d channel" if d_on else ""), "",
                  f"γ {fmt(hinf.get('gamma'), '.4g')}, order {fmt(hinf.get('order'), 'd')} synthesized, "
                  f"{fmt(hinf.get('running_order'), 'd')} running, slowest closed-loop pole "
                  f"{fmt(hinf.get('max_pole_real'), '.3g')} 1/s (run `{hinf.get('from_run')}`)"
                  + (": the design an earlier reproduction synthesized from the same inputs, loaded from the "
                     "design store (`URVM_CACHE_DIR=off` synthesizes it again)." if hinf.get("design_store") else ".")
                  , ""]
        lines += integrator_text(summary.get("hinf_integrator")) + [""]
    if summary.get("readings"):
        lines += ["## Readings", "",
                  "Each reading is a complete set of interpretive choices (`urvm/studies/readings.py`); "
                  "`paper/<choice>=<option>` is the `paper` reading with one choice changed. Percentages: "
                  "100 (1 − area A / area B) of the error areas (Fig. 10); `comb/smc` = combined over SMC. Claims "
                  "(sections 4.3-4.4): " + "; ".join(f"{k}: {v}" for k, v in summary["claims"].items()) + ". The runs "
                  "without the feedforward are judged when a reading has them. γ and order: the H∞ controller alone; "
                  "outer γ: the combined controller's outer design. Selected reading in bold; the figures are its.", ""]
        lines += readings_table(summary["readings"]) + [""]
        diverged_r = [(row["reading"], n, d) for row in summary["readings"] for n, d in row.get("diverged", {}).items()]
        if diverged_r:
            lines += ["Runs that diverged (the simulator stopped them; their error areas count as infinite, so no "
                      "percentage is computed against them): " + "; ".join(f"`{r}`: `{n}` ({d['message']})" for r, n, d in diverged_r),
                      ""]
        warned_r = [(row["reading"], n) for row in summary["readings"] for n in row.get("warnings", {})]
        if warned_r:
            lines += ["Runs whose controller design warned: " + ", ".join(f"`{r}`: `{n}`" for r, n in warned_r) + "", ""]
    lines += ["## Figures", "",
              "The paper's figures are not reproduced here (only its text is available); each of ours is shown under the "
              "paper's caption.", ""]
    for key, file in summary["figures"].items():
        lines += [f"**Paper, {_PAPER_FIGURES.get(key, key)}**", "", f"![{key}]({file})", ""]
    warned = {n: r["controller_warnings"] for n, r in runs.items() if r.get("controller_warnings")}
    if warned:
        lines += ["## Warnings from the controller designs", ""]
        for n, ws in warned.items():
            lines += [f"- `{n}`: " + " / ".join(w.replace("\n", " ") for w in ws)]
        lines.append("")
    if summary.get("replays"):
        lines += ["## Replays", ""] + [f"- [{n}]({f})" for n, f in summary["replays"].items()] + [""]
    return "\n".join(lines)
