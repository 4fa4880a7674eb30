"""Terminal rendering of plans and comparisons (text only; no planning here)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["table", "plan_summary", "comparison_table", "job_summary"]

MAX_ROWS = 20  # a terminal summary is read in seconds; the full list is in the JSON report


def table(headers: Sequence[str], rows: Sequence[Sequence[str]], left: frozenset[int] = frozenset({0})) -> str:
    """A plain aligned text table: columns in ``left`` left-aligned, the others right-aligned."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(headers)]

    def line(cells: Sequence[str]) -> str:
        return "  ".join(
            c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths))
        ).rstrip()

    return "\n".join([line(headers), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def _num(value: float | None, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def _angle_lines(report: dict[str, Any]) -> list[str]:
    """The pass angle (and how "auto" chose it) and the headland rounds, when the report has them."""
    out = []
    auto = report.get("pass_angle_auto")
    if auto is not None:
        out.append(
            f"  pass angle       {auto['chosen_deg']:.1f} deg (auto: about {auto['estimated_time_s']:.0f} s, "
            f"{auto['estimated_passes']} passes; {auto['default_deg']:g} deg: about "
            f"{auto['default_estimated_time_s']:.0f} s, {auto['default_estimated_passes']} passes)"
        )
    elif "pass_angle_deg" in report:
        out.append(f"  pass angle       {report['pass_angle_deg']:.1f} deg")
    if report.get("headland_rounds") or report.get("headland_notes"):
        out.append(f"  headland         {report['headland_rounds']} round(s) flown")
        out += [f"  headland         {note}" for note in report.get("headland_notes", [])]
    return out


def plan_summary(report: dict[str, Any], all_obstacles: Sequence[str]) -> str:
    """Five-second summary of one plan report: a small table, then the details."""
    avoided = report["avoided_obstacles"]
    not_avoided = [n for n in all_obstacles if n not in avoided]
    small = report["small_obstacles"]
    circled = report.get("circled_polygon_zones", [])
    cut = [n for n in report.get("polygon_zones", []) if n not in circled]
    head = [
        [
            "sprayed path L",
            f"{report['path_length_m']:.2f} m",
            f"{report['length_increase_pct']:+.2f} % vs obstacle-free",
        ],
        ["flown in all", f"{report['total_length_m']:.2f} m", f"turns {report['turn_length_m']:.2f} m"],
        ["flight time", f"{report['flight_time_s']:.1f} s", f"{report['speed_changes']} speed changes"],
    ]
    if "flown_time_s" in report:
        head.append(["flown time", f"{report['flown_time_s']:.1f} s", "as ArduCopter flies it: S-curves, corners"])
    head += [
        ["S (paper)", f"{report['overlap_skip_area_m2']:.2f} m^2", "area between path and pre-planned lines"],
    ]
    if "field_area_m2" in report:
        head += [
            ["field", f"{report['field_area_m2']:.0f} m^2", ""],
            [
                "kept out",
                f"{report['kept_out_area_m2']:.0f} m^2",
                f"zones and holes (obstacles {report['obstacle_area_m2']:.0f} m^2, "
                f"{report['obstacle_grown_area_m2']:.0f} m^2 with their distances)",
            ],
            ["target", f"{report['sprayable_target_m2']:.0f} m^2", "sprayable: field less kept out"],
        ]
    if "coverage_pct" in report:
        head += [
            ["coverage", f"{report['coverage_pct']:.2f} %", f"of {report['target_area_m2']:.0f} m^2 target"],
            ["skip", f"{report['skip_area_m2']:.2f} m^2", "target left unsprayed"],
            *(
                [["field coverage", f"{report['field_coverage_pct']:.2f} %", "of the whole field"]]
                if "field_coverage_pct" in report
                else []
            ),
            ["overlap", f"{report['overlap_area_m2']:.2f} m^2", "extra layers on the target"],
            [
                "outside",
                f"{report['outside_area_m2']:.2f} m^2",
                f"spray off the field ({report['spray_control']} control)",
            ],
        ]
    if "mission_items" in report:
        head.append(
            [
                "mission items",
                str(report["mission_items"]),
                f"fence {report['fence_items']}, rally {report['rally_items']}"
                + (
                    f" (inclusion <= {report['fence_inclusion_beyond_m']:.1f} m beyond the flight area)"
                    if report.get("fence_inclusion_beyond_m") is not None
                    else ""
                ),
            ]
        )
    if report.get("fence_left_out"):
        from ..mission.fence import RISK

        left = report["fence_left_out"]
        head.append(
            ["fence left out", str(len(left)), ", ".join(left[:MAX_ROWS]) + ("" if len(left) <= MAX_ROWS else ", ...")]
        )
        head.append(["", "", f"not in the fence (it is full), biggest risk first: {RISK}"])
    lines = [
        f"{report['mission']}: {report['method']} detours, {report['turning_strategy']} turns",
        "",
        table(["", "value", ""], head, frozenset({0, 2})),
        "",
        f"  passes           {report['pass_count']}, flown {_order(report['pass_order'])}",
        *_angle_lines(report),
        f"  avoided          {', '.join(avoided) or 'none'}"
        + (f" (small-obstacle model: {', '.join(small)})" if small else ""),
        f"  not in the way   {', '.join(n for n in not_avoided if n not in cut) or 'none'}",
        *([f"  cut out          {', '.join(cut)} (passes end a turn before the outline)"] if cut else []),
        *(
            [f"  circled          {', '.join(circled)} (no route with them cut out: detoured by the enclosing circle)"]
            if circled
            else []
        ),
        *([f"  area warning     {report['area_warning']}"] if report.get("area_warning") else []),
        f"  objective f      {report['objective']:.6f} ({report['search']} search, {report['evaluations']} evaluations"
        + (", optimal)" if report["optimal"] else ")"),
        f"  planned in       {1000 * report['planning_time_s']:.1f} ms",
    ]
    if report["detours"]:
        rows = [
            [
                d["name"],
                str(d["pass_index"]),
                str(d["cluster"]),
                d["side"],
                d["relation"],
                _num(d["extra_length_m"], ".4f"),
                _num(d["area_m2"], ".4f"),
            ]
            for d in report["detours"][:MAX_ROWS]
        ]
        lines += ["", table(["detour", "pass", "cluster", "side", "relation", "extra m", "S m^2"], rows)]
        if len(report["detours"]) > MAX_ROWS:
            lines.append(f"... and {len(report['detours']) - MAX_ROWS} more detours (see --json)")
    multi = [c for c in report["clusters"] if len(c["obstacles"]) > 1]
    if multi:
        rows = [
            [
                str(c["id"]),
                str(c["pass_index"]),
                ", ".join(c["obstacles"]),
                "/".join(c["sides"]),
                f"{c['extra_length_m']:.4f}",
                f"{c['area_m2']:.4f}",
            ]
            for c in multi[:MAX_ROWS]
        ]
        lines += ["", table(["cluster", "pass", "obstacles", "sides", "extra m", "S m^2"], rows)]
    return "\n".join(lines)


def coverage_table(rows: Sequence[dict[str, Any]]) -> str:
    """True coverage per detour method and spray control."""
    body = [
        [
            r["method"],
            r["spray_control"],
            f"{r['path_length_m']:.2f}",
            f"{r['overlap_skip_area_m2']:.2f}",
            f"{r['skip_area_m2']:.2f}",
            f"{r['overlap_area_m2']:.2f}",
            f"{r['outside_area_m2']:.2f}",
            f"{r['coverage_pct']:.2f} %",
        ]
        for r in rows
    ]
    return table(
        ["method", "spray", "L (m)", "S (m^2)", "skip m^2", "overlap m^2", "outside m^2", "coverage"],
        body,
        frozenset({0, 1}),
    )


def _order(order: Sequence[int]) -> str:
    text = " ".join(str(i) for i in order[:24])
    return text + (" ..." if len(order) > 24 else "")


def turning_table(rows: Sequence[dict[str, Any]]) -> str:
    """The turning strategies side by side."""
    body = []
    for r in rows:
        if not r["fits"]:
            body.append([r["strategy"], "-", "-", "-", "-", "does not fit: " + r["reason"].split(": ", 1)[-1]])
            continue
        body.append(
            [
                r["strategy"],
                f"{r['total_length_m']:.2f}",
                f"{r['turn_length_m']:.2f}",
                str(r["speed_changes"]),
                f"{r['flight_time_s']:.1f}",
                _order(r["pass_order"]),
            ]
        )
    return table(
        ["strategy", "total (m)", "turns (m)", "speed changes", "time (s)", "pass order"], body, frozenset({0, 5})
    )


def comparison_table(rows: Sequence[dict[str, Any]]) -> str:
    """The paper's Section 4.2 comparison."""
    body = [
        [
            r["method"],
            f"{r['path_length_m']:.2f}",
            f"{r['length_increase_pct']:+.2f} %",
            f"{r['overlap_skip_area_m2']:.2f}",
            "-" if r["method"] == "traditional" or r["s_reduction_pct"] is None else f"{r['s_reduction_pct']:.1f} %",
            "-"
            if r["method"] == "traditional" or r["s_change_vs_traditional_pct"] is None
            else f"{r['s_change_vs_traditional_pct']:+.1f} %",
        ]
        for r in rows
    ]
    note = "S reduction: the paper's convention (S_trad - S) / S; S vs trad: (S - S_trad) / S_trad."
    return table(["method", "L (m)", "vs obstacle-free", "S (m^2)", "S reduction", "S vs trad"], body) + "\n" + note


def job_summary(report: dict[str, Any]) -> str:
    """Litres, hectares and time of the job, and its sorties one line each."""
    lines = [""]
    if "litres_total" in report:
        lines.append(
            f"  spray            {report['litres_total']:.1f} L on {report['sprayed_ha']:.2f} ha at "
            f"{report['spray_rate_l_ha']:g} L/ha ({report['flow_l_s']:.3f} L/s while spraying), "
            f"flight time {report['flight_time_h_min']} h:min in one go"
        )
    if "sprayer" in report:
        sp = report["sprayer"]
        params = ", ".join(f"{k} {v:g}" for k, v in sp["params"].items())
        lines.append(
            f"  sprayer          {params} (ArduPilot AC_Sprayer: pump {sp['pump_pct_at_speed']:.1f} % = "
            f"{sp['flow_l_min']:.2f} L/min at {sp['speed_m_s']:g} m/s; upload --set-params sets them)"
        )
    if "sorties" in report:
        lines.append(
            f"  sorties          {report['sortie_count']} (lower bound {report['sortie_lower_bound']}), "
            f"refill at {_xy(report['refill'])}"
        )
        rows = [
            [
                str(s["sortie"]),
                _num(s["litres"], ".1f"),
                _num(s["sprayed_ha"], ".2f"),
                s["flight_time_h_min"],
                f"{s['flight_time_s'] / 60:.1f}",
                "-" if s["mission_items"] is None else str(s["mission_items"]),
                f"{s['transit_m']:.0f}",
                "ok" if s["valid"] else ("no origin" if s["mission_items"] is None else "REJECTED"),
            ]
            for s in report["sorties"]
        ]
        lines += ["", table(["sortie", "litres", "ha", "h:min", "min", "items", "transit m", "valid"], rows)]
    return "\n".join(lines)


def _xy(p: Sequence[float]) -> str:
    return f"({p[0]:.1f}, {p[1]:.1f}) m"
