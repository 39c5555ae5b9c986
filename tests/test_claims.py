"""The claims table (`harness.report.claims`): each claim of the paper, measured and judged.

The sections here are made by hand: their numbers carry the keys the real sections write
(time_histories, fig3, fig4, fig7_8, msm_validity_oscillator, msm_validity_pendulum,
tiny_mass) with values near those of a quick report, so each verdict can be pushed across its
threshold. One test reads the session's real quick report.
"""

import copy
import json
import math
import os
import re
from pathlib import Path

import pytest

from harness.report import claims as cl
from harness.report.claims import AGREEMENT, Verdict, build_claims, claims_markdown
from harness.report.section import Section
from harness.studies.time_scales import FIRST_ORDER_CUBIC, compare_time_scales

PAPER = Path(os.environ.get("HARNESS_PAPER", "/work/shared/paper/000_3fac67ec6af22086.txt"))
REQUIRED_KEYS = {"id", "quote", "where", "quantity", "value", "threshold", "verdict"}


def _oscillator_run(lam, alpha1, alpha2, b0, period_error, waveform):
    exact = 2.0 * math.pi
    return {
        "params": {"lam": lam, "alpha1": alpha1, "alpha2": alpha2},
        "initial": {"b0": b0},
        "period": {"exact": exact, "msm_eq33": exact * (1.0 + period_error)},
        "waveform_errors_relative": {"msm": {"z1": 0.5, "z2": 0.5, "x": waveform}},
        "energy_drift": {"reference": 2e-15},
        "junction_residual": 7e-16,
    }


def _slice(description):
    return {
        "description": description,
        "columns": {"value": [0.1, 10.0], "eq33_b0": {"0.01": [0.44, 0.031]}, "waveform_b0": {"0.01": [None, 0.06]}},
    }


def _point(axis_value, axis, error, resolved=True):
    other = {"lam": 2.5, "w": 0.7}
    other[axis] = axis_value
    return {**other, "period_error": {"z": error, "phi": error / 2.0}, "resolved": resolved}


def _numbers():
    """Numbers of every section a claim reads, near a quick report's: every claim passes."""
    return {
        "time_histories": {
            "fig2a": _oscillator_run(8.0, 0.8, 1.4, 0.1, -0.005, 0.002),
            "fig2b": _oscillator_run(0.1, 1.9, 1.4, 0.5, -0.0073, 0.003),
            "fig6": {
                "period": {"z": {"reference": 6.109, "msm": 6.098}, "phi": {"reference": 9.068, "msm": 9.085}},
                "waveform_errors_relative": {"msm": {"z1": 0.005, "z2": 0.004, "phi": 0.002}},
                "energy_drift": {"reference": 1.4e-13},
                "junction_residual": 7e-16,
            },
        },
        "fig3": {
            "lam": 1.0,
            "b0": 0.8,
            "alpha": [0.0, 1.0, 2.0],
            # [alpha2 index][alpha1 index]; None: masked beyond the fold.
            "maps": {"exact_period": [[6.283, 6.0, 5.9], [6.1, 5.8, None], [6.0, 5.7, 5.5]]},
        },
        "fig4": {
            "alpha1": 0.8,
            "alpha2": 1.4,
            "lam": [0.1, 0.68, 5.0, 10.0],
            "exact_period": [6.2534, 6.2601, 6.1, None],
            "fold_lam": 8.18,
            "extrema": [
                {"quantity": "T", "kind": "max", "lam": 0.64, "value": 6.2601},
                {"quantity": "A", "kind": "max", "lam": 7.65, "value": 0.6157},
            ],
        },
        "fig7_8": {
            "resonance_band_w": [0.487, 0.512],
            "lam_curve": {v: [_point(0.2, "lam", 0.0027), _point(2.5, "lam", 0.0018)] for v in ("printed", "corrected")},
            "w_curve": {v: [_point(0.3, "w", 0.0033), _point(0.7, "w", 0.0018)] for v in ("printed", "corrected")},
        },
        "msm_validity_oscillator": {
            "slices": {
                "lam": _slice("(b0, lam) at alpha1 = 0.8, alpha2 = 1.4"),
                "alpha": _slice("(b0, alpha) with alpha1 = alpha2 = alpha at lam = 1"),
            }
        },
        "msm_validity_pendulum": {
            "ws": [0.3, 0.7],
            "fraction_above": {"period": {"0.01": 0.375, "0.1": 0.125}, "waveform": {"0.01": 0.875, "0.1": 0.375}},
            "largest_scale_below": {
                "period": {"0.01": [1.0, 1.0], "0.1": [1.0, 1.0]},
                "waveform": {"0.01": [0.125, None], "0.1": [1.0, 1.0]},
            },
        },
        "tiny_mass": {
            "goal": {"target": 1e-5},
            "corrections": {p: {"errors": {"richardson3": 2.3e-7}} for p in ("fig2a", "fig2b", "fig6")},
        },
    }


def _sections(numbers):
    return {key: Section(key=key, title=key, body="", numbers=value) for key, value in numbers.items()}


def _claims(numbers=None, **kwargs):
    return {claim.id: claim for claim in build_claims(_sections(_numbers() if numbers is None else numbers), **kwargs)}


def _changed(path, value):
    """`_numbers` with the entry at ``path`` (keys and indices) set to ``value``."""
    numbers = copy.deepcopy(_numbers())
    target = numbers
    for step in path[:-1]:
        target = target[step]
    target[path[-1]] = value
    return numbers


def _normalised(text):
    return re.sub(r"\s+", " ", text).strip()


# --- What every claim carries ---------------------------------------------------------


def test_every_quote_occurs_verbatim_in_the_paper():
    if not PAPER.is_file():
        pytest.skip(f"the paper's text is not at {PAPER} (set HARNESS_PAPER)")
    paper = _normalised(PAPER.read_text(encoding="utf-8"))
    claims = _claims().values()
    assert len(claims) >= 7
    for claim in claims:
        assert _normalised(claim.quote) in paper, claim.id


def test_json_form_has_the_required_keys_and_the_verdict_as_text():
    for claim in _claims().values():
        form = json.loads(json.dumps(claim.as_json(), allow_nan=False))
        assert REQUIRED_KEYS <= form.keys()
        assert Verdict(form["verdict"]) is claim.verdict
        assert form["value"] == claim.value


def test_a_section_not_built_leaves_its_claims_not_tested_with_the_reason():
    numbers = _numbers()
    del numbers["fig4"]
    claims = _claims(numbers)
    for name in ("fig4-extrema", "hard-springs-period"):
        assert claims[name].verdict is Verdict.NOT_TESTED
        assert claims[name].value is None
        assert "'fig4' was not built" in claims[name].range_note
    assert claims["fig2a-agreement"].verdict is not Verdict.NOT_TESTED


def test_no_section_at_all_leaves_every_numeric_claim_not_tested():
    claims = build_claims({})
    assert [c.id for c in claims if c.verdict is not Verdict.NOT_TESTED] == ["two-time-scales"]


def test_a_key_missing_from_a_built_section_is_named():
    numbers = _numbers()
    del numbers["fig4"]["extrema"]  # as in a report written before the extrema were root-solved
    claim = _claims(numbers)["fig4-extrema"]
    assert claim.verdict is Verdict.NOT_TESTED
    assert "extrema" in claim.range_note


@pytest.mark.parametrize(
    ("path", "claim"),
    [
        (("time_histories", "fig2b", "period", "msm_eq33"), "fig2b-agreement"),
        (("time_histories", "fig6", "waveform_errors_relative", "msm", "z2"), "fig6-agreement"),
    ],
)
def test_a_nan_error_is_not_tested_rather_than_passed(path, claim):
    judged = _claims(_changed(path, float("nan")))[claim]
    assert judged.verdict is Verdict.NOT_TESTED
    assert "not finite" in judged.range_note


def test_sections_under_another_key_are_rejected():
    sections = _sections(_numbers())
    sections["fig3"] = sections["fig4"]
    with pytest.raises(ValueError, match="must map each key to its Section"):
        build_claims(sections)


# --- Figs. 2 and 6 --------------------------------------------------------------------


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_fig2_period_error_of_eq33_above_1_percent_refutes_and_below_confirms_within_the_maps(preset):
    # 1 % is `AGREEMENT`; 0.99 and 1.01 of it lie on either side.
    below = _claims(_changed(("time_histories", preset, "period", "msm_eq33"), 2 * math.pi * (1 - 0.99 * AGREEMENT)))
    above = _claims(_changed(("time_histories", preset, "period", "msm_eq33"), 2 * math.pi * (1 - 1.01 * AGREEMENT)))
    claim = f"{preset}-agreement"
    assert below[claim].verdict is Verdict.CONFIRMED_WITHIN
    assert below[claim].value == pytest.approx(0.99 * AGREEMENT, rel=1e-12)
    assert "b0 < 0.031 at lam = 10" in below[claim].range_note
    assert above[claim].verdict is Verdict.REFUTED
    assert above[claim].value == pytest.approx(1.01 * AGREEMENT, rel=1e-12)


def test_fig2_waveform_error_alone_refutes():
    claims = _claims(_changed(("time_histories", "fig2b", "waveform_errors_relative", "msm", "x"), 1.01 * AGREEMENT))
    assert claims["fig2b-agreement"].verdict is Verdict.REFUTED


def test_fig2_is_confirmed_outright_when_no_error_of_the_maps_reaches_1_percent():
    numbers = _numbers()
    for plane in numbers["msm_validity_oscillator"]["slices"].values():
        for field in ("eq33_b0", "waveform_b0"):
            plane["columns"][field]["0.01"] = [None, float("nan")]
    claim = _claims(numbers)["fig2b-agreement"]
    assert claim.verdict is Verdict.CONFIRMED
    assert "all b0 at lam = 10" in claim.range_note
    numbers["msm_validity_oscillator"]["slices"]["alpha"]["columns"]["waveform_b0"]["0.01"][1] = 0.5
    assert _claims(numbers)["fig2b-agreement"].verdict is Verdict.CONFIRMED_WITHIN


def test_fig2_without_the_validity_maps_is_confirmed_only_at_its_preset():
    numbers = _numbers()
    del numbers["msm_validity_oscillator"]
    claim = _claims(numbers)["fig2b-agreement"]
    assert claim.verdict is Verdict.CONFIRMED_WITHIN
    assert "range unknown" in claim.range_note


@pytest.mark.parametrize("signal", ["z1", "z2", "phi"])
def test_fig6_waveform_error_above_1_percent_in_any_signal_refutes(signal):
    claims = _claims(_changed(("time_histories", "fig6", "waveform_errors_relative", "msm", signal), 1.01 * AGREEMENT))
    assert claims["fig6-agreement"].verdict is Verdict.REFUTED


def test_fig6_period_error_crossing_1_percent_flips_the_verdict():
    reference = 9.068
    below = _claims(_changed(("time_histories", "fig6", "period", "phi", "msm"), reference * (1 + 0.99 * AGREEMENT)))
    above = _claims(_changed(("time_histories", "fig6", "period", "phi", "msm"), reference * (1 + 1.01 * AGREEMENT)))
    assert below["fig6-agreement"].verdict is Verdict.CONFIRMED_WITHIN
    assert above["fig6-agreement"].verdict is Verdict.REFUTED
    assert above["fig6-agreement"].value == pytest.approx(1.01 * AGREEMENT, rel=1e-12)


# --- Figs. 3 and 4 --------------------------------------------------------------------


def test_hard_springs_period_above_2_pi_anywhere_with_both_alphas_positive_refutes():
    assert _claims()["hard-springs-period"].verdict is Verdict.CONFIRMED
    assert _claims()["hard-springs-period"].value == pytest.approx(6.2601)
    longer = _claims(_changed(("fig3", "maps", "exact_period", 2, 2), math.tau * (1 + 1e-6)))
    assert longer["hard-springs-period"].verdict is Verdict.REFUTED
    assert _claims(_changed(("fig4", "exact_period", 0), math.tau * (1 + 1e-6)))["hard-springs-period"].verdict is Verdict.REFUTED


def test_hard_springs_ignore_the_grid_where_an_alpha_is_zero():
    # alpha1 = alpha2 = 0 is the linear spring: not "hard", so a T there cannot refute the claim.
    claims = _claims(_changed(("fig3", "maps", "exact_period", 0, 0), math.tau * (1 + 1e-3)))
    assert claims["hard-springs-period"].verdict is Verdict.CONFIRMED


def test_fig4_both_extrema_are_confirmed_only_at_its_one_alpha_pair():
    claim = _claims()["fig4-extrema"]
    assert claim.verdict is Verdict.CONFIRMED_WITHIN
    assert claim.value == 2
    assert "only partly testable" in claim.range_note
    assert "peaks at lam = 0.68 (interior" in claim.range_note


def test_fig4_without_an_amplitude_extremum_refutes():
    numbers = _numbers()
    numbers["fig4"]["extrema"] = numbers["fig4"]["extrema"][:1]
    claim = _claims(numbers)["fig4-extrema"]
    assert claim.verdict is Verdict.REFUTED
    assert claim.value == 1


# --- Figs. 7 and 8 --------------------------------------------------------------------


def test_fig7_8_periods_confirmed_everywhere_within_and_refuted_nowhere_within():
    assert _claims()["fig7-8-periods"].verdict is Verdict.CONFIRMED
    edge = _changed(("fig7_8", "w_curve", "printed", 0), _point(0.513, "w", 1.24, resolved=False))
    claim = _claims(edge)["fig7-8-periods"]
    assert claim.verdict is Verdict.CONFIRMED_WITHIN
    assert claim.value == pytest.approx(1.24)
    assert "w = 0.513 (124 %)" in claim.range_note
    assert "unresolved at w = 0.513" in claim.range_note
    numbers = _numbers()
    for curve in ("lam_curve", "w_curve"):
        for points in numbers["fig7_8"][curve].values():
            for point in points:
                point["period_error"]["z"] = 1.01 * AGREEMENT
    assert _claims(numbers)["fig7-8-periods"].verdict is Verdict.REFUTED


def test_fig7_8_takes_the_worse_of_the_two_variants_at_a_point():
    claims = _claims(_changed(("fig7_8", "lam_curve", "corrected", 1), _point(2.5, "lam", 1.01 * AGREEMENT)))
    assert claims["fig7-8-periods"].verdict is Verdict.CONFIRMED_WITHIN


# --- Sec. 4 ---------------------------------------------------------------------------


def test_numerics_confirm_the_msm_as_far_as_the_cases_agree():
    assert _claims()["numerical-confirmation"].verdict is Verdict.CONFIRMED
    one_off = _claims(_changed(("time_histories", "fig2a", "period", "msm_eq33"), 2 * math.pi * 0.9))
    assert one_off["numerical-confirmation"].verdict is Verdict.CONFIRMED_WITHIN
    numbers = _numbers()
    for preset in ("fig2a", "fig2b"):
        numbers["time_histories"][preset]["waveform_errors_relative"]["msm"]["x"] = 0.1
    numbers["time_histories"]["fig6"]["waveform_errors_relative"]["msm"]["z1"] = 0.1
    assert _claims(numbers)["numerical-confirmation"].verdict is Verdict.REFUTED


def test_numerics_coarser_than_the_goal_judge_nothing():
    coarse = _claims(_changed(("tiny_mass", "corrections", "fig6", "errors", "richardson3"), 1.01e-5))
    claim = coarse["numerical-confirmation"]
    assert claim.verdict is Verdict.NOT_TESTED
    assert claim.value == pytest.approx(1.01e-5)
    drift = _claims(_changed(("time_histories", "fig2b", "energy_drift", "reference"), 2e-5))
    assert drift["numerical-confirmation"].verdict is Verdict.NOT_TESTED


def test_two_time_scales_confirmed_under_ordering_10_and_refuted_with_the_cubic_at_first_order():
    claim = _claims()["two-time-scales"]
    assert claim.verdict is Verdict.CONFIRMED
    assert claim.value is True
    assert "same form = False" in claim.range_note  # the negative control, stated beside it
    control = _claims(time_scales=compare_time_scales(FIRST_ORDER_CUBIC))["two-time-scales"]
    assert control.verdict is Verdict.REFUTED
    assert control.value is False


# --- The Markdown table ---------------------------------------------------------------


def test_markdown_has_one_row_per_claim_with_its_verdict():
    claims = build_claims(_sections(_changed(("time_histories", "fig2a", "period", "msm_eq33"), 2 * math.pi * 0.9)))
    text = claims_markdown(claims)
    lines = text.splitlines()
    header = lines.index("| claim (where) | quantity | value | threshold (source) | verdict |")
    rows = lines[header + 2 : header + 2 + len(claims)]
    assert len(rows) == len(claims)
    for claim, row in zip(claims, rows):
        assert row.startswith(f"| {claim.id}: ")
        assert row.endswith(("**refuted** |" if claim.verdict is Verdict.REFUTED else f"{claim.verdict.value} |"))
    for claim in claims:
        assert f"- **{claim.id}**: {claim.range_note}" in text
    for claim, row in zip(claims, rows):
        shown = row.split(" | ")[0]
        assert claim.quote[:40] in shown
        assert (claim.quote in shown) is (len(claim.quote) <= cl.QUOTE_CHARS)


# --- The real quick report ------------------------------------------------------------


def test_quick_report_claims(quick_report):
    sections = {section.key: section for section in quick_report.report.sections}
    claims = {claim.id: claim for claim in build_claims(sections)}
    assert not [c.id for c in claims.values() if c.verdict is Verdict.NOT_TESTED]
    # fig2a lies outside the MSM's small parameter (ERRATA item 3): -8.45 % at the quick run.
    assert claims["fig2a-agreement"].verdict is Verdict.REFUTED
    assert claims["fig2b-agreement"].verdict is Verdict.CONFIRMED_WITHIN
    assert claims["hard-springs-period"].verdict is Verdict.CONFIRMED
    assert claims["two-time-scales"].verdict is Verdict.CONFIRMED
    # Two sections compute the period error of (33) at fig2a independently (the time history's
    # run and the validity study's preset point); both are quadratures at round-off, 1e-9 apart
    # at most.
    preset = sections["msm_validity_oscillator"].numbers["presets"]["fig2a"]
    assert claims["fig2a-agreement"].value == pytest.approx(abs(preset["period_error"]), rel=1e-9)


def test_the_written_quick_report_carries_the_claims_in_both_formats(quick_report):
    # report.json `claims`: one object per claim with the seven keys the issue names; report.md:
    # the table right after the goals, before the contents.
    report = json.loads((quick_report.out / "report.json").read_text())
    markdown = (quick_report.out / "report.md").read_text()
    assert len(report["claims"]) >= 7
    for claim in report["claims"]:
        assert {"id", "quote", "where", "quantity", "value", "threshold", "verdict"} <= set(claim)
    assert markdown.index("## Goals") < markdown.index("## Claims of the paper") < markdown.index("## Contents")
    for claim in report["claims"]:
        assert f"{claim['id']}: " in markdown
