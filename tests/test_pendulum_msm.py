"""The pendulum's MSM solution (41)-(43): the identities among Gamma1...Gamma6 (sympy), the code
against the printed formulas, the tau = 0 map and its inverse, which variant is consistent to
third order in amplitude (against the reference), and where it applies. ERRATA items 6-11."""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from harness.solvers.msm import pendulum as pm
from harness.solvers.msm.continuation import jacobian
from harness.systems.pendulum.equations import swing_acceleration
from harness.systems.pendulum.params import (
    PRESETS,
    PendulumAmplitudes,
    PendulumParams,
    PendulumState,
    swing_frequency_bound,
)
from harness.solvers.reference.pendulum import solve_pendulum_reference

lam, al1, al2, w, z1r, z2r = sp.symbols("lambda alpha1 alpha2 w z1r z2r", real=True)
a10, a20, psi10, psi20, tau = sp.symbols("a10 a20 psi10 psi20 tau", real=True)
# k and d: the variants' parameters, Gamma2 + Gamma3 +/- k Gamma4 and the d (4 w^2 - 1) denominator.
k, d = sp.symbols("k d", positive=True)

# Transcribed from the paper, the Gammas after (43).
G1 = 1 + 3 * (z2r**2 * al2 + z1r**2 * al1 * lam) / (2 * (1 + lam))
G2 = 3 * a20**2 * w**2 * (w**2 - 1) / (4 * (4 * w**2 - 1))
G3 = (2 + 3 * z2r**2 * al2 + 2 * lam + 3 * z1r**2 * al1 * lam) / (2 * (1 + lam))
G4 = (
    12 * a10**2 * (1 + lam) ** 2 * (w - w**3) + w * (8 * a20**2 * w**4 + (16 - a20**2) - w**2 * (64 + 7 * a20**2))
) / (8 * (4 * w**2 - 1))
G5 = 12 * w * a10**2 * (1 + lam) ** 2 * (w**2 - 1) / (64 * w**2 - 16)
G6 = (-8 * a20**2 * w**5 - w * (16 - a20**2) + w**3 * (64 + 7 * a20**2)) / (64 * w**2 - 16)
OMEGA_Z, OMEGA_PHI = G1 + G2, G5 + G6

# Transcribed from the paper, (41)-(43), each inline "/ x(y)" read as dividing by x(y), and with
# 2 Gamma4 -> k Gamma4 and 192 -> d in the two places the variants differ.
Z1 = (
    a10 * lam * (1 - 3 * (z1r**2 * al1 - z2r**2 * al2)) * sp.cos((G1 + G2) * tau + psi10)
    + a20**2 * w**2 * lam * (3 * sp.cos(2 * (G5 + G6) * tau + 2 * psi20) + 4 * w**2 - 1)
    / (4 * (4 * w**2 - 1) * (1 + lam))
    - 3
    * a10
    * a20**2
    * w
    * lam
    * (
        (1 + w - 2 * w**2) * sp.cos((G2 + G3 + k * G4) * tau + psi10 - 2 * psi20)
        + (-1 + w + 2 * w**2) * sp.cos((G2 + G3 - k * G4) * tau + psi10 + 2 * psi20)
    )
    / (16 * (4 * w**2 - 1))
)
Z2 = (
    a10 * sp.cos((G1 + G2) * tau + psi10)
    + a20**2 * w**2 * (4 * w**2 - 1 + 3 * sp.cos(2 * (G5 + G6) * tau + 2 * psi20)) / (4 * (4 * w**2 - 1) * (1 + lam))
    - 3
    * a10
    * a20**2
    * w
    * (
        (1 + w - 2 * w**2) * sp.cos((G2 + G3 + k * G4) * tau + psi10 - 2 * psi20)
        + (-1 + w + 2 * w**2) * sp.cos((G2 + G3 - k * G4) * tau + psi10 + 2 * psi20)
    )
    / (16 * (4 * w**2 - 1))
)
DIFFERENCE_COEFFICIENT = (-2 - 3 * w + 2 * w**2, 2 - 3 * w - 2 * w**2)
MINUS_COEFFICIENT = a20 * a10**2 * w * (6 - 5 * w + w**2) * (1 + lam) ** 2 / (16 * (2 * w - 1))
PLUS_COEFFICIENT = a20 * a10**2 * w * (-6 + 7 * w + 9 * w**2 + 2 * w**3) * (1 + lam) ** 2 / (d * (4 * w**2 - 1))
PHI = (
    a20 * sp.cos((G5 + G6) * tau + psi20)
    + a10
    * a20
    * w
    * (1 + lam)
    * (
        DIFFERENCE_COEFFICIENT[0] * sp.cos((-G1 - G2 + G5 + G6) * tau - psi10 + psi20)
        + DIFFERENCE_COEFFICIENT[1] * sp.cos((G1 + G2 + G5 + G6) * tau + psi10 + psi20)
    )
    / (2 * (4 * w**2 - 1))
    + MINUS_COEFFICIENT * sp.cos((-2 * (G2 + G3) - G4 / 2) * tau - 2 * psi10 + psi20)
    + PLUS_COEFFICIENT * sp.cos((2 * (G2 + G3) - G4 / 2) * tau + 2 * psi10 + psi20)
    + a20**3 * (1 - 49 * w**2) * sp.cos(3 * (G5 + G6) * tau + 3 * psi20) / (192 * (4 * w**2 - 1))
)
VARIANT_VALUES = {pm.Variant.PRINTED: {k: 2, d: 192}, pm.Variant.CORRECTED: {k: 1, d: 16}}

FIG6 = PRESETS["fig6"]


# --- 1. identities among the Gammas (ERRATA items 7-9), in the paper and in the code ---------

_GAMMAS = sp.lambdify((lam, al1, al2, w, z1r, z2r, a10, a20), [G1, G2, G3, G4, G5, G6])
#: (params, a10, a20) at which the identities are checked in harness.solvers.msm.pendulum too.
_GAMMA_SAMPLES = [
    (FIG6.params, FIG6.initial.a10, FIG6.initial.a20),
    (PendulumParams(0.5, 1.0, 0.2, 0.9), 0.2, 0.05),
    (PendulumParams(8.0, 0.0, 1.5, 0.3), 0.1, 0.3),
]


def _gammas(params: PendulumParams, a10_: float, a20_: float) -> tuple[pm.Gammas, list[float]]:
    """The harness's Gammas and the transcribed ones (sympy, above) at the same point."""
    values = _GAMMAS(params.lam, params.alpha1, params.alpha2, params.w, *params.static_elongations, a10_, a20_)
    return pm.Gammas.of(params, a10_, a20_), values


def _term(terms, phase: float) -> tuple[float, float, float]:
    """The (amplitude, frequency, phase) term of a `pm.HarmonicSum` with this phase."""
    (found,) = [term for term in terms if abs(term[2] - phase) < 1e-12]
    return found


def test_gamma3_is_gamma1():
    """Item 7, confirmed: so Gamma2 + Gamma3 of the mixed terms is exactly Omega_z."""
    assert sp.simplify(G3 - G1) == 0
    for params, a10_, a20_ in _GAMMA_SAMPLES:
        gammas, (g1, *_) = _gammas(params, a10_, a20_)
        # The code's two expressions round differently: a few ulps of Gamma ~ 1.
        assert gammas.g1 == pytest.approx(g1, rel=1e-15)
        assert gammas.g3 == pytest.approx(g1, rel=1e-15)
        assert gammas.mixed == pytest.approx(gammas.longitudinal, rel=1e-15)


def test_gamma4_is_minus_twice_the_swing_frequency():
    """Item 8, confirmed: Gamma4 = -2 (Gamma5 + Gamma6) for all amplitudes and parameters."""
    assert sp.simplify(G4 + 2 * OMEGA_PHI) == 0
    for params, a10_, a20_ in _GAMMA_SAMPLES:
        gammas, (_, g2, _, g4, g5, g6) = _gammas(params, a10_, a20_)
        # A few ulps of the largest term of the numerators, 16 w / (8 |4 w^2 - 1|) <= 2.
        for got, expected in ((gammas.g2, g2), (gammas.g4, g4), (gammas.g5, g5), (gammas.g6, g6)):
            assert got == pytest.approx(expected, rel=1e-14, abs=1e-15)
        assert gammas.g4 == pytest.approx(-2.0 * gammas.swing, rel=1e-14)


def test_printed_mixed_frequencies_are_omega_z_minus_plus_four_omega_phi():
    """Item 8, confirmed: since Gamma3 = Gamma1 exactly (not only to some order), the printed
    Gamma2 + Gamma3 +/- 2 Gamma4 are exactly Omega_z -/+ 4 Omega_phi, whereas their phases
    psi10 -/+ 2 psi20 belong to Omega_z -/+ 2 Omega_phi = Gamma2 + Gamma3 +/- Gamma4."""
    for sign in (1, -1):
        assert sp.simplify(G2 + G3 + sign * 2 * G4 - (OMEGA_Z - sign * 4 * OMEGA_PHI)) == 0
        assert sp.simplify(G2 + G3 + sign * G4 - (OMEGA_Z - sign * 2 * OMEGA_PHI)) == 0
        assert sp.simplify(G2 + G3 + sign * 2 * G4 - (OMEGA_Z - sign * 2 * OMEGA_PHI)) != 0
    # The code's mixed terms (found by their phases) carry k = 4 (printed) and 2 (corrected).
    psi10_, psi20_ = 0.7, -1.2
    for variant, multiple in ((pm.Variant.PRINTED, 4.0), (pm.Variant.CORRECTED, 2.0)):
        solution = pm.PendulumMsmSolution.of(
            FIG6.params, PendulumAmplitudes(0.07, 0.27, psi10_, psi20_), t_end=1.0, variant=variant
        )
        omega_z, omega_phi = solution.gammas.longitudinal, solution.gammas.swing
        for signal in (solution.z1, solution.z2):
            for sign in (1, -1):
                _, frequency, _ = _term(signal.terms, psi10_ - sign * 2 * psi20_)
                # Sums of O(1) Gammas: a few ulps.
                assert frequency == pytest.approx(omega_z - sign * multiple * omega_phi, rel=1e-14), (variant, sign)


def test_the_corrected_denominator_makes_the_two_a20_a10_squared_terms_mirror_images():
    """Item 9: 6 - 5w + w^2 = (w - 2)(w - 3) and -6 + 7w + 9w^2 + 2w^3 = (2w - 1)(w + 2)(w + 3),
    so with d = 16 the (2 Omega_z + Omega_phi) coefficient is the (-2 Omega_z + Omega_phi) one
    at -w, as for the a10 a20 pair of (43); with the printed d = 192 it is 12 times smaller."""
    mirrored = MINUS_COEFFICIENT.subs(w, -w)
    assert sp.simplify(PLUS_COEFFICIENT.subs(d, 16) - mirrored) == 0
    assert sp.simplify(PLUS_COEFFICIENT.subs(d, 192) - mirrored / 12) == 0
    beat_minus = w * DIFFERENCE_COEFFICIENT[0] / (4 * w**2 - 1)
    beat_plus = w * DIFFERENCE_COEFFICIENT[1] / (4 * w**2 - 1)
    assert sp.simplify(beat_plus - beat_minus.subs(w, -w)) == 0
    # The code's two terms (found by their phases) have the transcribed coefficients.
    params, a = FIG6.params, PendulumAmplitudes(0.07, 0.27, 0.7, -1.2)
    values = {lam: params.lam, w: params.w, a10: a.a10, a20: a.a20}
    for variant, denominator in VARIANT_VALUES.items():
        phi = pm.PendulumMsmSolution.of(params, a, t_end=1.0, variant=variant).phi
        plus, _, _ = _term(phi.terms, 2 * a.psi10 + a.psi20)
        minus, _, _ = _term(phi.terms, -2 * a.psi10 + a.psi20)
        # Products of a few O(1) factors: a few ulps.
        assert plus == pytest.approx(float(PLUS_COEFFICIENT.subs(denominator).subs(values)), rel=1e-14)
        assert minus == pytest.approx(float(MINUS_COEFFICIENT.subs(values)), rel=1e-14)


# --- 2. the code evaluates the printed formulas ----------------------------------------------

_SYMBOLS = (lam, al1, al2, w, z1r, z2r, a10, a20, psi10, psi20, tau)
_TRANSCRIBED = {
    variant: sp.lambdify(
        _SYMBOLS,
        [e.subs(values) for e in (Z1, Z2, PHI, sp.diff(Z1 + Z2, tau), sp.diff(PHI, tau))],
    )
    for variant, values in VARIANT_VALUES.items()
}
_SIGNALS = ("z1", "z2", "phi", "v", "omega")


@settings(max_examples=80, deadline=None)
@given(
    st.floats(0.1, 10),
    st.floats(0, 2),
    st.floats(0, 2),
    st.floats(0.05, 0.98),
    st.floats(0.0, 0.3),
    st.floats(0.01, 0.3),
    st.floats(-3, 3),
    st.floats(-3, 3),
    st.floats(0, 50),
    st.sampled_from(list(pm.Variant)),
)
def test_code_evaluates_eqs_41_to_43(lam_, al1_, al2_, w_fraction, a10_, a20_, psi10_, psi20_, t, variant):
    w_ = w_fraction * swing_frequency_bound(lam_, al1_, al2_)
    # Away from the poles 4 w^2 = 1 (and 2 w = 1, the same point), where `applicability` refuses.
    assume(abs(4 * w_**2 - 1) > pm.RESONANCE_MARGIN)
    params = PendulumParams(lam_, al1_, al2_, w_)
    solution = pm.PendulumMsmSolution.of(
        params, PendulumAmplitudes(a10_, a20_, psi10_, psi20_), t_end=t, variant=variant
    )
    got = solution.evaluate(t)
    expected = _TRANSCRIBED[variant](lam_, al1_, al2_, w_, *params.static_elongations, a10_, a20_, psi10_, psi20_, t)
    terms = (solution.z1, solution.z2, solution.phi)
    for name, value in zip(_SIGNALS, expected):
        # Both sides round the same terms in a different order: the error is a few ulps of the
        # largest term (times its frequency for the rates, at most ~4), so 1e-12 of their sum.
        scale = 1.0 + sum(abs(c.constant) + sum(abs(a) * (1 + abs(f)) for a, f, _ in c.terms) for c in terms)
        assert got[name][0] == pytest.approx(value, abs=1e-12 * scale), name


# --- 3. the tau = 0 map and its inverse -------------------------------------------------------

_ROUND_TRIP_AMPLITUDES = [
    FIG6.initial,
    PendulumAmplitudes(0.05, 0.2, 0.7, -1.2),
    PendulumAmplitudes(0.02, 0.35, -2.5, 2.0),
    PendulumAmplitudes(0.1, 0.05, 3.0, 0.4),
]


@pytest.mark.parametrize("variant", list(pm.Variant))
@pytest.mark.parametrize("amplitudes", _ROUND_TRIP_AMPLITUDES)
def test_inversion_round_trip(variant, amplitudes):
    params = FIG6.params
    state = pm.initial_state(params, amplitudes, variant)
    inversion = pm.invert_initial_state(params, state, variant)
    assert inversion.applicable, inversion.reason
    got = inversion.amplitudes
    # Newton stops at steps of 1e-15 relative (harness.solvers.msm.continuation), so the error is
    # below ~10x that last step: measured at most 1.1e-16 in the amplitudes and 2.2e-16 in the
    # phases over these cases (this test, printing the maxima).
    assert (got.a10, got.a20) == pytest.approx((amplitudes.a10, amplitudes.a20), abs=1e-14)
    for phase, expected in ((got.psi10, amplitudes.psi10), (got.psi20, amplitudes.psi20)):
        assert math.remainder(phase - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-14)


def test_jacobian_at_zero_amplitude():
    """Only the fundamentals are linear: z0 = c x1, v0 = -Gamma1 c y1, phi0 = x2, omega0 = -w y2
    with c = 1 + lam (1 - 3 (z1r^2 alpha1 - z2r^2 alpha2)); determinant Gamma1 w c^2 > 0 at Fig. 6."""
    params = FIG6.params
    z1r_, z2r_ = params.static_elongations
    c = 1 + params.lam * (1 - 3 * (z1r_**2 * params.alpha1 - z2r_**2 * params.alpha2))
    gamma1 = pm.Gammas.of(params, 0.0, 0.0).g1
    for variant in pm.Variant:
        got = jacobian(lambda p: pm.cartesian_state_map(params, p, variant), np.zeros(4))
        # Central differences of a polynomial map at step 1e-10: truncation ~1e-20, rounding
        # ~1e-16; measured 4.4e-16 (this test, printing it).
        np.testing.assert_allclose(got, np.diag([c, -gamma1 * c, 1.0, -params.w]), atol=1e-14)


@pytest.mark.parametrize("amplitudes", _ROUND_TRIP_AMPLITUDES)
def test_variants_phi0_differs_by_exactly_the_192_versus_16_term(amplitudes):
    """At tau = 0 the frequencies drop out of the values, so z0 agrees and phi0 differs by the
    (2 Omega_z + Omega_phi) term's coefficient (1/16 - 1/192)/(4 w^2 - 1) times its cosine."""
    params = FIG6.params
    printed = pm.initial_state(params, amplitudes, pm.Variant.PRINTED)
    corrected = pm.initial_state(params, amplitudes, pm.Variant.CORRECTED)
    w_, a = params.w, amplitudes
    term = (
        a.a20 * a.a10**2 * w_ * (-6 + 7 * w_ + 9 * w_**2 + 2 * w_**3) * (1 + params.lam) ** 2
        * (1 / 16 - 1 / 192) / (4 * w_**2 - 1) * math.cos(2 * a.psi10 + a.psi20)
    )
    # The same floating-point terms, summed in a different order: a few ulps of phi0 ~ 0.3.
    assert corrected.z0 == pytest.approx(printed.z0, abs=1e-15)
    assert corrected.phi0 - printed.phi0 == pytest.approx(term, abs=1e-15)
    assert abs(term) > 1e-6  # so the test above can fail


def test_inversion_refuses_at_resonance():
    params = PendulumParams(2.5, 0.35, 0.25, 0.49)
    state = pm.initial_state(params, FIG6.initial)
    inversion = pm.invert_initial_state(params, state)
    assert not inversion.applicable
    assert "resonance" in inversion.reason


# --- 4. which variant is consistent to third order (items 8-9, against the reference) -------

_EPSILONS = np.array([0.01, 0.02, 0.04, 0.08])


def _error_exponent(params: PendulumParams, ratio: float, variant: pm.Variant) -> tuple[float, np.ndarray]:
    """Max error over z1, z2, phi, v, omega against the reference started from the variant's own
    tau = 0 state, over two swing periods, for a20 = eps, a10 = ratio eps; and its log-log slope."""
    errors = []
    for eps in _EPSILONS:
        # Generic phases, so that v0 and omega0 are non-zero and the rates are tested too.
        amplitudes = PendulumAmplitudes(ratio * eps, eps, 0.3, 0.5)
        msm = pm.PendulumMsmSolution.of(params, amplitudes, t_end=1.0, variant=variant)
        horizon = 2 * msm.swing_period
        reference = solve_pendulum_reference(params, pm.initial_state(params, amplitudes, variant), t_end=horizon)
        grid = np.linspace(0.0, horizon, 2001)
        ours, theirs = msm.evaluate(grid), reference.evaluate(grid)
        errors.append(max(np.max(np.abs(ours[s] - theirs[s])) for s in _SIGNALS))
    errors = np.array(errors)
    return float(np.polyfit(np.log(_EPSILONS), np.log(errors), 1)[0]), errors


@pytest.mark.parametrize(
    "lam_, w_, ratio",
    [
        (2.5, 0.7, 0.07 / 0.27),  # Fig. 6's lam, w and amplitude ratio, linear springs
        (0.5, 0.9, 1.0),  # soft second spring, w near 1, equal amplitudes
    ],
)
def test_only_the_corrected_variant_is_consistent_to_third_order(lam_, w_, ratio):
    """With alpha1 = alpha2 = 0 only the geometric nonlinearity is left and (41)-(43) should be
    exact to third order in amplitude: error O(eps^4) on a fixed horizon (missing a^4 terms;
    the frequency error, O(eps^4) by parity, only adds O(eps^5) there).

    Measured (these eps, DOP853 at rtol 1e-12, errors >= 1e-8 >> its 1e-12):
    lam 2.5, w 0.7: printed slope 3.01, corrected 3.99, error ratio 71 at eps = 0.01, 9.3 at 0.08;
    lam 0.5, w 0.9: printed 3.02, corrected 4.03, ratios 88 and 10.6.
    Items 8 and 9 are both needed: either alone leaves slope 3.0 (checked while writing this).
    """
    params = PendulumParams(lam_, 0.0, 0.0, w_)
    printed_slope, printed_errors = _error_exponent(params, ratio, pm.Variant.PRINTED)
    corrected_slope, corrected_errors = _error_exponent(params, ratio, pm.Variant.CORRECTED)
    # 3 +/- 0.2 and 4 +/- 0.3: the fitted slopes sit within 0.03 of 3 and 4; the margins allow
    # for the next-order terms at eps = 0.08 and the choice of parameters.
    assert printed_slope == pytest.approx(3.0, abs=0.2)
    assert corrected_slope == pytest.approx(4.0, abs=0.3)
    # The ratio is ~ 1 / eps (0.7-0.9 / eps measured); half that is the margin.
    assert np.all(printed_errors / corrected_errors > 0.35 / _EPSILONS)


def test_cubic_springs_leave_a_first_order_error():
    """Item 10, confirmed: with the Fig. 6 springs the error is O(eps) even at small amplitude,
    because (41)-(43) are first order in the springs' nonlinearity: Gamma1 is the first-order
    expansion of the linearised longitudinal frequency, so its O(alpha^2 z_r^4) error makes the
    phase drift, error ~ a Delta t. Measured slopes 1.10 (printed) and 1.07 (corrected)."""
    slope, _ = _error_exponent(FIG6.params, 0.07 / 0.27, pm.Variant.CORRECTED)
    # 1 +/- 0.3: well below the 4 of linear springs; the amplitude (alpha z_r z^2) terms add
    # O(eps^2), which pull the slope above 1 at the larger eps.
    assert slope == pytest.approx(1.0, abs=0.3)


@pytest.fixture(scope="module")
def gamma1_expansion():
    """(first-order, second-order) coefficients in delta of sqrt(exact stiffness) - Gamma1 with
    alpha_i -> delta alpha_i at fixed z_ir."""
    delta = sp.symbols("delta")
    compliance = lam / ((1 + lam) * (1 + 3 * delta * al1 * z1r**2)) + 1 / ((1 + lam) * (1 + 3 * delta * al2 * z2r**2))
    exact = sp.series(sp.sqrt(1 / compliance), delta, 0, 3).removeO()
    gamma1 = G1.subs({al1: delta * al1, al2: delta * al2})
    difference = sp.expand(sp.simplify(exact - gamma1))
    return sp.simplify(difference.coeff(delta, 1)), sp.simplify(difference.coeff(delta, 2))


@pytest.mark.parametrize(
    "params",
    [FIG6.params, PendulumParams(0.5, 1.0, 0.2, 0.9), PendulumParams(2.5, 0.0035, 0.0025, 0.7)],
    ids=["fig6", "soft", "weak-cubic"],
)
def test_gamma1_is_the_first_order_expansion_of_the_linear_frequency(gamma1_expansion, params):
    """Item 10: the exact linearised stiffness of the chain, 1 / sum_i (1 / (k_i (1 + 3 alpha_i
    z_ir^2))), has the square root Gamma1 to first order in alpha, and differs at second order;
    the code's Gamma1 differs from the code's chain by that second-order term."""
    first_order, second_order = gamma1_expansion
    assert first_order == 0
    assert second_order != 0
    chain = params.chain
    exact_frequency = math.sqrt(1.0 / chain.compliance(chain.elongations(params.static_force)))
    difference = exact_frequency - pm.Gammas.of(params, 0.0, 0.0).g1
    z1r_, z2r_ = params.static_elongations
    predicted = float(second_order.subs({lam: params.lam, al1: params.alpha1, al2: params.alpha2, z1r: z1r_, z2r: z2r_}))
    # The series is in 3 alpha_i z_ir^2: the third-order term is that small relative to the
    # second. Measured |difference / predicted - 1| = 1.6, 1.3 and 1.7 times max_i alpha_i z_ir^2
    # (fig6, soft, weak-cubic; this test, printing the ratio).
    small = max(params.alpha1 * z1r_**2, params.alpha2 * z2r_**2)
    assert difference == pytest.approx(predicted, rel=3.0 * small)


# --- 5. applicability --------------------------------------------------------------------------


def test_not_applicable_near_the_internal_resonance():
    applicable, reason = pm.applicability(PendulumParams(2.5, 0.35, 0.25, 0.49))
    assert not applicable
    assert "-0.0396" in reason  # 4 (0.49)^2 - 1


def test_applicable_at_fig6():
    applicable, reason = pm.applicability(FIG6.params)
    assert applicable, reason


def test_applicable_above_w_one_with_a_warning():
    """Item 10: w >= 1 is flagged, not refused (the Fig. 6 springs allow w up to 1.0589)."""
    applicable, reason = pm.applicability(PendulumParams(2.5, 0.35, 0.25, 1.03))
    assert applicable
    assert "item 10" in reason


def test_fig6_point_of_item_11():
    """Item 11, confirmed for w = 0.7: s = z1r + z2r = 0.476, alpha_i z_ir^2 <= 0.04, and
    4 w^2 - 1 = 0.96, far from the resonance margin."""
    z1r_, z2r_ = FIG6.params.static_elongations
    assert z1r_ + z2r_ == pytest.approx(0.48, abs=0.005)  # "about 0.48" of the ERRATA
    assert max(FIG6.params.alpha1 * z1r_**2, FIG6.params.alpha2 * z2r_**2) < 0.05  # "small": <= 0.04
    assert 4 * FIG6.params.w**2 - 1 > 10 * pm.RESONANCE_MARGIN


def test_trivial_solution_belongs_to_eq_35():
    """Item 6, confirmed: r = 1 + z1 + z2 = 0 solves (35) (its factor r) but not (34). The code
    integrates (35) divided by r, so it must refuse to start at r = 0."""
    z1, z2, zdd, zd, phi_, phid, phidd = sp.symbols("z1 z2 zdd zd phi phid phidd")
    radius = 1 + z1 + z2
    eq34 = (
        zdd
        + (1 + 3 * z2r**2 * al2) * (1 + lam) * z2
        + 3 * z2r * al2 * (1 + lam) * z2**2
        + al2 * (1 + lam) * z2**3
        - w**2 * (sp.cos(phi_) - 1)
        - radius * phid**2
    )
    eq35 = radius * (radius * phidd + 2 * zd * phid + w**2 * sp.sin(phi_))
    assert sp.simplify(eq35.subs(z1, -1 - z2)) == 0
    assert sp.simplify(eq34.subs(z1, -1 - z2)) != 0
    # The code's swing equation is the other factor of (35): at phidd = swing_acceleration the
    # bracket vanishes, to the round-off of its O(1) terms (measured 0).
    params = FIG6.params
    r_, zd_, phid_, phi0 = 0.8, 0.3, -0.4, 0.5
    phidd_ = swing_acceleration(r_, zd_, phid_, phi0, params.w**2)
    bracket = (eq35 / radius).subs({z1: r_ - 1, z2: 0, zd: zd_, phid: phid_, phi_: phi0, w: params.w, phidd: phidd_})
    assert abs(float(bracket)) <= 1e-15
    with pytest.raises(ValueError, match="initial radius must be > 0"):
        solve_pendulum_reference(params, PendulumState(-1.0, 0.0, 0.2, 0.0), t_end=1.0)


# --- 6. periods --------------------------------------------------------------------------------


@pytest.mark.parametrize("variant", list(pm.Variant))
def test_periods(variant):
    params, a = FIG6.params, FIG6.initial
    solution = pm.PendulumMsmSolution.of(params, a, t_end=10.0, variant=variant)
    z1r_, z2r_ = params.static_elongations
    values = {
        a10: a.a10, a20: a.a20, w: params.w, lam: params.lam,
        al1: params.alpha1, al2: params.alpha2, z1r: z1r_, z2r: z2r_,
    }
    # Two float evaluations of the same expression: a few ulps of periods ~6-9.
    assert solution.longitudinal_period == pytest.approx(2 * math.pi / float(OMEGA_Z.subs(values)), rel=1e-14)
    assert solution.swing_period == pytest.approx(2 * math.pi / float(OMEGA_PHI.subs(values)), rel=1e-14)
