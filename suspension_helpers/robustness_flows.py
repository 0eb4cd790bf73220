"""Notebook 11's steps, one call each, as :mod:`suspension_helpers.flows` holds the other notebooks':
from the table of a sweep of the quarter car's GA-CB problem over seeds, bump speeds, bump
heights and objective variants (``sweep.run_sweep``; one row a GA run), the spread of the
optimum over the seeds, its figure, the findings and results.json.
"""
from __future__ import annotations

import time

from IPython.display import display

from . import objectives, plotting, report
from .notebook_outputs import save_figure, write_results

VARIABLES = ["ks", "cs", "kp", "ki", "kd"]


def spread_over_seeds(ok):
    """Every problem (variant, speed, height) over the seeds of the finished runs *ok*: the
    optimal J's min, median, max and spread ``(max - min) / |median|``, how far each variable
    moves as a share of its Table 1 range, and how many runs still pay a penalty; shown."""
    width = {v: objectives.BOUNDS[v][1] - objectives.BOUNDS[v][0] for v in VARIABLES}
    groups = ok.groupby(["variant", "road_speed", "road_height"])
    summary = groups["J"].agg(["min", "median", "max"])
    summary["J spread"] = (summary["max"] - summary["min"]) / summary["median"].abs()
    for v in VARIABLES:
        summary[f"{v} moves (share of range)"] = groups[v].agg(lambda x: (x.max() - x.min()) / width[v])
    summary["runs paying a penalty"] = groups["penalty"].agg(lambda x: int((x > 1e-9).sum()))
    display(report.titled(summary, "Every problem over the seeds: the optimal J (min, median, max, spread) and how far "
                                   "each variable moves", "variant · speed [m/s] · height [m]"))
    return summary


def robustness_figure(ok, output_dir) -> None:
    """The optimal J and each variable against bump speed, for each height and variant."""
    fig = plotting.robustness_figure(ok, VARIABLES, title="GA-CB quarter car: the optimum over seeds, speeds and bump heights")
    display(save_figure(fig, output_dir, "robustness",
                        alt="Optimal cost J and optimal Ks, Cs, Kp, Ki, Kd of the quarter car's GA-CB problem against bump speed, one panel per quantity, for each bump height and objective variant, over the seeds"))


def robustness_conclusion(table, summary, seeds, bump_heights, variants, inputs, output_dir, started) -> None:
    """Notebook 11's closing: the largest and the median spread of the optimal J over the seeds
    (its key finding), how far each variable moves, the problems whose optima still pay a
    penalty, the median optimal J against speed, the failed runs; shown, and results.json."""
    ok, failed = table[table["status"] == "ok"], table[table["status"] != "ok"]
    findings = []
    worst = summary["J spread"].idxmax()
    findings.append(
        f"Over {seeds} seeds the optimal J of the same problem varies by at most "
        f"{100 * summary['J spread'].max():.1f} % of its median (variant {worst[0]}, {worst[1]:g} m/s, "
        f"{worst[2]:g} m bump) and by {100 * summary['J spread'].median():.1f} % in the median problem.")
    for v in VARIABLES:
        column = f"{v} moves (share of range)"
        findings.append(f"Between seeds the optimal {v} moves over {100 * summary[column].median():.0f} % of its "
                        f"Table 1 range in the median problem, up to {100 * summary[column].max():.0f} %.")
    penalised = summary["runs paying a penalty"].groupby(level=["variant", "road_speed"]).sum()
    runs_per_group = seeds * len(bump_heights)
    for (variant, speed), count in penalised.items():
        if count:
            met = runs_per_group - count
            findings.append(f"{variant}, {speed:g} m/s: {count} of {runs_per_group} optima still violate a constraint "
                            "(their J includes a penalty)"
                            + (f"; the other {met} meet every limit" if met else "; no run found a design that meets every limit")
                            + (" (under the printed variant the wheel limit |Zu| <= 0.07 m cannot hold on a bump higher "
                               "than 0.07 m)." if variant == "printed" else "."))
    for variant in variants:
        part = ok[ok["variant"] == variant]
        trend = part.groupby("road_speed")["J"].median()
        findings.append(f"{variant}: the median optimal J goes from {trend.iloc[0]:.4g} at {trend.index[0]:g} m/s "
                        f"to {trend.iloc[-1]:.4g} at {trend.index[-1]:g} m/s (all heights and seeds).")
    if len(failed):
        findings.append(f"{len(failed)} of {len(table)} runs failed; their errors are listed above.")
    display(report.markdown(findings))

    results = {
        "findings": findings, "key_findings": findings[:1],
        "headline": {"GA runs": int(len(table)), "GA runs that finished": int(len(ok)),
                     "largest spread of the optimal J over the seeds, (max - min) / median [%]": 100 * float(summary["J spread"].max()),
                     "median spread of the optimal J over the seeds [%]": 100 * float(summary["J spread"].median())},
        "summary": {" / ".join(map(str, k)): row for k, row in summary.to_dict(orient="index").items()},
        "runs": ok[["seed", "road_speed", "road_height", "variant", "J"] + VARIABLES].to_dict(orient="records"),
        "run_time_s": time.perf_counter() - started,
    }
    write_results(output_dir, "11_robustness", results, inputs=inputs)
