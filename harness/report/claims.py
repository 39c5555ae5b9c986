"""The paper's claims, each quoted, measured and judged: the table at the top of report.md.

Each claim is a sentence of the paper (quoted verbatim from its text) with the quantity that
tests it, the value that quantity takes in the built sections' ``numbers``, a threshold with
its source, and a `Verdict`. Values are never typed in here: they are read from the sections
(`build_claims`), except the time-scales claim, whose evidence is symbolic and computed here
(`harness.studies.time_scales.compare_time_scales`).

The verdicts follow one rule wherever a claim is tested at a point of the paper (a figure's
parameters): the point's error above the threshold refutes the claim there; below it, the
claim is confirmed only within the range where the validity maps keep the error below the
threshold, or confirmed outright if the maps find no point above it. A claim whose section was
not built, or whose numbers lack a key, is "not tested", with the reason.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from harness.report.section import Section, Table
from harness.studies.oscillator_msm import LEVELS
from harness.studies.time_scales import FIRST_ORDER_CUBIC, TimeScalesComparison, compare_time_scales

#: The agreement a user needs of the MSM: 1 % in period and in waveform (of the amplitude).
#: The paper states no tolerance for any of its agreements; 1 % is the lower of the validity
#: maps' contour levels (a phase drift of 0.06 rad per period), so that their 1 % crossings are
#: the range within which a confirmed claim holds.
AGREEMENT = LEVELS[0]
AGREEMENT_SOURCE = "a user's need, in period and waveform / amplitude; the paper gives none"
#: The presets of Fig. 2.
FIG2_PRESETS = ("fig2a", "fig2b")
#: Where the numerics' own accuracy is read: the reference runs of the time histories.
NUMERICS_PRESETS = ("fig2a", "fig2b", "fig6")
#: Characters of a quote kept in the Markdown table.
QUOTE_CHARS = 90


class Verdict(enum.Enum):
    """What the numbers say of a claim."""

    CONFIRMED = "confirmed"
    REFUTED = "refuted"
    CONFIRMED_WITHIN = "confirmed only within a stated range"
    NOT_TESTED = "not tested"


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim of the paper and its verdict.

    Attributes
    ----------
    id : str
        Its key in report.json ``claims``.
    quote : str
        The paper's words, verbatim from its text (LaTeX included).
    where : str
        Its place in the paper: section, figure or equation.
    quantity : str
        What is measured to test it.
    value : float, bool or None
        The measured quantity (None when not tested).
    threshold : float or None
        What ``value`` is judged against (None for an exact symbolic identity or when not tested).
    threshold_source : str
        Where the threshold comes from.
    verdict : Verdict
    range_note : str
        The range within which it holds, the numbers behind the verdict, or why it was not tested.
    """

    id: str
    quote: str
    where: str
    quantity: str
    value: float | bool | None
    threshold: float | None
    threshold_source: str
    verdict: Verdict
    range_note: str

    def as_json(self) -> dict[str, Any]:
        """The claim as report.json ``claims`` holds it (the verdict as its text)."""
        return {**dataclasses.asdict(self), "verdict": self.verdict.value}


class _Missing(Exception):
    """An input a claim needs is absent: the claim is not tested, with this reason."""


def _lookup(value: Any, path: Sequence[str | int], origin: str) -> Any:
    """``value[path[0]][path[1]]...``, or `_Missing` naming ``origin`` and the path."""
    for step in path:
        try:
            value = value[step]
        except (KeyError, IndexError, TypeError):
            raise _Missing(f"{origin} has no numbers {'.'.join(map(str, path))}") from None
    return value


def _get(sections: Mapping[str, Section], key: str, *path: str | int) -> Any:
    """The section ``key``'s numbers at ``path``, or `_Missing`."""
    if key not in sections:
        raise _Missing(f"section {key!r} was not built")
    return _lookup(sections[key].numbers, path, f"section {key!r}")


@dataclasses.dataclass(frozen=True)
class _Statement:
    """What a claim is, before it is judged."""

    id: str
    quote: str
    where: str
    quantity: str
    threshold_source: str

    def judged(self, value: float | bool, threshold: float | None, verdict: Verdict, note: str) -> Claim:
        return Claim(self.id, self.quote, self.where, self.quantity, value, threshold, self.threshold_source, verdict, note)

    def not_tested(self, reason: str) -> Claim:
        return Claim(self.id, self.quote, self.where, self.quantity, None, None, self.threshold_source, Verdict.NOT_TESTED, reason)


def _pct(value: float) -> str:
    return f"{100.0 * value:.3g} %"


def _g(value: float | None) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.3g}"


def _finite(values: Iterable[Any]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(v)]


def _measured(value: float, what: str) -> float:
    """``value``, or `_Missing` if it is not a number: NaN compares false and would pass any threshold."""
    if not _finite((value,)):
        raise _Missing(f"{what} is not finite, got {value!r}")
    return float(value)


# --- Figs. 2 and 6: the MSM against the reference -----------------------------------------

FIG2 = "The comparison between the numerical and the analytical solutions confirms correctness of the employed asymptotic approach."


def _fig2_statement(preset: str) -> _Statement:
    return _Statement(
        id=f"{preset}-agreement",
        quote=FIG2,
        where=f"Sec. 2.3, Fig. {preset[3:]}",
        quantity=f"{preset}: the larger of |T33 / T - 1| (period of (33) against the exact one) and the waveform-only x error / amplitude",
        threshold_source=AGREEMENT_SOURCE,
    )


def _oscillator_range(sections: Mapping[str, Section]) -> tuple[bool, str]:
    """(whether the oscillator's validity maps hold a point above `AGREEMENT`, the b0 below which (33) and
    the waveform stay within it along each slice's other axis)."""
    level = str(AGREEMENT)
    parts, exceeded = [], False
    for axis in ("lam", "alpha"):
        plane = _get(sections, "msm_validity_oscillator", "slices", axis)
        origin = f"msm_validity_oscillator slice {axis!r}"
        columns = (_lookup(plane, ("columns", *path), origin) for path in (("value",), ("eq33_b0", level), ("waveform_b0", level)))
        limits = []
        for value, eq33, waveform in zip(*columns):
            crossing = _finite((eq33, waveform))
            # A crossing on the grid is a point of the map above `AGREEMENT` (the areas inside
            # the contours are not stated on a quick grid; the crossings always are).
            exceeded |= bool(crossing)
            limits.append(f"b0 < {min(crossing):.2g} at {axis} = {value:.2g}" if crossing else f"all b0 at {axis} = {value:.2g}")
        parts.append(f"{_lookup(plane, ('description',), origin)}: " + ", ".join(limits))
    return exceeded, f"The validity maps keep (33) and the waveform within {_pct(AGREEMENT)} for " + "; ".join(parts)


def _fig2_claim(sections: Mapping[str, Section], preset: str) -> Claim:
    statement = _fig2_statement(preset)
    period_error = _get(sections, "time_histories", preset, "period", "msm_eq33") / _get(
        sections, "time_histories", preset, "period", "exact"
    ) - 1.0
    waveform = _get(sections, "time_histories", preset, "waveform_errors_relative", "msm", "x")
    # Each checked: max() of a NaN and a number returns whichever comes first.
    value = max(_measured(abs(period_error), f"{preset} period error"), _measured(waveform, f"{preset} waveform error"))
    params = {name: _get(sections, "time_histories", preset, "params", name) for name in ("alpha1", "alpha2", "lam")}
    params["b0"] = _get(sections, "time_histories", preset, "initial", "b0")
    measured = (
        ", ".join(f"{name} = {given:g}" for name, given in params.items())
        + f": period error of (33) {_pct(period_error)}, waveform-only x error {_pct(waveform)} of the amplitude"
    )
    return _against_the_maps(statement, sections, value, measured, _oscillator_range, here=" here", separator=". ")


FIG6_STATEMENT = _Statement(
    id="fig6-agreement",
    quote="Section 3 deals with the spring in series pendulum, where the asymptotical solution has been found and compared with the direct numerical simulation.",
    where="Sec. 1 (of Sec. 3.3, Fig. 6, which shows the comparison but states no outcome in words)",
    quantity="fig6: the largest of |T_z / T_z,ref - 1|, |T_phi / T_phi,ref - 1| of (41)-(43) and the waveform-only errors / amplitude of z1, z2, phi",
    threshold_source=AGREEMENT_SOURCE,
)


def _pendulum_range(sections: Mapping[str, Section]) -> tuple[bool, str]:
    """(whether the pendulum's validity map holds a point above `AGREEMENT`, the largest amplitude scale within it per w)."""
    level = f"{AGREEMENT:g}"
    names = ("period", "waveform")
    ws = _get(sections, "msm_validity_pendulum", "ws")
    exceeded = any(_get(sections, "msm_validity_pendulum", "fraction_above", name, level) > 0.0 for name in names)
    parts = [
        f"{name} within {_pct(AGREEMENT)} up to amplitude scale "
        + ", ".join(
            f"{_g(scale)} (w = {w:.2g})"
            for w, scale in zip(ws, _get(sections, "msm_validity_pendulum", "largest_scale_below", name, level))
        )
        for name in names
    ]
    return exceeded, "over the pendulum's validity map (n/a: at no scale of the map): " + "; ".join(parts)


def _fig6_claim(sections: Mapping[str, Section]) -> Claim:
    statement = FIG6_STATEMENT
    period_errors = {
        s: _get(sections, "time_histories", "fig6", "period", s, "msm") / _get(sections, "time_histories", "fig6", "period", s, "reference")
        - 1.0
        for s in ("z", "phi")
    }
    waveform = _get(sections, "time_histories", "fig6", "waveform_errors_relative", "msm")
    value = max(
        *(_measured(abs(e), f"fig6 T_{s} error") for s, e in period_errors.items()),
        *(_measured(e, f"fig6 {s} waveform error") for s, e in waveform.items()),
    )
    measured = (
        "period errors "
        + ", ".join(f"{_pct(e)} (T_{s})" for s, e in period_errors.items())
        + "; waveform-only errors "
        + ", ".join(f"{_pct(e)} ({s})" for s, e in waveform.items())
    )
    return _against_the_maps(statement, sections, value, measured, _pendulum_range, here=" at Fig. 6", separator="; ")


def _against_the_maps(
    statement: _Statement,
    sections: Mapping[str, Section],
    value: float,
    measured: str,
    range_of: Callable[[Mapping[str, Section]], tuple[bool, str]],
    *,
    here: str,
    separator: str,
) -> Claim:
    """Refuted where ``value`` is above `AGREEMENT` at the figure's own point; else confirmed, or
    confirmed within the range that ``range_of`` reads off the validity maps (unknown without them)."""
    try:
        exceeded, where = range_of(sections)
    except _Missing as missing:
        exceeded, where = None, f"range unknown ({missing})"
    if value > AGREEMENT:
        return statement.judged(value, AGREEMENT, Verdict.REFUTED, f"{measured}: above {_pct(AGREEMENT)}{here}{separator}{where}")
    verdict = Verdict.CONFIRMED if exceeded is False else Verdict.CONFIRMED_WITHIN
    return statement.judged(value, AGREEMENT, verdict, f"{measured}{separator}{where}")


# --- Fig. 3 and Fig. 4 --------------------------------------------------------------------

HARD_SPRINGS = _Statement(
    id="hard-springs-period",
    quote=r"nonlinear with hard characteristics ( $\alpha_{i}>0$ ), the period of oscillations is smaller than $2 \pi$",
    where="Sec. 2.3, after (33); Figs. 3 and 4",
    quantity="the largest exact period T (quadrature) with alpha1, alpha2 > 0 over the Fig. 3 grid and the Fig. 4 curve",
    threshold_source="physics: 2 pi is the linear period, T of (33) at alpha1 = alpha2 = 0",
)


def _hard_springs_claim(sections: Mapping[str, Section]) -> Claim:
    alpha = _get(sections, "fig3", "alpha")
    grid = _get(sections, "fig3", "maps", "exact_period")  # [alpha2 index][alpha1 index]
    fig3 = _finite(t for a2, row in zip(alpha, grid) for a1, t in zip(alpha, row) if a1 > 0.0 and a2 > 0.0)
    lam, b0 = _get(sections, "fig3", "lam"), _get(sections, "fig3", "b0")
    fig4_alpha = (_get(sections, "fig4", "alpha1"), _get(sections, "fig4", "alpha2"))
    fig4 = _finite(_get(sections, "fig4", "exact_period")) if min(fig4_alpha) > 0.0 else []
    fig4_lam = _finite(_get(sections, "fig4", "lam"))
    if not fig3 + fig4:
        raise _Missing("no exact period with alpha1, alpha2 > 0 in fig3 or fig4")
    value = max(fig3 + fig4)
    where = (
        f"{len(fig3)} points of alpha1, alpha2 in (0, {max(alpha):g}] at lam = {lam:g}, b0 = {b0:g} (fig3; stored to 4 digits) "
        f"and {len(fig4)} of lam in [{min(fig4_lam):g}, {max(fig4_lam):g}] at alpha1 = {fig4_alpha[0]:g}, "
        f"alpha2 = {fig4_alpha[1]:g} (fig4); largest T = {value:.5g}, 2 pi = {math.tau:.5g}"
    )
    verdict = Verdict.CONFIRMED if value < math.tau else Verdict.REFUTED
    return HARD_SPRINGS.judged(value, math.tau, verdict, where)


FIG4_EXTREMA = _Statement(
    id="fig4-extrema",
    quote=r"The position and value of the both extrema values observed in Fig. 4 strongly depend on the nonlinearity $\alpha_{1}, \alpha_{2}$ of the applied springs.",
    where="Sec. 2.3, Fig. 4",
    quantity="how many of Fig. 4's curves (T of (33), A of (31)) have an extremum below the fold (root-solved)",
    threshold_source="the paper: 'both extrema', one of T and one of A",
)


def _fig4_claim(sections: Mapping[str, Section]) -> Claim:
    extrema = [
        {name: _lookup(extremum, (name,), "fig4 extremum") for name in ("quantity", "kind", "lam", "value")}
        for extremum in _get(sections, "fig4", "extrema")
    ]
    fold_lam = _get(sections, "fig4", "fold_lam")
    alphas = (_get(sections, "fig4", "alpha1"), _get(sections, "fig4", "alpha2"))
    lam, exact = _get(sections, "fig4", "lam"), _get(sections, "fig4", "exact_period")
    quantities = {extremum["quantity"] for extremum in extrema}
    both = 2.0  # the paper's "both extrema": one of T, one of A
    found = "; ".join(
        f"{e['quantity']} {e['kind']} {e['value']:.5g} at lam = {e['lam']:.4g}"
        + ("" if fold_lam is None else f" (lam / fold lam = {e['lam'] / fold_lam:.3g})")
        for e in extrema
    )
    finite = [(t, x) for t, x in zip(exact, lam) if t is not None and math.isfinite(t)]
    peak = max(range(len(finite)), key=lambda i: finite[i][0]) if finite else None
    exact_text = (
        ""
        if peak is None
        else f"; the exact T on the grid peaks at lam = {finite[peak][1]:.3g}"
        + (" (interior: the T maximum is the system's, not only (33)'s)" if 0 < peak < len(finite) - 1 else " (at the grid's end)")
    )
    untested = (
        f"only partly testable: the fig4 section has one (alpha1, alpha2) = ({alphas[0]:g}, {alphas[1]:g}), so the "
        "dependence on alpha1, alpha2 is not tested, only that both extrema exist there"
    )
    if len(quantities) < both:
        return FIG4_EXTREMA.judged(
            float(len(quantities)), both, Verdict.REFUTED, f"extrema below the fold: {found or 'none'}{exact_text}; {untested}"
        )
    return FIG4_EXTREMA.judged(float(len(quantities)), both, Verdict.CONFIRMED_WITHIN, f"{found}{exact_text}; {untested}")


# --- Figs. 7 and 8 ------------------------------------------------------------------------

FIG7_8 = _Statement(
    id="fig7-8-periods",
    quote=r"The period of oscillations depends, among other, on the parameters $\lambda$ and $w$. These relations can be derived from the asymptotic solutions.",
    where="Sec. 3.3, Figs. 7 and 8",
    quantity="the largest |T_formula / T_ref - 1| of T_z and T_phi of (41)-(43) over Fig. 7's lam and Fig. 8's w points, both variants",
    threshold_source=AGREEMENT_SOURCE,
)


def _fig7_8_claim(sections: Mapping[str, Section]) -> Claim:
    band = _get(sections, "fig7_8", "resonance_band_w")
    # The worst period error at each point over both signals and the variants' references.
    worst: dict[tuple[str, float], float] = {}
    unresolved: set[tuple[str, float]] = set()
    for axis in ("lam", "w"):
        for points in _get(sections, "fig7_8", f"{axis}_curve").values():
            for point in points:
                where = f"a fig7_8 {axis} point"
                errors = _finite(_lookup(point, ("period_error",), where).values())
                key = (axis, _lookup(point, (axis,), where))
                if errors:
                    worst[key] = max(worst.get(key, 0.0), *errors)
                if not _lookup(point, ("resolved",), where):
                    unresolved.add(key)
    if not worst:
        raise _Missing("section 'fig7_8' holds no period error")
    passing = [f"{axis} = {x:.3g}" for (axis, x), e in worst.items() if e <= AGREEMENT]
    failing = [f"{axis} = {x:.3g} ({_pct(e)})" for (axis, x), e in worst.items() if e > AGREEMENT]
    value = max(worst.values())
    note = (
        f"within {_pct(AGREEMENT)} at {', '.join(passing) or 'no point'}; above at {', '.join(failing) or 'no point'}; "
        f"the internal resonance 4 w^2 = 1 lies in w = [{band[0]:.3g}, {band[1]:.3g}]; the reference's lines are "
        f"unresolved at {', '.join(f'{axis} = {x:.3g}' for axis, x in sorted(unresolved)) or 'no point'}"
    )
    verdict = Verdict.CONFIRMED if not failing else Verdict.CONFIRMED_WITHIN if passing else Verdict.REFUTED
    return FIG7_8.judged(value, AGREEMENT, verdict, note)


# --- Sec. 4: numerical confirmation and the time scales -----------------------------------

NUMERICS = _Statement(
    id="numerical-confirmation",
    quote="The correctness of the results has been confirmed by direct numerical simulations.",
    where="Sec. 4 (Conclusions)",
    quantity=(
        "our numerics' worst error (the reference's energy drift and junction residual at fig2a, fig2b, fig6; "
        "Richardson-corrected MuJoCo against the reference); the verdict follows the MSM cases judged against them"
    ),
    threshold_source="the report's MuJoCo goal (tiny_mass goal target): the numerics must agree this well to judge a 1 % claim",
)


def _numerics_claim(sections: Mapping[str, Section], cases: Sequence[Claim]) -> Claim:
    drifts = [_get(sections, "time_histories", p, "energy_drift", "reference") for p in NUMERICS_PRESETS]
    residuals = [_get(sections, "time_histories", p, "junction_residual") for p in NUMERICS_PRESETS]
    mujoco = [_get(sections, "tiny_mass", "corrections", p, "errors", "richardson3") for p in NUMERICS_PRESETS]
    target = _get(sections, "tiny_mass", "goal", "target")
    errors = _finite(drifts + residuals + mujoco)
    if len(errors) < len(drifts + residuals + mujoco):
        raise _Missing("a numerics error of time_histories or tiny_mass is not finite")
    value = max(errors)
    accuracy = (
        f"reference energy drift <= {max(drifts):.2g}, junction residual <= {max(residuals):.2g}, "
        f"MuJoCo (Richardson, 3 runs) within {max(mujoco):.2g} of the reference"
    )
    paper = "the paper publishes no numerics (no method, tolerance or data), so only ours are judged"
    if value > target:
        return NUMERICS.judged(value, target, Verdict.NOT_TESTED, f"{accuracy}: our numerics are too coarse to judge the MSM; {paper}")
    tested = [case for case in cases if case.verdict is not Verdict.NOT_TESTED]
    agree = [case.id for case in tested if case.verdict in (Verdict.CONFIRMED, Verdict.CONFIRMED_WITHIN)]
    disagree = [case.id for case in tested if case.verdict is Verdict.REFUTED]
    if not tested:
        return NUMERICS.judged(value, target, Verdict.NOT_TESTED, f"{accuracy}; no MSM case was tested; {paper}")
    verdict = Verdict.REFUTED if not agree else Verdict.CONFIRMED if not disagree else Verdict.CONFIRMED_WITHIN
    note = f"{accuracy}. Against them the MSM agrees at {', '.join(agree) or 'no case'}, not at {', '.join(disagree) or 'no case'}; {paper}"
    return NUMERICS.judged(value, target, verdict, note)


TIME_SCALES = _Statement(
    id="two-time-scales",
    quote=(
        "It turned out that in the case of one dimensional oscillator the approximate analytical solutions obtained "
        "using three time scales has the same form when only two time scales are adapted while solving this problem."
    ),
    where="Sec. 4 (Conclusions); Sec. 2.2 after (32)",
    quantity="the multiple-scales solutions with (T0, T2) and (T0, T1, T2) to eps^2 under ordering (10): amplitude equation, frequency, waveform, secular residue",
    threshold_source="exact: sympy.expand of each difference is 0 (harness.studies.time_scales)",
)


def _time_scales_claim(comparison: TimeScalesComparison, control: TimeScalesComparison) -> Claim:
    strength = (
        "a weak claim: under ordering (10) the cubic enters at eps^2, so the eps^1 equations are homogeneous and T1 is "
        "inert by construction; with the cubic at eps^1 instead the same comparison gives "
        f"same form = {control.same_form} ({control.statement})"
    )
    verdict = Verdict.CONFIRMED if comparison.same_form else Verdict.REFUTED
    return TIME_SCALES.judged(comparison.same_form, None, verdict, f"{comparison.statement}; {strength}")


# --- The table ----------------------------------------------------------------------------


def build_claims(
    sections: Mapping[str, Section], *, time_scales: TimeScalesComparison | None = None
) -> tuple[Claim, ...]:
    """Every claim of the paper the report tests, judged from the built sections' numbers.

    Parameters
    ----------
    sections : mapping of str to Section
        The built sections by key (``"time_histories"``, ``"fig3"``, ...); any may be absent,
        and each claim that needs an absent one is "not tested".
    time_scales : TimeScalesComparison, optional
        The evidence for the time-scales claim; default `compare_time_scales` under the paper's
        ordering (10).

    Returns
    -------
    tuple of Claim
        In the paper's order; the claim of Sec. 4 on numerical confirmation follows the cases
        of Figs. 2 and 6 it rests on.
    """
    for key, section in sections.items():
        if not isinstance(section, Section) or section.key != key:
            raise ValueError(f"sections must map each key to its Section, got {key!r}: {section!r}")
    fig2 = [_judge(_fig2_statement(preset), _fig2_claim, sections, preset) for preset in FIG2_PRESETS]
    fig6 = _judge(FIG6_STATEMENT, _fig6_claim, sections)
    comparison = compare_time_scales() if time_scales is None else time_scales
    return (
        *fig2,
        _judge(HARD_SPRINGS, _hard_springs_claim, sections),
        _judge(FIG4_EXTREMA, _fig4_claim, sections),
        fig6,
        _judge(FIG7_8, _fig7_8_claim, sections),
        _judge(NUMERICS, _numerics_claim, sections, (*fig2, fig6)),
        _time_scales_claim(comparison, compare_time_scales(FIRST_ORDER_CUBIC)),
    )


def _judge(statement: _Statement, builder: Callable[..., Claim], *args: Any) -> Claim:
    """``builder(*args)``, or the claim not tested if an input it reads is missing."""
    try:
        return builder(*args)
    except _Missing as missing:
        return statement.not_tested(str(missing))


def _value_text(value: float | bool | None) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:.3g}"


def _shortened(quote: str) -> str:
    return quote if len(quote) <= QUOTE_CHARS else quote[: QUOTE_CHARS - 1].rstrip() + "…"


#: How a verdict is set in the table: a refutation stands out, an untested claim is set apart.
_VERDICT_FORMAT = {Verdict.REFUTED: "**{}**", Verdict.NOT_TESTED: "*{}*"}


def claims_markdown(claims: Sequence[Claim]) -> str:
    """The claims as a Markdown section: a table, then each claim's range or reason."""
    counts = ", ".join(f"{sum(c.verdict is v for c in claims)} {v.value}" for v in Verdict)
    table = Table(
        header=("claim (where)", "quantity", "value", "threshold (source)", "verdict"),
        rows=tuple(
            (
                f"{c.id}: \"{_shortened(c.quote)}\" ({c.where})",
                c.quantity,
                _value_text(c.value),
                f"{_value_text(c.threshold)} ({c.threshold_source})",
                _VERDICT_FORMAT.get(c.verdict, "{}").format(c.verdict.value),
            )
            for c in claims
        ),
    )
    notes = [f"- **{c.id}**: {c.range_note}" for c in claims]
    return "\n".join(["## Claims of the paper", "", f"{len(claims)} claims: {counts}.", "", table.markdown(), "", *notes])
