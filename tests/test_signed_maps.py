"""Fig. 3 and the oscillator's validity maps: the signed period error on a diverging scale,
quick maps marked indicative (no contours, no areas), every map's grid stated (issue 17,
parts 2 and 4).

The period errors are signed, e = (T - T_exact) / T_exact with T from (33) or the corrected
T33 / (1 + C b0^4) (`harness.studies.oscillator_msm.PointResult`); the "< 1 %" band of |e| is
where e changes sign, which only a scale centred at 0 shows. The waveform-only error is a
max |difference| and stays on a sequential scale.
"""

from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.colors import LogNorm, Normalize, SymLogNorm
from matplotlib.contour import ContourSet

from harness.report import oscillator_msm as report
from harness.report import figures as report_figures
from harness.report.figures import new_figure
from harness.report.section import Context
from harness.studies import oscillator_msm as study
from harness.systems.oscillator.params import OscillatorParams

SIGNED_LEVELS = [-0.1, -0.01, 0.01, 0.1]  # -+ study.LEVELS = (0.01, 0.1)


def _build(builder, out: Path):
    """The quick section and its matplotlib figures, caught on their way to `save_figure`
    (which closes them; a closed figure keeps its artists)."""
    caught = {}

    def save(figure, context, file, caption):
        caught[file] = figure
        return real(figure, context, file, caption)

    real = report.save_figure
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(report, "save_figure", save)
        section = builder(Context(out=out, quick=True, executor=None))
    return section, caught


@pytest.fixture(scope="module")
def fig3(tmp_path_factory):
    return _build(report.build_fig3, tmp_path_factory.mktemp("fig3"))


@pytest.fixture(scope="module")
def validity(tmp_path_factory):
    return _build(report.build_msm_validity, tmp_path_factory.mktemp("validity"))


def _error_meshes(figure) -> list[QuadMesh]:
    """The error maps of a figure: the meshes drawn with a log norm, one per panel, left to right
    (colour bars left out: each draws its own mesh with the map's norm)."""
    return [
        collection
        for ax in figure.axes
        if ax.get_label() != "<colorbar>"
        for collection in ax.collections
        if isinstance(collection, QuadMesh) and isinstance(collection.norm, (SymLogNorm, LogNorm))
    ]


def _assert_signed_scale(mesh: QuadMesh, floor: float) -> None:
    norm = mesh.norm
    assert isinstance(norm, SymLogNorm)
    assert norm.vmin == -norm.vmax == -1.0 and norm.linthresh == floor
    assert norm(0.0) == 0.5  # centred: 0 is the middle (white) of the diverging map
    assert mesh.get_cmap().name == report_figures.SIGNED_CMAP == "RdBu_r"


def _assert_signed_colorbar(mesh: QuadMesh, label: str) -> None:
    ticks = mesh.colorbar.get_ticks()
    assert 0.0 in ticks and np.array_equal(ticks, -ticks[::-1]) and ticks.max() == 1.0  # symmetric about 0
    assert mesh.colorbar.ax.get_ylabel() == label  # the sign convention, stated


def _assert_no_contours(figure, meshes: list[QuadMesh]) -> None:
    for mesh in meshes:
        ax = mesh.axes
        assert not [c for c in ax.collections if isinstance(c, ContourSet)]
        assert not [t for t in ax.texts if "%" in t.get_text()]  # no contour labels either


def _synthetic_map(values: np.ndarray, folded: np.ndarray) -> study.PeriodMap:
    """A PeriodMap whose period_error is ``values`` (T33 = 1 + e, T = 1) and NaN where folded."""
    spec = study.PointSpec(OscillatorParams(lam=1.0, alpha1=1.0, alpha2=1.0), 0.1)
    nan = float("nan")

    def point(e: float, fold: bool) -> study.PointResult:
        return study.PointResult(spec, 0.05 if fold else None, 1.0 + e, nan if fold else 1.0, nan, 1.0, 1.0, nan)

    ny, nx = values.shape
    return study.PeriodMap(
        "x",
        "y",
        tuple(np.linspace(0.0, 1.0, nx)),
        tuple(np.linspace(0.0, 1.0, ny)),
        tuple(tuple(point(values[i, j], folded[i, j]) for j in range(nx)) for i in range(ny)),
    )


def test_fig3_draws_the_signed_error_of_eq33_on_a_symlog_scale_centred_at_zero(fig3):
    section, figures = fig3
    (mesh,) = _error_meshes(figures["fig3.png"])
    _assert_signed_scale(mesh, report.FIG3_COLOUR_FLOOR)
    drawn = mesh.get_array()
    n = report.FIG3_POINTS[True]
    assert drawn.shape == (n, n)
    # Every drawn cell is the stored signed error (report.json keeps GRID_DIGITS digits).
    stored = np.array(section.numbers["maps"]["relative_error"])
    assert np.array_equal(np.ma.getmaskarray(drawn), np.isnan(stored))
    assert np.array_equal(np.array(report._rounded(drawn.filled(np.nan))), stored, equal_nan=True)
    # The signs survive: (33) runs short somewhere and long elsewhere on this plane (C = 0 crosses it).
    assert drawn.min() < 0.0 < drawn.max()
    # Both extreme cells are the study's signed error, measured again here, bit for bit (same code path).
    alphas = section.numbers["alpha"]
    for iy, ix in (np.unravel_index(drawn.argmin(), drawn.shape), np.unravel_index(drawn.argmax(), drawn.shape)):
        params = OscillatorParams(lam=study.FIG3_LAM, alpha1=alphas[ix], alpha2=alphas[iy])
        assert drawn[iy, ix] == study.solve_point(study.PointSpec(params, study.FIG3_B0)).period_error
    assert "(T33 - T) / T" in mesh.axes.get_title()
    _assert_signed_colorbar(mesh, "(T33 - T) / T  (> 0: (33) long)")


def test_the_validity_maps_draw_both_period_errors_signed_and_the_waveform_error_unsigned(validity):
    section, figures = validity
    for plane in study.Slice:
        period, improved, waveform = _error_meshes(figures[f"msm_validity_{plane.axis}.png"])
        stored = section.numbers["slices"][plane.axis]["maps"]
        for mesh, name in ((period, "period_error"), (improved, "improved_error")):
            _assert_signed_scale(mesh, report.COLOUR_FLOOR)
            drawn = mesh.get_array()
            assert np.array_equal(np.array(report._rounded(drawn.filled(np.nan))), np.array(stored[name]), equal_nan=True)
        _assert_signed_colorbar(improved, "(T - T_exact) / T_exact  (> 0: long)")  # one bar for both signed maps
        # (33) is short where C < 0 and long where C > 0: along lam C changes sign twice, along
        # alpha it is negative throughout (test_oscillator_msm_study::test_the_zeros_of_c_along_the_slices).
        e33 = period.get_array()
        if plane is study.Slice.LAMBDA:
            assert e33.min() < 0.0 < e33.max()
        else:
            assert e33.max() < 0.0
        assert isinstance(waveform.norm, LogNorm) and not isinstance(waveform.norm, SymLogNorm)
        assert waveform.get_cmap().name == report_figures.UNSIGNED_CMAP == "viridis"
        assert waveform.get_array().min() >= report.COLOUR_FLOOR  # |error|, floored: no sign to show
    caption = section.figures[0].caption
    assert "signed period error (T - T_exact) / T_exact" in caption and "unsigned, so on a sequential log scale" in caption


def test_quick_maps_are_indicative_with_no_contours_and_no_areas(fig3, validity):
    for (section, figures), shape in ((fig3, "9 x 9"), (validity, "6 x 6")):
        for file, figure in figures.items():
            meshes = _error_meshes(figure)
            if not meshes:  # the coefficient figure of the validity section: no map
                continue
            _assert_no_contours(figure, meshes)
            assert figure.get_suptitle() == f"indicative (quick grid {shape})"
        for shown in section.figures:
            if shown.file != "msm_validity_coefficient.png":
                assert f"no contours: indicative (quick grid {shape})" in shown.caption
        assert f"indicative (quick grid {shape})" in section.body
        assert section.numbers["indicative"].startswith(f"indicative (quick grid {shape}): no contours")
        assert "Area inside" not in section.body and "below 1 % on" not in section.body
    assert fig3[0].numbers["error"]["within"] is None
    for axis, numbers in validity[0].numbers["slices"].items():
        assert all(errors["within"] is None for errors in numbers["errors"].values()), axis


def test_each_section_states_its_grid(fig3, validity):
    section = fig3[0]
    assert section.numbers["grid"] == {"alpha1": 9, "alpha2": 9}
    assert section.body.startswith("Grid: 9 x 9 (alpha1, alpha2) over [0, 2] x [0, 2], evenly spaced")
    assert len(section.numbers["alpha"]) == report.FIG3_POINTS[True]
    section = validity[0]
    assert section.numbers["grid"] == {"lam": {"b0": 6, "lam": 6}, "alpha": {"b0": 6, "alpha": 6}}
    for axis in ("lam", "alpha"):
        assert f"Grid: 6 x 6 (b0, {axis}) over [0.01, 1] x [0.1, 10], both log-spaced." in section.body
        stored = section.numbers["slices"][axis]
        assert len(stored["b0"]) == 6 and len(stored[axis]) == 6
        assert np.array(stored["maps"]["period_error"]).shape == (6, 6)


def test_the_full_run_grids_are_no_coarser_than_before():
    assert report.FIG3_POINTS[False] >= 31
    assert min(report.VALIDITY_GRID[False][:2]) >= 28


def test_a_full_grid_map_draws_contours_at_both_signs_of_one_and_ten_percent():
    # A ramp e = 0.3 (2 x - 1) over x in [0, 1] crosses -10 %, -1 %, +1 %, +10 %; one folded cell.
    ny, nx = 12, 41
    values = np.tile(0.3 * (2.0 * np.linspace(0.0, 1.0, nx) - 1.0), (ny, 1))
    folded = np.zeros(values.shape, dtype=bool)
    folded[0, 0] = True
    period_map = _synthetic_map(values, folded)
    figure, axes = new_figure(2, 1)
    try:
        signed = report._error_map(axes[0, 0], period_map, period_map.field("period_error"), signed=True, floor=1e-4, contours=True)
        _assert_signed_scale(signed, 1e-4)
        drawn = signed.get_array()
        assert drawn.mask[0, 0] and axes[0, 0].get_facecolor()[:3] == (0.8, 0.8, 0.8)  # the fold: grey
        assert np.array_equal(drawn[~folded], values[~folded] + 1.0 - 1.0)  # (1 + e) / 1 - 1, as drawn
        (contours,) = [c for c in axes[0, 0].collections if isinstance(c, ContourSet)]
        assert list(contours.levels) == SIGNED_LEVELS
        assert list(contours.linestyles) == ["-", "--", "--", "-"]  # 10 % solid, 1 % dashed
        assert sorted(t.get_text() for t in contours.labelTexts) == sorted(["-10 %", "-1 %", "+1 %", "+10 %"])
        # The unsigned scale, as the waveform-only error uses: |e| on a log norm, contours at +1 %, +10 %.
        unsigned = report._error_map(axes[0, 1], period_map, period_map.field("period_error"), signed=False, floor=1e-4, contours=True)
        assert isinstance(unsigned.norm, LogNorm) and unsigned.get_cmap().name == "viridis"
        (contours,) = [c for c in axes[0, 1].collections if isinstance(c, ContourSet)]
        assert list(contours.levels) == list(study.LEVELS) and list(contours.linestyles) == ["--", "-"]
    finally:
        figure.clf()
    figure, axes = new_figure(1, 1)
    mesh = report._error_map(axes[0, 0], period_map, period_map.field("period_error"), signed=True, floor=1e-4, contours=False)
    _assert_no_contours(figure, [mesh])



# --- The pendulum's validity map (harness.report.pendulum_msm) ------------------------------


def _synthetic_pendulum_map(signed_z: np.ndarray):
    """A `ValidityMap` over 3 scales x 5 w whose T_z error sweeps -30 % ... +30 % (crossing
    -+1 % and -+10 %), with one point without a state (NaN)."""
    from harness.solvers.msm.pendulum import Variant
    from harness.studies import pendulum_msm as pendulum_study

    shape = signed_z.shape
    return pendulum_study.ValidityMap(
        variant=Variant.PRINTED,
        ws=np.linspace(0.3, 0.98, shape[1]),
        scales=np.geomspace(0.125, 1.0, shape[0]),
        signed_period_error_z=signed_z,
        signed_period_error_phi=0.5 * signed_z,
        uncertainty_z=np.full(shape, 1e-6),
        uncertainty_phi=np.full(shape, 1e-6),
        waveform_error=np.abs(signed_z) + 1e-3,
        resolved=np.ones(shape, dtype=bool),
    )


@pytest.mark.parametrize("quick", [True, False], ids=["quick", "full"])
def test_the_pendulum_map_draws_the_signed_period_errors_and_contours_only_on_a_full_grid(quick, tmp_path):
    from harness.report import pendulum_msm as pendulum_report

    signed = np.linspace(-0.3, 0.3, 15).reshape(3, 5)
    signed[0, 0] = np.nan
    result = _synthetic_pendulum_map(signed)
    caught = {}
    real = pendulum_report.save_figure

    def save(figure, context, file, caption):
        caught[file] = (figure, caption)
        return real(figure, context, file, caption)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(pendulum_report, "save_figure", save)
        pendulum_report._draw_maps(result, Context(out=tmp_path, quick=quick, executor=None))
    figure, caption = caught["msm_validity_pendulum.png"]
    map_axes = [ax for ax in figure.axes if ax.get_label() != "<colorbar>"]
    z_map, phi_map, waveform_map = [next(c for c in ax.collections if isinstance(c, QuadMesh)) for ax in map_axes]
    for mesh, values in ((z_map, result.signed_period_error_z), (phi_map, result.signed_period_error_phi)):
        _assert_signed_scale(mesh, pendulum_report.VALIDITY_COLOUR_FLOOR)
        assert mesh.get_cmap().name == "RdBu_r"
        drawn = np.ma.getdata(mesh.get_array()).reshape(values.shape)
        finite = np.isfinite(values)
        assert np.array_equal(drawn[finite], values[finite]) and np.ma.getmaskarray(mesh.get_array()).reshape(values.shape)[0, 0]
    assert isinstance(waveform_map.norm, Normalize) and not isinstance(waveform_map.norm, SymLogNorm)
    assert waveform_map.get_cmap().name == "viridis"
    contour_sets = [[c for c in ax.collections if isinstance(c, ContourSet)] for ax in map_axes]
    if quick:
        assert contour_sets == [[], [], []]
        assert all("indicative (quick grid 3 x 5)" in ax.get_title() for ax in map_axes)
        assert "indicative (quick grid 3 x 5)" in caption and "no contours" in caption
    else:
        (z_levels,), (phi_levels,), (waveform_levels,) = contour_sets
        assert list(z_levels.levels) == SIGNED_LEVELS == list(phi_levels.levels)
        assert list(waveform_levels.levels) == [0.01, 0.1]
        assert not any("indicative" in ax.get_title() for ax in map_axes)


def test_the_pendulum_period_error_keeps_its_sign_and_its_magnitude():
    from harness.studies import pendulum_msm as pendulum_study

    result = pendulum_study.solve_point(pendulum_study.PendulumPoint(2.5, 0.7, 0.07, 0.27, pendulum_study.Variant.PRINTED))
    for motion in ("z", "phi"):
        signed = result.signed_period_errors[motion]
        expected = (result.formula[motion] - result.reference[motion].value) / result.reference[motion].value
        # |a| / b and |a / b| are the same float for b > 0: the unsigned error did not move.
        assert signed == expected and result.period_errors[motion] == abs(signed)


def test_the_quick_pendulum_map_is_indicative_states_its_grid_and_quotes_no_shares(quick_report):
    section = quick_report.section("msm_validity_pendulum")
    numbers = section.numbers
    assert numbers["grid"] == {"scale": len(numbers["scales"]), "w": len(numbers["ws"])}
    assert numbers["indicative"] == f"indicative (quick grid {len(numbers['scales'])} x {len(numbers['ws'])})"
    assert "Over the map the period error exceeds" not in section.body
    assert "it quotes no shares of the plane" in section.body
    assert f"Grid: {len(numbers['scales'])} x {len(numbers['ws'])}" in section.body
    signed, unsigned = np.array(numbers["signed_period_error_z"]), np.array(numbers["period_error_z"])
    finite = np.isfinite(unsigned)
    assert np.array_equal(np.abs(signed[finite]), unsigned[finite])
