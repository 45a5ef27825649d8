"""Beyond the paper: when is the simplification safe? The chart and its rule of thumb."""

from __future__ import annotations

import numpy as np

from ffct.analysis.charts import plot_rule_check, plot_safety_chart
from ffct.analysis.safety import SafetyCampaign, fit_rule_of_thumb, safety_campaign
from ffct.analysis.scaling import arm_to_body_ratio
from ffct.catalog import load
from ffct.progress import counter
from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, fmt, pct, table

__all__ = ["GRIDS", "build", "rule_sentence"]

_REACH5 = tuple(2.0 ** (k / 2) for k in range(-2, 3))  # 0.5 .. 2
_FAMILY = tuple(f"spacecraft-{k}x7dof" for k in range(2, 7))

#: The campaign of each mode: open-loop robots, ratios, reaches; closed-loop robots,
#: ratios, reaches; seconds per closed-loop run.
GRIDS = {
    "fast": (("planar-two-arm", "spacecraft-7dof"), np.logspace(-3, 0, 4), (0.5, 1.0, 2.0),
             ("planar-two-arm",), (0.01, 1.0), (1.0,), 3.0),
    "default": (("planar-two-arm", "spacecraft-7dof", "spacecraft-dual-7dof",
                 "spacecraft-3x7dof"), np.logspace(-3, 0, 13), _REACH5,
                ("planar-two-arm",), (0.01, 0.1, 1.0), (1.0,), 4.0),
    "full": (("planar-two-arm", "spacecraft-7dof", "spacecraft-dual-7dof", *_FAMILY),
             np.logspace(-3, 0, 25), tuple(2.0 ** x for x in np.linspace(-1, 1, 9)),
             ("planar-two-arm", "spacecraft-7dof", "spacecraft-dual-7dof"),
             tuple(np.logspace(-3, 0, 7)), (0.5, 1.0, 2.0), 4.0),
}


def _arms(robot: str) -> int:
    return len(load(robot).arms)


def rule_sentence(rules: dict[str, object], planar: str, spatial: str) -> str:
    """The README's sentence quoting the rule of thumb (per-arm constants)."""
    p, s = rules[planar], rules[spatial]
    kp, ks = _arms(planar), _arms(spatial)
    return (
        "Rule of thumb (fitted on the campaign's points where max |T - I| <= 5%): "
        f"max |T - I| ~ c (m_arm / m_body) reach^b for one arm of mass m_arm, with c = "
        f"{s.c * ks:.2f}, b = {s.b:.2f} for ffct's 3D spacecraft arms and c = "  # type: ignore[attr-defined]
        f"{p.c * kp:.3f}, b = {p.b:.2f} for the paper's planar robot "  # type: ignore[attr-defined]
        f"(within a factor {max(p.max_factor, s.max_factor):.2g} of the computed T); the "  # type: ignore[attr-defined]
        "simplification costs less than a 1% model error while each arm's mass is below "
        f"{pct(0.01 / (s.c * ks), 1)} of the body's for the 3D arms and "  # type: ignore[attr-defined]
        f"{pct(0.01 / (p.c * kp), 0)} for the planar robot, at their nominal reach.")  # type: ignore[attr-defined]


def build(ctx: ReportContext) -> SectionOutput:
    """The campaign, its CSV files, the charts, the rules of thumb and their check."""
    mode = "fast" if ctx.fast else "full" if ctx.full else "default"
    robots, ratios, reaches, c_robots, c_ratios, c_reaches, duration = GRIDS[mode]
    n_items = len(robots) * -(-len(ratios) * len(reaches) // 16) + len(c_robots) * len(
        c_ratios) * len(c_reaches)
    ctx.log(f"  safety campaign: {len(robots) * len(ratios) * len(reaches)} open-loop and "
            f"{len(c_robots) * len(c_ratios) * len(c_reaches)} closed-loop points on "
            f"{ctx.executor!r}")
    with ctx.bar(n_items, "safety campaign", "item") as bar:
        camp = safety_campaign(robots, ratios, reaches, closed_robots=c_robots,
                               closed_ratios=c_ratios, closed_reaches=c_reaches,
                               duration=duration, executor=ctx.executor,
                               progress=counter(bar))
    files = list(camp.to_csv(ctx.path("data/safety_open_loop.csv"),
                             ctx.path("data/safety_closed_loop.csv")))
    rules = {r: fit_rule_of_thumb(camp, r) for r in camp.robots}
    ctx.results["rules_of_thumb"] = rules
    files += _charts(ctx, camp, rules)
    rows = []
    for r, rule in rules.items():
        robot = load(r)
        k = len(robot.arms)
        nominal = arm_to_body_ratio(robot)
        rows.append((r, k, fmt(nominal, 3), fmt(rule.c, 3), fmt(rule.c * k, 3), fmt(rule.b, 2),
                     rule.points, fmt(rule.median_factor, 2), fmt(rule.max_factor, 2),
                     fmt(rule.all_max_factor, 2), fmt(rule.safe_ratio(), 3),
                     pct(rule.safe_ratio() / k, 1)))
    fo = {r: camp.open_loop[r][..., 1] / camp.open_loop[r][..., 0] for r in camp.robots}
    small = min(float(np.nanmin(np.abs(f[:, 0]))) for f in fo.values())

    def within(limit: float) -> float:
        keep = camp.ratios <= limit * (1 + 1e-12)
        return min(float(np.nanmin(f[:, keep])) for f in fo.values()) if keep.any() else 1.0

    worst_fo = min(float(np.nanmin(f)) for f in fo.values())
    spatial_c = {r: rules[r].c * len(load(r).arms) for r in rules if r != "planar-two-arm"}
    closed_rows, crossings = [], []
    for r in camp.closed_robots:
        eff, err = camp.effect_ratio(r), camp.error_ratio(r)
        for i, s in enumerate(camp.closed_reaches):
            closed_rows.append((r, fmt(s, 2), *(f"{fmt(eff[i, j], 2)} ({fmt(err[i, j], 2)})"
                                                for j in range(camp.closed_ratios.size))))
            devs = np.array([_open_loop_at(camp, r, x, s) for x in camp.closed_ratios])
            crossing = _crossing(devs, eff[i])
            if np.isfinite(crossing):
                crossings.append(crossing)
    planar = "planar-two-arm"
    spatial = "spacecraft-7dof"
    sentence = rule_sentence(rules, planar, spatial)
    ctx.results["rule_of_thumb_sentence"] = sentence
    text = [
        "The paper shows one robot. How heavy may the arms be, and how long, before "
        "neglecting body acceleration costs more than a 1% model error? A campaign "
        f"({camp.points} points, {mode} mode, on {ctx.executor!r}; "
        "`ffct.analysis.safety`) scales each robot's arms "
        "(`ffct.analysis.scaling.scale_arms`: every arm link's mass and inertia by one "
        "factor to set the arm-to-body mass ratio m_arms / m_body, every length inside "
        "the arms by the reach factor, inertias about the link centres by its square, "
        "mounts kept) and computes, at the ready configuration with the endpoint "
        "scenario's tasks, the simplified controller's max |T - I| over the linear rows "
        "and columns of every endpoint (dimensionless). A uniform 1% model error gives the "
        "full-order controller T = 1.01 I exactly (the closed-loop predictions section), "
        "so the 1% line is max |T - I| = 0.01. Data: `data/safety_open_loop.csv`, "
        "`data/safety_closed_loop.csv`.",
        "",
        figure(ctx, files[2], "max |T - I| of the simplified controller over mass ratio and "
               "reach; white: the 1% model-error line; red dashed: the rule of thumb's"),
        "",
        "**A closed form to first order** (`first_order_deviation`, derived in "
        "`ffct.analysis.safety`): `T - I = -(J_b - J_m M_mm^-1 M_mb) M_bb^-1 M_bm P`, the "
        "arms' reaction wrench per unit desired acceleration over the body's composite "
        "inertia, times how much of a body acceleration reaches the endpoint through "
        "arms driven with fixed torques (zero for a point mass on a massless arm: the "
        "payload section's finding). It is the exact T's to "
        f"{pct(1 - small, 1)} at the smallest mass ratio, within {pct(1 - within(0.01), 0)} "
        f"up to a ratio of 0.01 and {pct(1 - within(0.1), 0)} up to 0.1, and "
        f"{fmt(worst_fo, 2)} of it at worst (arms as heavy as the body): it always "
        "underestimates.",
        "",
        "**The rule of thumb**, fitted per robot where max |T - I| <= 5% (least squares "
        "in log space), `max |T - I| ~ c (m_arms / m_body) reach^b`; per arm, c times the "
        "number of arms. Safe ratio: where the rule reaches 1% at the nominal reach:",
        "",
        table(["robot", "arms", "nominal m_arms/m_body", "c", "c per arm", "b", "points",
               "median factor", "max factor", "max factor, all points",
               "safe m_arms/m_body", "safe m_arm/m_body per arm"], rows),
        "",
        f"*{sentence}*"
        + (f" The 3D robots' constant per arm spans {min(spatial_c.values()):.2f}-"
           f"{max(spatial_c.values()):.2f} for "
           f"{min(len(load(r).arms) for r in spatial_c)} to "
           f"{max(len(load(r).arms) for r in spatial_c)} arms: each arm's error is mostly "
           "its own reaction on the body. The planar arm's is "
           f"{min(spatial_c.values()) / (rules[planar].c * _arms(planar)):.0f} times smaller: "
           "its mass "
           "sits near the shoulder (the upper arm's centre of mass is 59 mm out), so little "
           "of it moves with the endpoint." if spatial_c and planar in rules else ""),
        "",
        figure(ctx, files[3], "The rule of thumb against every computed point"),
        "",
        "**Closed loop** (the endpoint experiment, circle radius scaled with the reach, "
        f"{duration:g} s runs): A full order, B simplified, C full order with every mass "
        "+1%; per mass ratio the effect ratio dev(B, A) / dev(C, A) (1: the "
        "simplification costs as much as the 1% model error) and, in parentheses, the "
        "error ratio e_B / e_A (a blank: the full-order run met a singular configuration):",
        "",
        table(["robot", "reach", *(f"m_arms/m_body {x:.3g}" for x in camp.closed_ratios)],
              closed_rows),
    ]
    if crossings:
        span = (pct(min(crossings), 2) if len(crossings) == 1 else
                f"{pct(min(crossings), 2)} to {pct(max(crossings), 2)}")
        text += ["", "The closed-loop effect ratio reaches 1 where the open-loop max |T - I| "
                 f"is {span} (log interpolation over the mass ratios, {len(crossings)} robot "
                 "and reach rows): in closed loop, keep the open-loop max |T - I| below "
                 f"about {pct(min(crossings), 1)} rather than 1%."]
    if len(files) > 4:
        text += ["", figure(ctx, files[4], "Closed-loop effect ratio over mass ratio and "
                            "reach; white: 1 (the 1% model-error line)")]
    fits = {r: verdicts.bound(rule.max_factor, 2.0, f"{r}: largest factor",
                              units="largest factor between the rule's and the computed max "
                                    "|T - I| over the fitted points; limit: 2")
            for r, rule in rules.items()}
    ctx.claim("rule-of-thumb", verdicts.combine(fits), paper="(not in the paper)",
              ours=", ".join(f"{r} x{rule.max_factor:.2f}" for r, rule in rules.items()))
    return SectionOutput("\n".join(text), tuple(files))


def _open_loop_at(camp: SafetyCampaign, robot: str, ratio: float, reach: float) -> float:
    """The open-loop max |T - I| at the nearest reach, interpolated in log mass ratio."""
    if robot not in camp.open_loop:
        return float("nan")
    row = camp.deviation(robot)[int(np.argmin(np.abs(np.log(camp.reaches / reach))))]
    return float(np.exp(np.interp(np.log(ratio), np.log(camp.ratios), np.log(row))))


def _crossing(devs: np.ndarray, effect: np.ndarray) -> float:
    """The open-loop deviation where the closed-loop effect ratio crosses 1 (log-log)."""
    ok = np.isfinite(devs) & np.isfinite(effect) & (devs > 0) & (effect > 0)
    d, e = np.log(devs[ok]), np.log(effect[ok])
    for k in range(len(e) - 1):
        if e[k] <= 0.0 < e[k + 1]:
            return float(np.exp(d[k] + (d[k + 1] - d[k]) * (0.0 - e[k]) / (e[k + 1] - e[k])))
    return float("nan")


def _charts(ctx: ReportContext, camp: SafetyCampaign, rules: dict[str, object]) -> list:
    """Open-loop chart, rule check, and (with a 2D closed-loop grid) the closed-loop chart."""
    ratio, reach = np.meshgrid(camp.ratios, camp.reaches)
    panels = [{"name": r, "ratio": camp.ratios, "reach": camp.reaches,
               "values": camp.deviation(r), "label": "max |T - I|", "line": 0.01,
               "rule": rules[r].predict(ratio, reach)}  # type: ignore[attr-defined]
              for r in camp.robots]
    files = [plot_safety_chart(ctx.path("fig_safety_chart.png"), panels,
                               title="When is the simplification safe? (simplified controller, "
                                     "open loop)")]
    files.append(plot_rule_check(ctx.path("fig_safety_rule.png"), {
        r: (camp.deviation(r), rules[r].predict(ratio, reach))  # type: ignore[attr-defined]
        for r in camp.robots}))
    if len(camp.closed_reaches) > 1 and len(camp.closed_ratios) > 1:
        files.append(plot_safety_chart(ctx.path("fig_safety_closed_loop.png"), [
            {"name": r, "ratio": camp.closed_ratios, "reach": camp.closed_reaches,
             "values": camp.effect_ratio(r), "label": "effect ratio", "line": 1.0}
            for r in camp.closed_robots], title="Closed loop: the simplification's effect over "
                                                "a 1% model error's"))
    return files
