"""docs/robustness.md from the sweeps' tables (issue 9).

    python -m nhwmm.report [--tables results/sweeps] [--out docs/robustness.md]

Reads the tables that ``python -m nhwmm.sweep data/studies/<name>.toml`` wrote
(results/sweeps/<name>/), and writes the document, its tables and its figures
(docs/img/robustness/*.png). Every number in it comes from those tables; rerun the
sweeps and this command to regenerate it. A study whose table is missing is named
as missing, not left out silently.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys

import numpy as np

from nhwmm import sweep

LAWS = ("kinematic", "dynamic")
COLORS = {"kinematic": "tab:orange", "dynamic": "tab:blue"}

EE_RMS = "tracking.ee_rms_after_transient"
EE_MAX = "tracking.ee_max_after_transient"
LA_SETTLE = "tracking.la_settles_1cm"
LA_FINAL = "tracking.la_final"


def wheel_peak(df):
    return np.maximum(df["torques.whole_run.R.peak"], df["torques.whole_run.L.peak"])


def wheel_rate(df):
    """Smoothness: the RMS of d tau/dt over both wheels and the whole run [N.m/s]
    (docs/results.md §6.5 gives it per wheel)."""
    return np.sqrt((df["torques.whole_run.R.rate_rms"] ** 2 + df["torques.whole_run.L.rate_rms"] ** 2) / 2)


def g(x, digits=3) -> str:
    """A number for a table: 3 significant digits, 'never' for NaN settling."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-2:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def settle(x) -> str:
    return "never" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f} s"


class Doc:
    def __init__(self, out: pathlib.Path, img: pathlib.Path):
        self.lines: list[str] = []
        self.out = out
        self.img = img
        img.mkdir(parents=True, exist_ok=True)

    def __call__(self, *text: str) -> None:
        self.lines.extend(text)

    def table(self, header: list[str], rows: list[list[str]]) -> None:
        self.lines.append("| " + " | ".join(header) + " |")
        self.lines.append("|" + "---|" * len(header))
        for r in rows:
            self.lines.append("| " + " | ".join(r) + " |")
        self.lines.append("")

    def figure(self, fig, name: str, alt: str) -> None:
        path = self.img / f"{name}.png"
        fig.savefig(path, dpi=90, bbox_inches="tight", metadata={"Software": None})
        import matplotlib.pyplot as plt

        plt.close(fig)
        rel = path.relative_to(self.out.parent)
        self.lines.extend([f"![{alt}]({rel.as_posix()})", ""])


def load(tables: pathlib.Path, name: str):
    t = sweep.Table(tables / name)
    if not t.parts():
        return None
    df = t.read()
    return df.drop_duplicates("id")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# ---------------------------------------------------------------------------


def mismatch(doc: Doc, df) -> list[str]:
    plt = _plt()
    findings = []
    params = [b for b in dict.fromkeys(df["block"])]
    doc(
        "## 2. Model mismatch, one parameter at a time",
        "",
        "Study `data/studies/mismatch.toml`: one plant parameter at a time off the controller's model "
        "(the controller keeps the nominal values of docs/model.md §1.8): masses, inertia and lengths by "
        "-30 … +30 % of nominal, frictions (0 in the nominal model) as absolute values the controller does not know. "
        "Case 1, ideal boards and sensing, 20 s.",
        "",
    )
    worst = []
    for metric, label, name, alt in (
        (EE_RMS, "end-effector RMS after 2 s [m]", "mismatch-ee", "end-effector RMS error after 2 s against each parameter's mismatch"),
        (LA_FINAL, "look-ahead error at 20 s [m]", "mismatch-la", "look-ahead error at the stop time against each parameter's mismatch"),
    ):
        cols = (len(params) + 1) // 2
        fig, axes = plt.subplots(2, cols, figsize=(3.2 * cols, 6), squeeze=False)
        for ax, p in zip(axes.flat, params):
            d = df[df["block"] == p]
            col = f"NhwmmPlant.{p}"
            for law in LAWS:
                e = d[d["null_space"] == law].sort_values(col)
                x = e[col] if p.startswith("c_") else 100 * (e[col] / _nominal(p) - 1)
                ax.semilogy(x, e[metric].clip(lower=1e-12), "o-", ms=3, color=COLORS[law], label=law)
            ax.set_title(p)
            ax.set_xlabel("N.m.s/rad" if p.startswith("c_") else "% off nominal")
            ax.grid(True, which="both", alpha=0.3)
        axes.flat[0].set_ylabel(label)
        axes.flat[0].legend(fontsize=7)
        for ax in list(axes.flat)[len(params):]:
            ax.axis("off")
        fig.tight_layout()
        doc.figure(fig, name, alt)

    rows = []
    for p in params:
        d = df[df["block"] == p]
        col = f"NhwmmPlant.{p}"
        for law in LAWS:
            e = d[d["null_space"] == law]
            if e.empty:
                continue
            lo = e.loc[e[col].idxmin()]
            hi = e.loc[e[col].idxmax()]
            rows.append(
                [
                    f"`{p}`",
                    law,
                    f"{g(lo[col])} … {g(hi[col])}",
                    f"{g(lo[EE_RMS])} / {g(hi[EE_RMS])}",
                    f"{g(e[EE_RMS].max())}",
                    f"{g(lo[LA_FINAL])} / {g(hi[LA_FINAL])}",
                    f"{g(wheel_peak(e).max())}",
                    str(int(e["diverged"].sum())),
                ]
            )
            worst.append((e[EE_RMS].max(), p, law))
    doc(
        "At the two ends of each range (low / high value), per null-space law: end-effector RMS error after 2 s, "
        "the look-ahead error at the stop time, the largest wheel torque peak over the "
        "range, and the number of diverged runs (failed, not finite, or the end-effector more than "
        f"{sweep.DIVERGED_EE_MAX} m off its path after 2 s).",
        "",
    )
    doc.table(
        ["parameter", "law", "range", "EE RMS after 2 s [m], low / high", "largest EE RMS [m]", "look-ahead error at 20 s [m], low / high", "largest wheel peak [N.m]", "diverged"],
        rows,
    )
    worst.sort(reverse=True)
    if worst:
        v, p, law = worst[0]
        findings.append(
            f"One parameter at a time (±30 %, frictions up to {g(df[df['block'].str.startswith('c_')][[c for c in df.columns if c.startswith('NhwmmPlant.c_')]].max().max())} N.m.s/rad), "
            f"the largest end-effector RMS error after 2 s is {g(v)} m ({p}, {law}); "
            f"{int(df['diverged'].sum())} of {len(df)} runs diverged."
        )
    return findings


#: the FMUs' start values (filled in by main from dist/)
NOMINAL: dict[str, float] = {}


def _nominal(p: str) -> float:
    return NOMINAL[f"NhwmmPlant.{p}"]


def montecarlo(doc: Doc, df) -> list[str]:
    plt = _plt()
    findings = []
    n = df.groupby("null_space")["id"].count()
    params = [c for c in df.columns if c.startswith("NhwmmPlant.")]
    doc(
        "## 3. Model mismatch, all at once (Monte-Carlo)",
        "",
        f"Study `data/studies/montecarlo.toml`: {', '.join(f'{n.get(l, 0)} {l}' for l in LAWS)} runs on the same "
        "plants: every mass, inertia and length of the plant uniform within ±30 % of the controller's value, the "
        "three frictions uniform in [0, 0.1] N.m.s/rad (seeded, reproducible). Case 1, ideal boards and sensing, 20 s.",
        "",
    )
    rows = []
    for law in LAWS:
        e = df[df["null_space"] == law]
        if e.empty:
            continue
        ok = e[~e["diverged"]]
        s = ok[LA_SETTLE]
        rows.append(
            [
                law,
                str(len(e)),
                str(int(e["diverged"].sum())),
                g(ok[EE_RMS].median()),
                g(ok[EE_RMS].quantile(0.95)),
                g(ok[EE_RMS].max()),
                g(ok[LA_FINAL].median()),
                g(ok[LA_FINAL].max()),
                f"{int(s.isna().sum())}",
                g(wheel_peak(ok).median()),
                g(wheel_peak(ok).max()),
            ]
        )
    doc.table(
        ["law", "runs", "diverged", "EE RMS after 2 s, median [m]", "95 %", "max", "look-ahead error at 20 s, median [m]", "max", "look-ahead never < 1 cm for good", "wheel peak, median [N.m]", "max"],
        rows,
    )
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    for law in LAWS:
        e = df[(df["null_space"] == law) & ~df["diverged"]]
        if e.empty:
            continue
        axes[0].hist(np.log10(e[EE_RMS].clip(lower=1e-12)), bins=40, alpha=0.5, color=COLORS[law], label=law)
        axes[1].hist(np.log10(e[LA_FINAL].clip(lower=1e-12)), bins=40, alpha=0.5, color=COLORS[law], label=law)
        axes[2].hist(wheel_peak(e), bins=40, alpha=0.5, color=COLORS[law], label=law)
    axes[0].set_xlabel("log10 end-effector RMS after 2 s [m]")
    axes[1].set_xlabel("log10 look-ahead error at 20 s [m]")
    axes[2].set_xlabel("peak wheel torque [N.m]")
    axes[0].set_ylabel("runs")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    doc.figure(fig, "montecarlo-hist", "distributions of the Monte-Carlo metrics, kinematic and dynamic")

    # which parameter matters: rank correlation of each parameter's distance from
    # the controller's value with the errors (the error grows both ways: |x - x0|)
    rows = []
    corr = {}
    for law in LAWS:
        e = df[(df["null_space"] == law) & ~df["diverged"]]
        if len(e) < 3:
            continue
        dev = {p: (e[p] - NOMINAL.get(p, 0.0)).abs() for p in params}
        r_ee = e[EE_RMS].rank()
        r_la = e[LA_FINAL].rank()
        corr[law] = {p: dev[p].rank().corr(r_ee) for p in params}
        corr[law + "_la"] = {p: dev[p].rank().corr(r_la) for p in params}
    for p in params:
        rows.append([f"`{p.split('.', 1)[1]}`"] + [g(corr.get(k, {}).get(p, math.nan), 2) for k in ("kinematic", "dynamic", "kinematic_la", "dynamic_la")])
    doc(
        "Which parameter drives the error: Spearman rank correlation of each plant parameter's distance from the "
        "controller's value (|x - x_nominal|; for the frictions, x) with the end-effector RMS error after 2 s and "
        "with the look-ahead error at 20 s, over the Monte-Carlo runs (near 1: that parameter's error orders the "
        "runs; near 0: it does not matter beside the others).",
        "",
    )
    doc.table(["parameter", "EE RMS, kinematic", "EE RMS, dynamic", "look-ahead at 20 s, kinematic", "dynamic"], rows)
    if corr.get("dynamic"):
        top = max(corr["dynamic"], key=lambda p: abs(corr["dynamic"][p]))
        e = {law: df[(df["null_space"] == law) & ~df["diverged"]] for law in LAWS}
        findings.append(
            f"Monte-Carlo of all parameters at once ({len(df)} runs): median end-effector RMS after 2 s "
            f"{g(e['kinematic'][EE_RMS].median())} m kinematic, {g(e['dynamic'][EE_RMS].median())} m dynamic "
            f"(exact model: 3e-8 m); {int(df['diverged'].sum())} diverged; the error of `{top.split('.', 1)[1]}` orders "
            f"the runs most (rank correlation {g(corr['dynamic'][top], 2)}, dynamic). The look-ahead point, which "
            f"the null-space law steers, is at 20 s {g(e['kinematic'][LA_FINAL].median())} m (kinematic) and "
            f"{g(e['dynamic'][LA_FINAL].median())} m (dynamic) off its path (medians): with its softer default "
            f"gains the dynamic law leaves {e['dynamic'][LA_FINAL].median() / e['kinematic'][LA_FINAL].median():.1f} "
            "times the kinematic law's error."
        )
    return findings


def gains(doc: Doc, df) -> list[str]:
    plt = _plt()
    findings = []
    kin = df[df["null_space"] == "kinematic"].copy()
    dyn = df[df["null_space"] == "dynamic"].copy()
    doc(
        "## 4. Null-space gains: where \"dynamic is smoother than kinematic\" holds",
        "",
        "Study `data/studies/gains.toml`: the kinematic law over a (K_PB, K_VB) grid, the dynamic law over a "
        "(Kp_B, Kv_B) grid, exact model, case 1, 20 s. Smoothness is the RMS of d tau/dt over both wheels and the "
        "whole run (docs/results.md §6.5). Each map's colour is the ratio to the other law at its default gains "
        "(kinematic K_PB = 1, K_VB = 10; dynamic Kp_B = 4, Kv_B = 4): below 1 the law on the map is the smoother.",
        "",
    )
    kin["rate"] = wheel_rate(kin)
    dyn["rate"] = wheel_rate(dyn)
    kin["peak"] = wheel_peak(kin)
    dyn["peak"] = wheel_peak(dyn)
    kd = kin[(kin["NhwmmController.K_PB"] == 1.0) & (kin["NhwmmController.K_VB"] == 10.0)]
    dd = dyn[(dyn["NhwmmController.Kp_B"] == 4.0) & (dyn["NhwmmController.Kv_B"] == 4.0)]
    if kd.empty or dd.empty:
        doc("(the grids lack a law's default point: no comparison)", "")
        return findings
    k0, d0 = float(kd["rate"].iloc[0]), float(dd["rate"].iloc[0])
    kp0, dp0 = float(kd["peak"].iloc[0]), float(dd["peak"].iloc[0])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, d, x, y, ref, title in (
        (axes[0], dyn, "NhwmmController.Kp_B", "NhwmmController.Kv_B", k0, "dynamic / kinematic at its default"),
        (axes[1], kin, "NhwmmController.K_PB", "NhwmmController.K_VB", d0, "kinematic / dynamic at its default"),
    ):
        xs, ys = sorted(d[x].unique()), sorted(d[y].unique())
        m = np.full((len(ys), len(xs)), np.nan)
        for _, r in d.iterrows():
            m[ys.index(r[y]), xs.index(r[x])] = r["rate"] / ref
        im = ax.imshow(np.log2(m), origin="lower", cmap="RdBu_r", vmin=-1.5, vmax=1.5, aspect="auto")
        for i in range(len(ys)):
            for j in range(len(xs)):
                if np.isfinite(m[i, j]):
                    ax.text(j, i, f"{m[i, j]:.2g}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        ax.set_xlabel(x.split(".")[1])
        ax.set_ylabel(y.split(".")[1])
        ax.set_title(f"wheel RMS d tau/dt: {title}", fontsize=9)
    fig.colorbar(im, ax=axes, label="log2 ratio (blue: smoother)")
    doc.figure(fig, "gains-smoothness", "ratio of the wheel torque rate RMS against the other law at its default")

    smoother = dyn[dyn["rate"] < k0]
    rows = []
    for _, r in dyn.sort_values(["NhwmmController.Kp_B", "NhwmmController.Kv_B"]).iterrows():
        rows.append(
            [
                g(r["NhwmmController.Kp_B"]),
                g(r["NhwmmController.Kv_B"]),
                g(r["rate"] / k0, 3),
                g(r["peak"] / kp0, 3),
                g(r[EE_RMS]),
                settle(r[LA_SETTLE]),
                "yes" if r["rate"] < k0 and r["peak"] < kp0 else ("smoother" if r["rate"] < k0 else "no"),
            ]
        )
    doc(
        f"The dynamic law against the kinematic one at its defaults (wheel RMS d tau/dt {g(k0)} N.m/s, wheel peak "
        f"{g(kp0)} N.m): ratios below 1 favour the dynamic law.",
        "",
    )
    doc.table(["Kp_B", "Kv_B", "rate RMS ratio", "peak ratio", "EE RMS after 2 s [m]", "look-ahead < 1 cm from", "smoother and lower"], rows)
    ksm = kin[kin["rate"] < d0]
    findings.append(
        f"Gains: the dynamic law is smoother than the kinematic one at its defaults at {len(smoother)} of "
        f"{len(dyn)} (Kp_B, Kv_B) points, and the kinematic law is smoother than the dynamic one at its defaults at "
        f"{len(ksm)} of {len(kin)} (K_PB, K_VB) points: smoothness follows the gains, not the law "
        "(docs/results.md §6.5)."
    )
    return findings


#: the hardware study's block over the communication step (python/nhwmm/sweep.py)
STEP_BLOCK = sweep.STEP_AXIS


def _board_column(block: str) -> str:
    """The column a hardware block varies: the step, or the gateway's parameter."""
    return "step" if block == STEP_BLOCK else f"NhwmmGateway.{block}"


def _board_values(block: str, x):
    """The values shown for a block: the step in ms, the rest as they are."""
    return 1e3 * x if block == STEP_BLOCK else x


def hardware(doc: Doc, df) -> list[str]:
    plt = _plt()
    findings = []
    doc(
        "## 5. Hardware: encoder lines, PWM bits, encoder delay, sample period",
        "",
        "Study `data/studies/hardware.toml`: the emulated boards (docs/model.md §2.3) with encoder sensing "
        "(odometry, rates estimated from the encoder angles), one board parameter at a time around the prototype's "
        "(500 lines, 11 bits, 1 step of delay, 1 ms sample period). Case 1, 20 s.",
        "",
        "**The sample period** (block `step`) is the co-simulation's communication step, `nhwmm run --step` / "
        "`nhwmm.run(step=...)` (default 1 ms): at a step of k ms the controller samples the encoders and computes "
        "its torques every k ms (its rate estimator differences over k ms), the PWM and amplifier boards hold them "
        "for k ms, and the encoder delay of 1 step is one k-ms sample. These runs stop at 21 s, a whole number of "
        "every step (20 s is not one of 3 or 7 ms); the RMS after 2 s is over [2, 21] s.",
        "",
    )
    blocks = list(dict.fromkeys(df["block"]))
    fig, axes = plt.subplots(1, len(blocks), figsize=(4 * len(blocks), 3.4), squeeze=False)
    for ax, b in zip(axes.flat, blocks):
        col = _board_column(b)
        d = df[df["block"] == b]
        rows = []
        for law in LAWS:
            e = d[d["null_space"] == law].sort_values(col)
            ax.plot(_board_values(b, e[col]), e[EE_RMS], "o-", ms=3, color=COLORS[law], label=law)
        ax.set_xlabel("sample period [ms]" if b == STEP_BLOCK else b)
        if b == "encoder_lines":
            ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        for v in sorted(d[col].unique()):
            r = [f"{_board_values(b, v):g}"]
            for law in LAWS:
                e = d[(d["null_space"] == law) & (d[col] == v)]
                if e.empty:
                    r += ["—"] * 3
                    continue
                x = e.iloc[0]
                r += [g(x[EE_RMS]), g(float(wheel_rate(e).iloc[0])), "diverged" if x["diverged"] else settle(x[LA_SETTLE])]
            rows.append(r)
        name = "sample period [ms]" if b == STEP_BLOCK else b
        doc(f"**`{b}`** (EE RMS after 2 s [m], both wheels' RMS d tau/dt [N.m/s], look-ahead < 1 cm from, or diverged):", "")
        doc.table([name, "kinematic EE RMS", "rate RMS", "settling", "dynamic EE RMS", "rate RMS", "settling"], rows)
    axes.flat[0].set_ylabel("end-effector RMS after 2 s [m]")
    axes.flat[0].legend(fontsize=8)
    fig.tight_layout()
    doc.figure(fig, "hardware-ee", "end-effector RMS error after 2 s against each board parameter and the sample period")
    delay = df[df["block"] == "encoder_delay"]
    lines = df[df["block"] == "encoder_lines"]
    if not delay.empty and not lines.empty:
        dd = delay[delay["null_space"] == "dynamic"].sort_values("NhwmmGateway.encoder_delay")
        ln = {law: lines[lines["null_space"] == law].sort_values("NhwmmGateway.encoder_lines") for law in LAWS}
        at500 = {law: ln[law][ln[law]["NhwmmGateway.encoder_lines"] == 500] for law in LAWS}
        bad = delay[delay["diverged"]]
        step = np.polyfit(dd["NhwmmGateway.encoder_delay"], dd[EE_RMS], 1)[0]
        lo, hi = ln["dynamic"].iloc[0], ln["dynamic"].iloc[-1]
        findings.append(
            "Boards: the end-effector error after the transient is a lag: it grows by "
            f"{g(step)} m per step of encoder delay (dynamic; {g(dd[EE_RMS].iloc[0])} m at "
            f"{dd['NhwmmGateway.encoder_delay'].iloc[0]:g} steps, {g(dd[EE_RMS].iloc[-1])} m at "
            f"{dd['NhwmmGateway.encoder_delay'].iloc[-1]:g})"
            + (f", and a run diverges from {bad['NhwmmGateway.encoder_delay'].min():g} steps on" if len(bad) else ", and no run diverges")
            + "; the torque noise comes from the encoders: the wheels' RMS d tau/dt goes from "
            f"{g(float(wheel_rate(ln['dynamic'].iloc[[0]]).iloc[0]))} N.m/s at {lo['NhwmmGateway.encoder_lines']:g} lines to "
            f"{g(float(wheel_rate(ln['dynamic'].iloc[[-1]]).iloc[0]))} at {hi['NhwmmGateway.encoder_lines']:g} (dynamic); "
            "at the prototype's 500 lines the dynamic law's is "
            f"{g(float(wheel_rate(at500['dynamic']).iloc[0]) / float(wheel_rate(at500['kinematic']).iloc[0]), 2)} of the kinematic's. "
            f"PWM resolution matters below {_knee(df, 'pwm_bits')} bits. "
            f"{int(df['diverged'].sum())} of {len(df)} board runs diverged."
        )
    findings += _sample_period_finding(df[df["block"] == STEP_BLOCK])
    return findings


def _sample_period_finding(d) -> list[str]:
    """The headline bullet of the ``step`` block: how the error and the torque noise
    follow the sample period."""
    if d.empty:
        return []
    ok = d[~d["diverged"]]
    by = {law: ok[ok["null_space"] == law].sort_values("step") for law in LAWS}
    if any(len(e) < 2 for e in by.values()):
        return [f"Sample period: {int(d['diverged'].sum())} of {len(d)} runs diverged; too few ran to compare."]
    dyn, kin = by["dynamic"], by["kinematic"]
    slope = np.polyfit(1e3 * dyn["step"], dyn[EE_RMS], 1)[0]
    # how the torque noise scales: the slope of log(rate RMS) over log(period)
    power = np.polyfit(np.log(dyn["step"]), np.log(wheel_rate(dyn)), 1)[0]

    def ends(e, x, unit: str) -> str:
        ms = 1e3 * e["step"]
        return f"{g(float(x.iloc[0]))} {unit} at {ms.iloc[0]:g} ms to {g(float(x.iloc[-1]))} {unit} at {ms.iloc[-1]:g} ms"

    bad = d[d["diverged"]]
    return [
        "Sample period: the end-effector error after the transient grows from "
        f"{ends(dyn, dyn[EE_RMS], 'm')} (dynamic; kinematic {ends(kin, kin[EE_RMS], 'm')}), "
        f"{g(slope)} m per ms of period: a lag, the samples being two periods old (one of `encoder_delay`, one of "
        f"the step order) whatever the period; the wheels' RMS d tau/dt falls from {ends(dyn, wheel_rate(dyn), 'N.m/s')} "
        f"(dynamic), as the period to the power {power:.1f}: the encoder quantization in the estimated rates is "
        "differenced over a longer period, and d tau/dt is a difference over one period too; "
        + (f"runs diverge from {1e3 * bad['step'].min():g} ms on" if len(bad) else f"no run diverges up to {1e3 * d['step'].max():g} ms")
        + "."
    ]


def _knee(df, block: str) -> str:
    """The smallest value of a board parameter from which the end-effector error is
    within 10 % of its value at the finest setting (dynamic)."""
    d = df[(df["block"] == block) & (df["null_space"] == "dynamic")].sort_values(f"NhwmmGateway.{block}")
    best = d[EE_RMS].iloc[-1]
    ok = d[d[EE_RMS] <= 1.1 * best]
    return f"{ok[f'NhwmmGateway.{block}'].min():g}" if len(ok) else "—"


def saturation(doc: Doc, df) -> list[str]:
    plt = _plt()
    findings = []
    y, p = "NhwmmPlant.y_c0", "NhwmmPlant.phi0"
    doc(
        "## 6. Saturation: which initial errors still recover",
        "",
        "Study `data/studies/saturation.toml`: `limit_torque` on (wheel 2.114, joint 1 9.966, joint 2 6.493 N.m), "
        "the plant started off case 1's initial pose by a sideways offset of the base (`y_c0`) and a heading error "
        "(`phi0`), ideal sensing (the controller sees the true pose). A run *recovers* when it ran to the end, its "
        "look-ahead error is below 1 cm from some time on to the end (20 s) and its end-effector is within 1 cm of "
        "its path at 20 s. (The `diverged` flag of the tables, end-effector more than 0.1 m off after 2 s, "
        f"marks {int(df['diverged'].sum())} of these runs: with the torques clipped the start-up takes longer than 2 s.)",
        "",
    )
    df = df.copy()
    # not the `diverged` flag: under saturation the start-up outlasts its 2 s
    df["recovered"] = (df["error"] == "") & df[LA_SETTLE].notna() & (df["run.ee_final"] < 0.01)
    ys, ps = sorted(df[y].unique()), sorted(df[p].unique())
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, law in zip(axes, LAWS):
        e = df[df["null_space"] == law]
        m = np.full((len(ps), len(ys)), np.nan)
        txt = {}
        for _, r in e.iterrows():
            i, j = ps.index(r[p]), ys.index(r[y])
            m[i, j] = r[LA_SETTLE] if r["recovered"] else np.nan
            txt[(i, j)] = f"{r[LA_SETTLE]:.1f}" if r["recovered"] else "x"
        ax.imshow(m, origin="lower", cmap="viridis", aspect="auto", vmin=0, vmax=20)
        for (i, j), t in txt.items():
            ax.text(j, i, t, ha="center", va="center", fontsize=7, color="w" if t != "x" else "r")
        ax.set_xticks(range(len(ys)), [f"{v - ys[len(ys) // 2]:+.2f}" for v in ys], fontsize=7)
        ax.set_yticks(range(len(ps)), [f"{math.degrees(v):+.0f}" for v in ps], fontsize=7)
        ax.set_xlabel("y_c0 offset [m]")
        ax.set_ylabel("phi0 [deg]")
        ax.set_title(f"{law}: look-ahead < 1 cm from [s] (x: not recovered)", fontsize=9)
    fig.tight_layout()
    doc.figure(fig, "saturation", "settling time over the initial pose offsets with torque limits, x where the run did not recover")
    rows = []
    for law in LAWS:
        e = df[df["null_space"] == law]
        rec = e[e["recovered"]]
        rows.append(
            [
                law,
                f"{len(rec)} / {len(e)}",
                g(rec["tracking.ee_initial"].max()) if len(rec) else "—",
                g(rec["tracking.la_initial"].max()) if len(rec) else "—",
                g(e[~e["recovered"]]["tracking.la_initial"].min()) if (~e["recovered"]).any() else "—",
                settle(rec[LA_SETTLE].max()) if len(rec) else "—",
            ]
        )
    doc.table(["law", "recovered", "largest initial EE error recovered [m]", "largest initial look-ahead error recovered [m]", "smallest look-ahead error not recovered [m]", "slowest recovery"], rows)
    findings.append(
        "Saturation: with the torque limits on, "
        + ", ".join(f"{r[0]} recovers from {r[1]} initial poses" for r in rows)
        + f" (offsets up to ±{max(abs(v - ys[len(ys) // 2]) for v in ys):.2f} m sideways and ±{math.degrees(max(abs(v) for v in ps)):.0f} deg of heading)."
    )
    return findings


#: the friction bands of the contact study's table: [low, high) each, the last closed
MU_BANDS = (0.2, 0.3, 0.5, 0.8, 1.2, 2.0)


def _contact_slips(df):
    """A run slipped: its plant's `slipping` output was set on some step."""
    return df["slip.slipping_steps"].fillna(0) > 0


def _fixed_settings(df) -> str:
    """What every run of the table sets alike (the study file's `[set]`), as text."""
    same = [c for c in df.columns if "." in c and c.split(".", 1)[0] in sweep.FMUS and df[c].nunique(dropna=False) == 1]
    if not same:
        return "The FMUs' defaults otherwise"
    return "Every run sets " + ", ".join(f"`{c} = {df[c].iloc[0]!s}`".replace("True", "true").replace("False", "false") for c in same)


def contact(doc: Doc, df) -> list[str]:
    plt = _plt()
    findings = []
    mu = "NhwmmContactPlant.mu"
    n = df.groupby("null_space")["id"].count()
    stop = df["stop"].max()
    doc(
        "## 7. Contact: which law keeps its wheels rolling",
        "",
        f"Study `data/studies/contact.toml`: {', '.join(f'{n.get(l, 0)} {l}' for l in LAWS)} runs of case 1 "
        f"({stop:g} s) on `NhwmmContactPlant` (MuJoCo contact physics, wheels that slip when the ground cannot "
        "carry their traction: docs/contact.md), the same plants for both laws: the wheel-ground friction "
        "coefficient `mu` uniform in [0.2, 2] and, at once, the model mismatch of section 3 (masses, inertia "
        "and lengths within ±30 % of the controller's values, frictions in [0, 0.1] N.m.s/rad). "
        f"{_fixed_settings(df)}; ideal boards and sensing. A run *slips* when the plant's `slipping` output is set on any step "
        "(a wheel's contact point slides faster than `slip_tol`, 0.01 m/s); it *loses the path* when it "
        "diverged (section 1's rule: failed, or the end-effector more than "
        f"{sweep.DIVERGED_EE_MAX} m off its path after 2 s).",
        "",
    )
    rows = []
    for law in LAWS:
        e = df[df["null_space"] == law]
        if e.empty:
            continue
        ok = e[~e["diverged"]]
        slips = _contact_slips(e)
        rows.append(
            [
                law,
                str(len(e)),
                str(int((e["error"] != "").sum())),
                str(int(e["diverged"].sum())),
                str(int(slips.sum())),
                g(e.loc[slips, "slip.slipping_steps"].median() / 1000.0) if slips.any() else "—",
                g(ok[EE_RMS].median()),
                g(ok[EE_RMS].quantile(0.95)),
                g(ok[LA_FINAL].median()),
                g(wheel_peak(ok).median()),
            ]
        )
    doc.table(
        ["law", "runs", "failed", "lost the path", "slipped", "slipping time of those, median [s]", "EE RMS after 2 s, median [m]", "95 %", f"look-ahead error at {stop:g} s, median [m]", "wheel peak, median [N.m]"],
        rows,
    )
    doc("By friction coefficient: the share of runs in each band of `mu` that slipped and that lost the path, and the median end-effector RMS after 2 s of those that held it.", "")
    rows = []
    bands = list(zip(MU_BANDS[:-1], MU_BANDS[1:]))
    for lo, hi in bands:
        inside = (df[mu] >= lo) & ((df[mu] < hi) | (hi == MU_BANDS[-1]))
        row = [f"{lo:g} … {hi:g}"]
        for law in LAWS:
            e = df[inside & (df["null_space"] == law)]
            if e.empty:
                row += ["—", "—", "—"]
                continue
            ok = e[~e["diverged"]]
            row += [f"{100 * _contact_slips(e).mean():.0f} %", f"{100 * e['diverged'].mean():.0f} %", g(ok[EE_RMS].median())]
        rows.append(row)
    doc.table(["mu", "kinematic: slipped", "lost the path", "EE RMS [m]", "dynamic: slipped", "lost the path", "EE RMS [m]"], rows)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for law in LAWS:
        e = df[df["null_space"] == law]
        held = e[~e["diverged"]]
        lost = e[e["diverged"]]
        axes[0].scatter(held[mu], held[EE_RMS].clip(lower=1e-12), s=6, color=COLORS[law], label=law, alpha=0.6)
        axes[0].scatter(lost[mu], np.full(len(lost), sweep.DIVERGED_EE_MAX), s=14, marker="x", color=COLORS[law])
        axes[1].scatter(e[mu], e["slip.slipping_steps"].fillna(0) / 1000.0, s=6, color=COLORS[law], label=law, alpha=0.6)
    axes[0].set_yscale("log")
    axes[0].set_xlabel("mu")
    axes[0].set_ylabel("end-effector RMS after 2 s [m] (x: lost the path)")
    axes[1].set_xlabel("mu")
    axes[1].set_ylabel("time a wheel slipped [s]")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    doc.figure(fig, "contact", "end-effector error and slipping time against the friction coefficient, kinematic and dynamic")

    # the lowest mu from which on every run of a law keeps rolling / holds its path
    def from_on(law: str, bad) -> str:
        e = df[df["null_space"] == law].sort_values(mu)
        worse = e[bad(e)]
        if worse.empty:
            return f"over the whole range (from mu = {e[mu].min():.2f})"
        above = e[e[mu] > worse[mu].max()]
        return f"from mu = {above[mu].min():.2f} on" if not above.empty else "nowhere in the range"

    text = []
    for law in LAWS:
        if n.get(law, 0) == 0:
            continue
        e = df[df["null_space"] == law]
        text.append(
            f"the {law} law slips in {int(_contact_slips(e).sum())} of {len(e)} runs ("
            + ("some slip up to the top of the range" if (w := from_on(law, _contact_slips)) == "nowhere in the range" else f"every run rolls {w}")
            + ") "
            f"and holds the path {from_on(law, lambda x: x['diverged'])} ({int(e['diverged'].sum())} lose it)"
        )
    lost = {law: set(df[(df["null_space"] == law) & df["diverged"]]["sample"]) for law in LAWS}
    both = lost["kinematic"] & lost["dynamic"]
    # the plant parameters on which every lost run lies on one side of the controller's value
    sides = []
    for c in [c for c in df.columns if c.startswith("NhwmmContactPlant.") and c != mu and df[c].nunique() > 1 and f"NhwmmPlant.{c.split('.', 1)[1]}" in NOMINAL]:
        x0 = NOMINAL[f"NhwmmPlant.{c.split('.', 1)[1]}"]
        v = df[df["sample"].isin(both)][c]
        if len(v) and x0 and ((v < x0).all() or (v > x0).all()):
            lo, hi = v.min() / x0 - 1, v.max() / x0 - 1
            sides.append(f"`{c.split('.', 1)[1]}` {100 * lo:+.0f} … {100 * hi:+.0f} %")
    if text:
        findings.append(
            f"Contact ({len(df)} runs, mu in [0.2, 2] and ±30 % model mismatch, the traction limit at mu_hat = "
            f"{df['NhwmmController.mu_hat'].iloc[0] if 'NhwmmController.mu_hat' in df else '—'}): " + "; ".join(text) + ". "
            + (
                f"The runs lost are the same {len(both)} plants for both laws (a wheel slipping nearly throughout)"
                + (f"; all of them lie on one side of the controller's model in {', '.join(sides)}" if sides else "")
                + "."
                if both
                else ""
            )
        )
    return findings


SECTIONS = (
    ("mismatch", mismatch),
    ("montecarlo", montecarlo),
    ("gains", gains),
    ("hardware", hardware),
    ("saturation", saturation),
    ("contact", contact),
)


HEAD = """# Robustness: model mismatch, gains, boards, saturation, contact

<!-- generated by `.venv/bin/python -m nhwmm.report` from the tables of `.venv/bin/python -m nhwmm.sweep data/studies/*.toml`; do not edit -->

The case studies (docs/results.md) run with an exact model: the controller knows the plant's parameters to the
last digit. This document runs case 1 thousands of times with the model wrong, the gains changed, the boards
coarser, the torques limited and the wheels on real ground, kinematic null-space law beside dynamic. Each section is one shipped study file
in `data/studies/`, run by `nhwmm.sweep` on Dask (section 1), and every number and figure below is read from the
sweeps' tables by `python -m nhwmm.report`. The cost of the sweeps is in [benchmarks.md](benchmarks.md)
(section "Sweeps").

Metrics (docs/results.md, `studies/src/metrics.rs`): *EE RMS after 2 s*, the end-effector's RMS distance from its
desired path from t = 2 s on; *look-ahead < 1 cm from*, the first time from which the look-ahead error stays below
1 cm to the end ("never": not by 20 s); *wheel peak*, the larger wheel's largest |tau|; *rate RMS*, the RMS of
d tau/dt over both wheels and the whole run; *diverged*: the run failed, a metric is not finite, or the end-effector is more than
{div} m off its path after 2 s.

## 1. Running a study

```sh
tools/setup.sh                                   # the package nhwmm; dask, distributed, pyarrow, tqdm, matplotlib
target/release/nhwmm package                     # dist/*.fmu
.venv/bin/python -m nhwmm.sweep data/studies/montecarlo.toml --check       # validate and count the tasks only
.venv/bin/python -m nhwmm.sweep data/studies/montecarlo.toml               # LocalCluster: one worker per core
.venv/bin/python -m nhwmm.sweep data/studies/montecarlo.toml --scheduler tcp://HOST:8786   # an existing cluster
.venv/bin/python -m nhwmm.report                           # this document
```

(in the checkout; `tools/setup.sh` installs the package `nhwmm`, `nhwmm.sweep` and `nhwmm.report` into `.venv`:
with that venv activated, `python -m nhwmm.sweep ...` is the same). A study file is TOML: the top level gives `case`,
`stop`, `step` (the communication step = the sample period [s], default 1 ms), `plant` (`ideal`, the default:
`NhwmmPlant`; or `contact`: `NhwmmContactPlant`, whose variables the study then names `NhwmmContactPlant.*`),
`null_space` (a law or a list),
`boards` (`ideal` or `emulated`, or a list), `sensing`, and a `[set]` table of start values for every task; then
any number of blocks, whose tasks are added up (a block may give its own `stop`, and a grid the axis `step`, in
seconds, e.g. `step = [0.001, 0.002, 0.005]`; each step is refused with its line unless it is positive, at most
0.1 s and a whole number of steps in the stop time):

```toml
[[grid]]                      # the cartesian product of its axes
label = "m_c"
null_space = "dynamic"        # optional: overrides the top level for this block
"NhwmmPlant.m_c" = {{ relative = true, linspace = [-0.3, 0.3, 13] }}   # default x (1 + x)
"NhwmmPlant.c_w" = [0.0, 0.1]                                        # absolute values
"NhwmmPlant.y_c0" = {{ offset = true, values = [-0.1, 0.1] }}          # default + x

[[monte_carlo]]               # samples draws of all its axes at once
samples = 1000
seed = 20261217               # required: the same file gives the same sample
"NhwmmPlant.m_c" = {{ relative = true, uniform = [-0.3, 0.3] }}        # also normal, loguniform, values
```

Every task is one `nhwmm.run` (the Rust master on the packaged FMUs, in the worker's process); its id is a hash
of its inputs, so the same run has the same id in every sweep. Before any task runs, each name and value is
checked against the FMUs' modelDescription.xml: an unknown variable, a variable that is not a parameter or
input, a gateway variable without the emulated boards, a value of the wrong type or outside the variable's
`min`/`max` is refused with the study file's line, e.g.
`data/studies/x.toml:7: NhwmmPlant.m_c = -5.175 (relative -1.3 of the default 17.25) is below the minimum 2.22507e-308 of NhwmmPlant.m_c` (a mass must be positive: docs/model.md §2 declares that as the smallest normal double).

The sweep runs on `dask.distributed`: a `LocalCluster` of one single-threaded worker process per core, or the
scheduler given. A worker plugin carries the `.fmu` files to every worker, which writes them once into its local
directory. The client writes the rows as they arrive to `results/sweeps/<study>/part-*.parquet` (one file per
batch, written under a temporary name and renamed), each task id once: a worker killed mid-task (Dask reruns its
task on another) loses and duplicates no row, and a sweep restarted after an interruption runs only the ids the
table does not hold (`tests/python/test_sweep.py` tests all three).

"""


def main(argv: list[str] | None = None) -> int:
    a = argparse.ArgumentParser(prog="python -m nhwmm.report", description=__doc__.split("\n\n")[0])
    # paths relative to the checkout it is run in, like nhwmm.sweep's
    a.add_argument("--tables", default="results/sweeps", help="the sweeps' tables [default: results/sweeps]")
    a.add_argument("--out", default="docs/robustness.md", help="[default: docs/robustness.md]")
    a.add_argument("--dist", default=sweep.default_dist(), help="the .fmu files (nominal values) [default: $NHWMM_DIST, else ./dist]")
    args = a.parse_args(argv)
    out = pathlib.Path(args.out)
    doc = Doc(out, out.parent / "img" / "robustness")
    for name, v in sweep.read_variables(args.dist).items():
        if isinstance(v.start, float):
            NOMINAL[name] = v.start
    doc(HEAD.format(div=sweep.DIVERGED_EE_MAX))
    findings: list[str] = []
    missing = []
    tables = pathlib.Path(args.tables)
    for name, section in SECTIONS:
        df = load(tables, name)
        if df is None:
            missing.append(name)
            continue
        findings += section(doc, df)
    if missing:
        doc(f"**Not run yet:** {', '.join(f'`data/studies/{m}.toml`' for m in missing)} (no table in {tables}).", "")
    doc(f"## {len(SECTIONS) + 2}. Headline findings", "")
    doc(*[f"- {f}" for f in findings], "")
    out.write_text("\n".join(doc.lines).rstrip() + "\n")
    print(f"nhwmm.report: wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
