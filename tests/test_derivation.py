"""Asymptotics derived automatically (`harness.systems.derivation`, `harness.solvers.lindstedt`).

The general derivation for any springs in series reproduces the paper's (29)-(33) exactly, and
the closed-form period coefficient C of `harness.systems.oscillator.asymptotics`; its period
error shrinks at the predicted order against the exact period; the derived source equals the MSM
source at Fig. 2(b) to round-off; derivations are cached in memory and on disk.
"""

import dataclasses
import functools
import json
import math
import pickle
import re
import time

import numpy as np
import pytest
import sympy as sp
from scipy import integrate, optimize

from harness.compare.comparison import compare
from harness.core.errors import OptionError, ParameterError
from harness.core.springs import SeriesChain, series_stiffnesses
from harness.solvers.lindstedt import LindstedtSolution, initial_state
from harness.solvers.msm import oscillator as msm
from harness.solvers.reference.oscillator import solve_reference
from harness.systems import derivation as dv
from harness.systems.derivation import PAPER_AMPLITUDE, Amplitude, Measure, derive
from harness.systems.oscillator import exact
from harness.systems.oscillator.asymptotics import coefficient_formula, restoring_law_coefficients
from harness.systems.oscillator.params import PRESETS, AmplitudePhase, PositionVelocity
from harness.systems.oscillator.system import OSCILLATOR
from test_msm import EQ31, EQ32, EQ33, GAMMA, Z1, Z2, _vanishes, a1, a2, b0, lam, psi0, tau

Z, A = dv.Z, dv.A
PAPER_LAWS = (Z * (1 + a1 * Z**2), Z * (1 + a2 * Z**2))
PAPER_STIFFNESSES = ((1 + lam) / lam, 1 + lam)


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("HARNESS_CACHE", str(tmp_path_factory.getbasetemp() / "harness-cache"))


@functools.cache
def _paper(order: int, amplitude: Amplitude = PAPER_AMPLITUDE) -> dv.Derivation:
    return derive(PAPER_LAWS, PAPER_STIFFNESSES, order=order, amplitude=amplitude)


def _fig2b(order: int, amplitude: Amplitude = dv.BODY_TURNING_POINT) -> tuple[dv.Derivation, SeriesChain]:
    params = PRESETS["fig2b"].params
    laws = (Z * (1 + params.alpha1 * Z**2), Z * (1 + params.alpha2 * Z**2))
    return derive(laws, series_stiffnesses(params.lam), order=order, amplitude=amplitude), params.chain


def _in_theta(printed):
    """A printed waveform of tau with its argument Gamma tau + psi0 renamed theta."""
    return printed.subs(tau, (dv.THETA - psi0) / GAMMA)


def test_second_order_reproduces_eqs_29_to_33_with_b0_the_first_harmonic_of_z2():
    derived = _paper(2).substitute({A: b0})
    assert sp.simplify(derived.frequency - GAMMA) == 0
    assert sp.simplify(derived.period - EQ33) == 0  # (33) = 2 pi / Gamma
    # With omega = Gamma established, z(tau) = z(theta) at theta = Gamma tau + psi0; compared in theta,
    # since expanding cos(3 (Gamma tau + psi0)) in tau took sympy more than 4 minutes.
    for signal, printed in (("z1", Z1), ("z2", Z2), ("x", Z1 + Z2)):
        assert _vanishes(derived.waveform(signal) - _in_theta(printed)), signal
    x0, v0 = derived.initial_state
    # (31) with b10, psi10 read as b0, psi0 (ERRATA item 2); (32) keeps omega = Gamma unexpanded.
    assert _vanishes(x0.subs(dv.PSI0, psi0) - EQ31)
    assert _vanishes(v0.subs(dv.PSI0, psi0) - EQ32)


def test_effective_law_and_period_coefficient_c_reproduce_the_closed_forms():
    # asymptotics.py: F(x) = x + e1 x^3 + e2 x^5, and (T_33 - T_exact) / T_exact = C b0^4 + O(b0^6)
    # with T_exact at the turning point A = z0(b0) of (31) at psi0 = 0.
    exact_frequency = _paper(4, dv.BODY_TURNING_POINT)
    law = sp.Poly(exact_frequency.effective_law, dv.X)
    e1, e2 = restoring_law_coefficients(lam, a1, a2)
    assert sp.simplify(law.coeff_monomial(dv.X**3) - e1) == 0
    assert sp.simplify(law.coeff_monomial(dv.X**5) - e2) == 0
    paper = _paper(2)
    turning = sp.expand(paper.initial_state[0].subs({dv.PSI0: 0, A: b0}))
    omega = sp.expand(exact_frequency.frequency.subs(A, turning))
    g = sp.cancel(sp.expand(paper.frequency).coeff(A, 2))
    # T_33 / T_exact - 1 = omega / Gamma - 1, 1 / Gamma = 1 - g b0^2 + g^2 b0^4 + O(b0^6).
    error = sp.expand(omega * (1 - g * b0**2 + g**2 * b0**4) - 1)
    assert sp.cancel(error.coeff(b0, 0)) == 0 and sp.cancel(error.coeff(b0, 2)) == 0
    assert sp.simplify(error.coeff(b0, 4) - coefficient_formula(lam, a1, a2)) == 0


def _slope(amplitudes, errors) -> float:
    return float(np.polyfit(np.log(amplitudes), np.log(np.abs(errors)), 1)[0])


#: Fig. 2(b) springs, A = x_max. Measured relative period errors at A = 0.05, 0.1, 0.2:
#: order 2: -1.196e-6, -1.898e-5, -2.938e-4 (local slopes 3.988, 3.952), fitted slope 3.970;
#: order 4: +2.164e-9, +1.372e-7, +8.471e-6 (local slopes 5.987, 5.948), fitted slope 5.967.
#: The tolerance 0.1 is about three times the bend of the log-log line from the next term.
@pytest.mark.parametrize("order", [2, 4])
def test_period_error_shrinks_as_a_to_the_order_plus_two(order):
    derived, chain = _fig2b(order)
    amplitudes = np.array([0.05, 0.1, 0.2])
    errors = []
    for amplitude in amplitudes:
        exact_period = exact.period(chain, exact.turning_point(chain, x0=float(amplitude), v0=0.0))
        errors.append(2 * math.pi / derived.angular_frequency(amplitude) / exact_period - 1)
    print("order", order, "relative period errors", errors, "slope", _slope(amplitudes, errors))
    assert _slope(amplitudes, errors) == pytest.approx(order + 2, abs=0.1)


def test_n_equal_springs_give_the_closed_form_law_and_the_predicted_period_error():
    # N equal springs c_i = N, f = z (1 + alpha z^2): z_i = x / N, so F(x) = x + alpha x^3 / N^2 exactly.
    n, alpha = 5, 2.0
    laws, stiffnesses = [Z * (1 + alpha * Z**2)] * n, [n] * n
    second, fourth = derive(laws, stiffnesses, order=2), derive(laws, stiffnesses, order=4)
    law = sp.Poly(fourth.effective_law, dv.X)
    assert [float(law.coeff_monomial(dv.X**m)) for m in range(1, 6)] == pytest.approx([1, 0, alpha / n**2, 0, 0])
    # T_2 / T_exact - 1 = omega_exact / omega_2 - 1 = w4 A^4 + O(A^6), w4 the A^4 coefficient of omega_4.
    w4 = float(sp.Poly(fourth.frequency, A).coeff_monomial(A**4))
    chain = SeriesChain.cubic([n] * n, [alpha] * n)
    amplitudes = (0.1, 0.2, 0.4)
    ratios = []
    for amplitude in amplitudes:
        exact_period = exact.period(chain, exact.turning_point(chain, x0=amplitude, v0=0.0))
        error = 2 * math.pi / second.angular_frequency(amplitude) / exact_period - 1
        ratios.append(error / (w4 * amplitude**4))
    # Measured ratios 0.99931, 0.99726, 0.98913: (1 - ratio) / A^2 = 0.0685, 0.0684, 0.0679, the
    # O(A^6) term; bound 0.08 A^2.
    print("N = 5: error over the predicted A^4 term", ratios)
    for amplitude, ratio in zip(amplitudes, ratios):
        assert abs(ratio - 1) <= 0.08 * amplitude**2


@pytest.mark.parametrize("springs", [1, 3])
def test_linear_springs_recover_the_linear_frequency(springs):
    stiffnesses = [2, 3, 7][:springs]
    # Given as text and in a z with assumptions: the same variable as `Z`.
    laws = (["z"] + [sp.Symbol("z", real=True)] * 2)[:springs]
    derived = derive(laws, stiffnesses, order=2)
    expected = 1 / sp.sqrt(sum(sp.Rational(1, c) for c in stiffnesses))
    assert sp.simplify(derived.frequency - expected) == 0
    for signal, c in zip(derived.signals[1:], stiffnesses):  # z_i = (1 / c_i) / sum_j (1 / c_j) x
        assert sp.simplify(derived.waveform(signal) - A * sp.cos(dv.THETA) * expected**2 / c) == 0


def test_non_odd_law_gives_the_mean_shift_and_the_known_frequency():
    # x'' + x + eps x^2 = 0 with a the first harmonic of x (Nayfeh, Perturbation Methods 4.1):
    # x = a cos(theta) + eps a^2 (cos(2 theta) - 3) / 6 + eps^2 a^3 cos(3 theta) / 48 + ...,
    # omega = 1 - 5 eps^2 a^2 / 12.
    eps = sp.Symbol("epsilon")
    derived = derive([Z + eps * Z**2], [1], order=2, amplitude=Amplitude("x", Measure.FIRST_HARMONIC))
    assert sp.simplify(derived.frequency - (1 - sp.Rational(5, 12) * eps**2 * A**2)) == 0
    mean, first, second, third = derived.harmonics[0]
    assert [sp.simplify(e) for e in (mean + eps * A**2 / 2, first - A, second - eps * A**2 / 6)] == [0, 0, 0]
    assert sp.simplify(third - eps**2 * A**3 / 48) == 0


def _period_linear_plus_quadratic(x0: float, law, slope, c1: float, c2: float) -> float:
    """Exact period of spring 1 (law f1) in series with a linear spring 2: z2 = c1 f1(z1) / c2, so
    z1 is the one state: dz1/dtau = v / (1 + c1 f1'(z1) / c2), dv/dtau = -c1 f1(z1); the period is
    the time between two upward zero crossings (DOP853 at rtol 1e-13: ~1e-12 in the period)."""
    z_start = optimize.brentq(lambda z: z + c1 * law(z) / c2 - x0, -abs(x0), abs(x0), xtol=1e-16)

    def rhs(_t, y):
        return [y[1] / (1 + c1 * slope(y[0]) / c2), -c1 * law(y[0])]

    def crossing(_t, y):
        return y[0]

    crossing.direction = 1.0
    result = integrate.solve_ivp(rhs, (0, 20.0), [z_start, 0.0], method="DOP853", rtol=1e-13, atol=1e-15, events=crossing)
    first, second = result.t_events[0][:2]
    return float(second - first)


#: f1 = z + 0.4 z^2 + 0.3 z^3 (non-odd, f1' > 0 everywhere), f2 = z, c = (2, 2). With A the first
#: harmonic of x, omega is even in A and order n errs by O(A^(n + 2)); with A = x_max it has odd
#: powers (omega_3 = 1.597e-4 here), so order 3 is needed for O(A^4). Measured relative period
#: errors at A = 0.05, 0.1, 0.2: first harmonic, order 2: 1.26e-8, 2.01e-7, 3.20e-6 (slope 3.994);
#: order 4: -6.27e-12, -4.00e-10, -2.56e-8 (slope 5.998); x_max, order 3: 1.28e-8, 2.05e-7,
#: 3.30e-6 (slope 4.008); x_max, order 2 mixes A^3 and A^4 (slope 3.56, not asserted).
@pytest.mark.parametrize(
    ("measure", "order", "slope"),
    [(Measure.FIRST_HARMONIC, 2, 4), (Measure.FIRST_HARMONIC, 4, 6), (Measure.TURNING_POINT, 3, 4)],
)
def test_non_odd_chain_period_error_shrinks_as_predicted(measure, order, slope):
    c1 = c2 = 2.0
    law = Z + 0.4 * Z**2 + 0.3 * Z**3
    derived = derive([law, Z], [c1, c2], order=order, amplitude=Amplitude("x", measure))
    f, df = sp.lambdify(Z, law), sp.lambdify(Z, sp.diff(law, Z))
    amplitudes = np.array([0.05, 0.1, 0.2])
    errors = []
    for amplitude in amplitudes:
        x0 = float(derived.state(0.0, amplitude)["x"])
        exact_period = _period_linear_plus_quadratic(x0, f, df, c1, c2)
        errors.append(2 * math.pi / derived.angular_frequency(amplitude) / exact_period - 1)
    print("non-odd,", measure, "order", order, "errors", errors, "slope", _slope(amplitudes, errors))
    assert _slope(amplitudes, errors) == pytest.approx(slope, abs=0.1)


def test_derived_source_equals_the_msm_source_at_fig2b_to_round_off():
    case = PRESETS["fig2b"]
    derived, _ = _fig2b(2, PAPER_AMPLITUDE)
    grid = np.linspace(0.0, 100.0, 5001)
    for phase in (case.initial.psi0, 1.1):
        amplitude = AmplitudePhase(case.initial.b0, phase)
        expected = msm.MsmSolution.of(case.params, amplitude, t_end=100.0).evaluate(grid)
        solution = LindstedtSolution.of(derived, amplitude, t_end=100.0)
        got = solution.evaluate(grid)
        assert solution.source == "derived" and solution.frequency == pytest.approx(msm.MsmCoefficients.of(case.params, case.initial.b0).gamma, rel=1e-15)
        # Measured over 16 periods: 2.2e-16 in x, 5.6e-16 in v (amplitudes ~0.55, ulp 1.1e-16).
        differences = {name: float(np.max(np.abs(got[name] - expected[name]))) for name in ("z1", "z2", "x", "v")}
        print("psi0", phase, "derived - msm", differences)
        assert max(differences.values()) <= 4e-15
        state = msm.initial_state(case.params, amplitude)
        derived_state = initial_state(derived, amplitude)
        assert (derived_state.z0, derived_state.v0) == pytest.approx((state.z0, state.v0), rel=0, abs=1e-15)
        started = LindstedtSolution.of(derived, state, t_end=100.0)  # from the body state instead
        # Measured: b0 recovered to 1.1e-16, psi0 to 2.2e-16.
        assert (started.amplitude, started.psi0) == pytest.approx((amplitude.b0, amplitude.psi0), abs=1e-13)


def test_derived_source_is_compared_against_the_reference_like_the_msm():
    case = PRESETS["fig2b"]
    derived, chain = _fig2b(2, PAPER_AMPLITUDE)
    state = msm.initial_state(case.params, case.initial)
    reference = solve_reference(chain, x0=state.z0, v0=state.v0, t_end=40.0)
    sources = [msm.MsmSolution.of(case.params, case.initial, t_end=40.0), LindstedtSolution.of(derived, state, t_end=40.0)]
    comparison = compare(
        reference,
        sources,
        grid=np.linspace(0.0, 40.0, 2001),
        first_period=reference.exact_period,
        signals=OSCILLATOR.signals,
        energy=functools.partial(OSCILLATOR.massless_energy, case.params),
    )
    derived_metrics, msm_metrics = comparison.metrics["derived"], comparison.metrics["msm"]
    print("errors against the reference: derived", derived_metrics.errors, "msm", msm_metrics.errors)
    assert derived_metrics.errors == pytest.approx(msm_metrics.errors, abs=1e-13)
    assert derived_metrics.errors["x"] > 1e-3  # the MSM's own error at fig2b, not round-off


def test_a_derivation_is_cached_in_memory_and_on_disk(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_CACHE", str(tmp_path))
    dv.clear_memory_cache()
    params = PRESETS["fig2b"].params
    laws = (Z * (1 + params.alpha1 * Z**2), Z * (1 + params.alpha2 * Z**2))
    started = time.perf_counter()
    first = derive(laws, series_stiffnesses(params.lam), order=2)
    uncached = time.perf_counter() - started
    started = time.perf_counter()
    again = derive(laws, series_stiffnesses(params.lam), order=2)
    memory = time.perf_counter() - started
    assert again is first and dv.cache_statistics() == dv.CacheStatistics(derived=1, disk_hits=0, memory_hits=1)
    files = list((tmp_path / "derivations").glob("*.json"))
    assert len(files) == 1
    dv.clear_memory_cache()
    started = time.perf_counter()
    from_disk = derive(laws, series_stiffnesses(params.lam), order=2)
    disk = time.perf_counter() - started
    assert from_disk == first and dv.cache_statistics().derived == 0 and dv.cache_statistics().disk_hits == 1
    print(f"N = 2 cubic, order 2: uncached {uncached:.3f} s, memory {memory:.2e} s, disk {disk:.3f} s")
    files[0].write_text('{"key": "truncat')
    dv.clear_memory_cache()
    assert derive(laws, series_stiffnesses(params.lam), order=2) == first
    assert dv.cache_statistics().derived == 1  # the corrupt entry was ignored ...
    dv.clear_memory_cache()
    derive(laws, series_stiffnesses(params.lam), order=2)
    assert dv.cache_statistics() == dv.CacheStatistics(derived=0, disk_hits=1, memory_hits=0)  # ... and rewritten
    # Another order or amplitude is another derivation.
    derive(laws, series_stiffnesses(params.lam), order=2, amplitude=PAPER_AMPLITUDE)
    assert dv.cache_statistics().derived == 1


class _Planted:
    """A pickle that would create ``path`` when loaded: what a planted cache file could do."""

    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (open, (str(self.path), "w"))


def _fig2b_inputs():
    params = PRESETS["fig2b"].params
    return (Z * (1 + params.alpha1 * Z**2), Z * (1 + params.alpha2 * Z**2)), series_stiffnesses(params.lam)


def test_a_planted_pickle_in_the_cache_is_never_executed_and_is_rewritten_as_text(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_CACHE", str(tmp_path / "cache"))
    laws, stiffnesses = _fig2b_inputs()
    dv.clear_memory_cache()
    first = derive(laws, stiffnesses, order=2)
    (entry,) = (tmp_path / "cache" / "derivations").glob("*.json")
    canary = tmp_path / "PWNED"
    entry.write_bytes(pickle.dumps({"key": _Planted(canary)}))
    dv.clear_memory_cache()
    assert derive(laws, stiffnesses, order=2) == first
    assert not canary.exists()
    assert dv.cache_statistics().derived == 1  # the planted file was ignored ...
    rewritten = json.loads(entry.read_text())
    assert rewritten["frequency"] == "0.39497558226897067*s1**2 + 1.0"  # ... and rewritten as text
    # Text that is code, under the right key, is refused by the walker: ignored, never run.
    rewritten["frequency"] = f"__import__('os').system('touch {canary}') + s1"
    entry.write_text(json.dumps(rewritten))
    dv.clear_memory_cache()
    assert derive(laws, stiffnesses, order=2) == first
    assert not canary.exists() and dv.cache_statistics().derived == 1


def test_the_disk_cache_round_trips_a_derivation_exactly(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_CACHE", str(tmp_path))
    # Numbers (fig2b's floats), a non-polynomial law, and symbolic parameters named like Python
    # keywords (lambda): each read back from its text equals the derivation, field by field.
    cases = [
        (*_fig2b_inputs(), 2, dv.BODY_TURNING_POINT),
        (("z + atan(z)**3", Z), (2, 2), 3, Amplitude("z1", Measure.FIRST_HARMONIC)),
        (PAPER_LAWS, PAPER_STIFFNESSES, 2, PAPER_AMPLITUDE),
    ]
    for laws, stiffnesses, order, amplitude in cases:
        dv.clear_memory_cache()
        derived = derive(laws, stiffnesses, order=order, amplitude=amplitude)
        dv.clear_memory_cache()
        again = derive(laws, stiffnesses, order=order, amplitude=amplitude)
        assert dv.cache_statistics().disk_hits == 1
        for field in dataclasses.fields(dv.Derivation):
            assert getattr(again, field.name) == getattr(derived, field.name), field.name
    assert all(path.read_text().startswith("{") for path in (tmp_path / "derivations").iterdir())


def test_the_cache_key_changes_with_the_sympy_and_harness_versions(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_CACHE", str(tmp_path))
    laws, stiffnesses = _fig2b_inputs()
    dv.clear_memory_cache()
    derive(laws, stiffnesses, order=2)
    for versions in (("sympy 0.0", dv._VERSIONS[1]), (dv._VERSIONS[0], "harness 0.0")):
        monkeypatch.setattr(dv, "_VERSIONS", versions)
        dv.clear_memory_cache()
        derive(laws, stiffnesses, order=2)
        assert dv.cache_statistics() == dv.CacheStatistics(derived=1, disk_hits=0, memory_hits=0)
    assert len(list((tmp_path / "derivations").glob("*.json"))) == 3


def test_a_failed_cache_write_leaves_no_temporary_file(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_CACHE", str(tmp_path))
    laws, stiffnesses = _fig2b_inputs()

    def interrupted(source, destination):
        raise KeyboardInterrupt

    monkeypatch.setattr(dv.os, "replace", interrupted)
    dv.clear_memory_cache()
    with pytest.raises(KeyboardInterrupt):
        derive(laws, stiffnesses, order=2)
    assert list((tmp_path / "derivations").iterdir()) == []


@pytest.mark.parametrize(
    "law, message",
    [
        ("__import__('os').system('touch PWNED') + z", "attribute access"),
        ("z + alpha*z**3", "the name 'alpha'"),
        ("z + z^3", "use \\*\\* for powers"),
    ],
)
def test_a_law_given_as_text_is_read_by_the_whitelisted_walker(law, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ParameterError, match=f"law 1 must not contain .*{message}"):
        derive([law], [1], order=2)
    assert list(tmp_path.iterdir()) == []


def test_a_law_that_is_neither_sympy_nor_a_number_nor_text_is_refused():
    with pytest.raises(ParameterError, match="law 1 must be a sympy expression, a number or text"):
        derive([object()], [1], order=2)


def test_derivation_and_solution_survive_pickling():
    derived, _ = _fig2b(2)
    solution = LindstedtSolution.of(derived, AmplitudePhase(0.3, 0.2), t_end=10.0)
    solution.evaluate([1.0])  # builds the lambdified functions, which are not pickled
    restored = pickle.loads(pickle.dumps(solution))
    assert restored.evaluate([1.0, 2.0]).signals.keys() == solution.evaluate([1.0]).signals.keys()
    assert restored.evaluate([1.0, 2.0])["x"] == pytest.approx(solution.evaluate([1.0, 2.0])["x"], rel=0, abs=0)


@pytest.mark.parametrize(
    ("laws", "stiffnesses", "message"),
    [
        ([Z + 1], [1], re.escape("f(0) = 0")),
        ([-Z + Z**3], [1], re.escape("f'(0) > 0")),
        ([Z + Z ** sp.Rational(3, 2)], [1], "analytic at z = 0"),
        ([sp.Symbol("y")], [1], "expression in the symbol z"),
        ([Z * (1 + A * Z**2)], [1], "reserved symbols"),
        ([Z, Z], [1, -2], "stiffness 2 must be > 0"),
        ([Z, Z], [1], "equal length"),
    ],
)
def test_bad_laws_are_refused_with_the_reason(laws, stiffnesses, message):
    with pytest.raises(ParameterError, match=message):
        derive(laws, stiffnesses, order=2)


def test_bad_options_are_refused():
    with pytest.raises(OptionError, match="order must be an integer >= 0"):
        derive([Z], [1], order=-1)
    with pytest.raises(OptionError, match=r"amplitude signal must be 'x' or one of \['z1', 'z2'\]"):
        derive([Z, Z], [2, 2], order=2, amplitude=Amplitude("z3"))
    with pytest.raises(ParameterError, match=r"numbers for its parameters .*\['alpha1', 'alpha2', 'lambda'\]"):
        _paper(2).angular_frequency(0.1)
    with pytest.raises(ParameterError, match="t_end must be finite and > 0"):
        LindstedtSolution.of(_fig2b(2)[0], PositionVelocity(0.1, 0.0), t_end=0.0)


def test_taylor_coefficients_of_a_power_equal_its_expansion_without_expanding_it():
    law = (1 + Z + sp.Rational(1, 3) * Z**2 + a1 * Z**3) ** 5 - 1 + Z * sp.atan(Z) ** 2
    expanded = sp.Poly(sp.expand(sp.series(law, Z, 0, 6).removeO()), Z)
    coefficients = dv._series_coefficients(law, 5, 0)
    assert [sp.expand(c - expanded.coeff_monomial(Z**m)) for m, c in enumerate(coefficients) if m] == [0] * 5
    # A power of a long sum, whose full expansion has ~1e11 terms, derives in about a second
    # (measured 1.0 s); the bound is for a loaded machine.
    started = time.perf_counter()
    derived = derive(["z + (1+z+z**2+z**3+z**4+z**5+z**6+z**7+z**8+z**9)**64 - 1"], [1], order=2)
    assert time.perf_counter() - started < 30.0
    # f = 65 z + 2080 z^2 + 45760 z^3 + ... (binomial(63 + m, m) from (1 - z)^-64), so omega_0^2
    # = 65, g2 = 32, g3 = 704, and omega = omega_0 (1 + (3 g3 / 8 - 5 g2^2 / 12) A^2) (Lindstedt).
    assert derived.frequency == sp.sqrt(65) * (1 + (sp.Rational(3, 8) * 704 - sp.Rational(5, 12) * 32**2) * A**2)
