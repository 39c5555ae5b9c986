"""The spring-pendulum reference (34)-(38) against its Lagrangian, its invariants and its limits."""

import math

import numpy as np
import pytest
import sympy as sp
from scipy import integrate, optimize

from harness.compare.metrics import crossing_period
from harness.systems.pendulum.params import (
    PRESETS,
    PendulumParams,
    PendulumState,
    PhysicalPendulumParams,
    natural_length_unit,
)
from harness.compare.metrics import longitudinal_and_swing_periods
from harness.systems.pendulum.equations import linear_periods
from harness.solvers.reference.pendulum import (
    solve_chain_pendulum,
    solve_paper_length_unit_reading,
    solve_pendulum_reference,
)
from harness.core.springs import CubicSpring, SeriesChain
from harness.systems.pendulum.equations import reduced_rhs

FIG6 = PRESETS["fig6"].params
FIG6_STATE = PendulumState(z0=0.2, v0=0.0, phi0=0.27, omega0=0.0)
#: Far into the cubic and the geometric regime: r drops to ~0.39, |phi| reaches 1.2.
LARGE_STATE = PendulumState(z0=0.4, v0=0.3, phi0=1.2, omega0=0.2)


def _swing_periods(params: PendulumParams, count: float) -> float:
    """``count`` linearised swing periods 2 pi / w."""
    return count * 2.0 * math.pi / params.w


# --- 1. eqs. (34)-(36), (38) from the Lagrangian --------------------------------------------


def _cubic(z, alpha):
    return z * (1 + alpha * z**2)


def _lagrangian_equations():
    """Euler-Lagrange equations in the total elongations Z1, Z2 and phi, physical units.

    The junction is massless, so T depends on Z1 + Z2 only; the Z1 and Z2 equations then differ
    by k1 f1(Z1) - k2 f2(Z2), the junction's own (massless) equation of motion: the balance.
    """
    t = sp.Symbol("t")
    m, k1, k2, lam1, lam2, l10, l20, g = sp.symbols("m k1 k2 Lambda1 Lambda2 L10 L20 g", positive=True)
    big_z1, big_z2, phi = (sp.Function(name)(t) for name in ("Z1", "Z2", "phi"))
    radius = l10 + l20 + big_z1 + big_z2
    kinetic = m / 2 * (radius.diff(t) ** 2 + radius**2 * phi.diff(t) ** 2)
    potential = (
        k1 * (big_z1**2 / 2 + lam1 * big_z1**4 / 4)
        + k2 * (big_z2**2 / 2 + lam2 * big_z2**4 / 4)
        - m * g * radius * sp.cos(phi)
    )
    lagrangian = kinetic - potential
    # d/dt dL/dq' - dL/dq = 0 for each coordinate.
    equations = [sp.diff(lagrangian.diff(q.diff(t)), t) - lagrangian.diff(q) for q in (big_z1, big_z2, phi)]
    return t, (m, k1, k2, lam1, lam2, l10, l20, g), (big_z1, big_z2, phi), equations


def _nondimensional(equations, t, physical, coordinates, symbols):
    """Substitute Z_i = L_s (z_ir + z_i(tau)), tau = omega t and the dimensionless parameters."""
    m, k1, k2, lam1, lam2, l10, l20, g = physical
    big_z1, big_z2, phi = coordinates
    s = symbols
    parameters = {
        k1: s["ke"] * (1 + s["lam"]) / s["lam"],
        k2: s["ke"] * (1 + s["lam"]),
        m: s["ke"] / s["om"] ** 2,
        g: s["w"] ** 2 * s["Ls"] * s["om"] ** 2,
        lam1: s["a1"] / s["Ls"] ** 2,
        lam2: s["a2"] / s["Ls"] ** 2,
        # L10 + L20 = L_s (1 - z1r - z2r): only the sum enters.
        l10: s["Ls"] * (1 - s["z1r"] - s["z2r"]) - l20,
    }
    # Highest derivatives first, so that substituting Z_i does not touch them.
    states = {
        big_z1.diff(t, 2): s["Ls"] * s["om"] ** 2 * s["z1dd"],
        big_z2.diff(t, 2): s["Ls"] * s["om"] ** 2 * s["z2dd"],
        phi.diff(t, 2): s["om"] ** 2 * s["phidd"],
    }
    rates = {
        big_z1.diff(t): s["Ls"] * s["om"] * s["z1d"],
        big_z2.diff(t): s["Ls"] * s["om"] * s["z2d"],
        phi.diff(t): s["om"] * s["phid"],
    }
    values = {
        big_z1: s["Ls"] * (s["z1r"] + s["z1"]),
        big_z2: s["Ls"] * (s["z2r"] + s["z2"]),
        phi: s["phi"],
    }
    return [sp.expand(e.subs(states).subs(rates).subs(values).subs(parameters)) for e in equations]


@pytest.fixture(scope="module")
def lagrangian():
    names = "ke om Ls lam w a1 a2 z1r z2r z1 z2 z1d z2d z1dd z2dd phi phid phidd"
    symbols = dict(zip(names.split(), sp.symbols(names, real=True)))
    t, physical, coordinates, equations = _lagrangian_equations()
    e_z1, e_z2, e_phi = _nondimensional(equations, t, physical, coordinates, symbols)
    s = symbols
    force, length = s["ke"] * s["Ls"], s["ke"] * s["Ls"] ** 2
    return symbols, {
        # The Z2 equation carries spring 2's force: it is the radial equation (34).
        "radial": e_z2 / force,
        "swing": e_phi / length,
        # k1 f1(Z1) - k2 f2(Z2) = 0, in units of k_e L_s.
        "balance": (e_z1 - e_z2) / force,
    }


def _printed(s):
    """Eqs. (34), (35), (36) transcribed from the paper."""
    lam, w, a1, a2 = s["lam"], s["w"], s["a1"], s["a2"]
    z1, z2, z1r, z2r, phi = s["z1"], s["z2"], s["z1r"], s["z2r"], s["phi"]
    eq34 = (
        s["z1dd"]
        + s["z2dd"]
        + (1 + 3 * z2r**2 * a2) * (1 + lam) * z2
        + 3 * z2r * a2 * (1 + lam) * z2**2
        + a2 * (1 + lam) * z2**3
        - w**2 * (sp.cos(phi) - 1)
        - (1 + z1 + z2) * s["phid"] ** 2
    )
    eq35 = (1 + z1 + z2) * ((1 + z1 + z2) * s["phidd"] + 2 * (s["z1d"] + s["z2d"]) * s["phid"] + w**2 * sp.sin(phi))
    eq36 = lam * z2 * (a2 * z2 * (z2 + 3 * z2r) + 3 * a2 * z2r**2 + 1) - z1 * (
        a1 * z1 * (z1 + 3 * z1r) + 3 * a1 * z1r**2 + 1
    )
    return eq34, eq35, eq36


def _static_relations(s, alpha_in_second_part):
    """(38) solved for lam and w^2: z2r f2 = w^2/(1+lam), z1r(1 + alpha z1r^2) = lam w^2/(1+lam)."""
    f2r = _cubic(s["z2r"], s["a2"])
    lam = _cubic(s["z1r"], alpha_in_second_part) / f2r
    return {s["w"]: sp.sqrt((1 + lam) * f2r), s["lam"]: lam}


def test_eqs_34_to_36_are_the_lagrangian_equations_with_eq38_corrected(lagrangian):
    s, lagrange = lagrangian
    eq34, eq35, eq36 = _printed(s)
    # (36) is the balance minus its static value, scaled by lam / (1 + lam).
    balance_from_36 = -(1 + s["lam"]) / s["lam"] * eq36
    corrected = _static_relations(s, s["a1"])  # ERRATA item 4
    # The swing equation needs no static relation; the others hold once (38) fixes w and lam.
    assert sp.expand(lagrange["swing"] - eq35) == 0
    for derived, printed in ((lagrange["radial"], eq34), (lagrange["balance"], balance_from_36)):
        assert sp.simplify((derived - printed).subs(corrected)) == 0
    # Without (38) they differ by exactly the static weight balance of each spring.
    w2, f1r, f2r = s["w"] ** 2, _cubic(s["z1r"], s["a1"]), _cubic(s["z2r"], s["a2"])
    c1, c2 = (1 + s["lam"]) / s["lam"], 1 + s["lam"]
    assert sp.expand(lagrange["radial"] - eq34 - (c2 * f2r - w2)) == 0
    assert sp.simplify(lagrange["balance"] - balance_from_36 - (c1 * f1r - c2 * f2r)) == 0

    # The code's right-hand side (harness.systems.pendulum.equations.reduced_rhs, which the
    # reference integrates, in the state (F, r', phi, phi')) is the Lagrangian's: at sample
    # states, with the code's static elongations and its split of F, the junction's equation
    # holds and r'', phi'' agree, to the round-off of O(1) terms: measured at most 1.7e-16
    # (this test, printing the differences); 2e-15 is 12x.
    z1r, z2r = FIG6.static_elongations
    rhs = reduced_rhs(FIG6.chain, FIG6.w, 1.0)
    for force, v, phi, omega in [(0.62, 0.1, 0.3, -0.2), (0.31, -0.25, 1.1, 0.5)]:
        total1, total2 = FIG6.chain.elongations(force)
        values = {
            s["ke"]: 1.0, s["om"]: 1.0, s["Ls"]: 1.0, s["lam"]: FIG6.lam, s["w"]: FIG6.w,
            s["a1"]: FIG6.alpha1, s["a2"]: FIG6.alpha2, s["z1r"]: z1r, s["z2r"]: z2r,
            s["z1"]: total1 - z1r, s["z2"]: total2 - z2r, s["z1d"]: v, s["z2d"]: 0.0,
            s["phi"]: phi, s["phid"]: omega,
        }
        _, rate, _, swing_rate = rhs(0.0, np.array([force, v, phi, omega]))
        assert abs(float(lagrange["balance"].subs(values))) <= 2e-15
        # Radial: r'' = z1'' + z2'' (put in z1dd); both equations are linear in the acceleration.
        radial = _linear_root(lagrange["radial"].subs({**values, s["z2dd"]: 0}), s["z1dd"])
        assert radial == pytest.approx(rate, abs=2e-15)
        assert _linear_root(lagrange["swing"].subs(values), s["phidd"]) == pytest.approx(swing_rate, abs=2e-15)


def _linear_root(expression, symbol) -> float:
    """The root of an expression linear in ``symbol`` with every other symbol given a number."""
    at0, at1 = float(expression.subs(symbol, 0)), float(expression.subs(symbol, 1))
    return at0 / (at0 - at1)


def test_eq38_as_printed_leaves_the_static_point_out_of_equilibrium(lagrangian):
    s, lagrange = lagrangian
    rest = {s[name]: 0 for name in ("z1", "z2", "z1d", "z2d", "z1dd", "z2dd", "phi", "phid", "phidd")}
    printed = _static_relations(s, s["a2"])  # alpha2 in the second part, as printed
    balance = sp.simplify(lagrange["balance"].subs(rest).subs(printed))
    # The weight is carried by spring 2 but spring 1 misses c1 (alpha1 - alpha2) z1r^3 of it.
    c1 = (1 + s["lam"]) / s["lam"]
    assert sp.simplify(balance - (c1 * (s["a1"] - s["a2"]) * s["z1r"] ** 3).subs(printed)) == 0
    assert sp.simplify(lagrange["radial"].subs(rest).subs(printed)) == 0
    z1r, z2r = FIG6.static_elongations
    at_fig6 = {s["a1"]: FIG6.alpha1, s["a2"]: FIG6.alpha2, s["z1r"]: z1r, s["z2r"]: z2r}
    # alpha1 - alpha2 = 0.1 at Fig. 6: the junction is out of balance by 5.4e-3 k_e L_s.
    assert abs(float(balance.subs(at_fig6))) > 1e-3
    assert sp.simplify(balance.subs({s["a1"]: s["a2"]})) == 0
    # The code's static point is the corrected one: there the Lagrangian's junction and radial
    # equations hold at rest, to the round-off of the O(w^2) weight: measured 2.2e-16 and 1.7e-16
    # (this test, printing them); 2e-15 is 9x.
    at_rest = {**rest, **at_fig6, s["lam"]: FIG6.lam, s["w"]: FIG6.w, s["ke"]: 1, s["om"]: 1, s["Ls"]: 1}
    assert abs(float(lagrange["balance"].subs(at_rest))) <= 2e-15
    assert abs(float(lagrange["radial"].subs(at_rest))) <= 2e-15


# --- 2. invariants ---------------------------------------------------------------------------


@pytest.mark.parametrize("state", [FIG6_STATE, LARGE_STATE], ids=["fig6", "large"])
def test_energy_is_conserved_and_the_junction_balanced_over_ten_swings(state):
    solution = solve_pendulum_reference(FIG6, state, t_end=_swing_periods(FIG6, 10))
    t = np.linspace(0.0, solution.t_end, 20001)
    trajectory = solution.evaluate(t)
    # DOP853 at rtol 1e-12 with the step cap: measured 4.4e-16 (fig6) and 2.0e-12 (large) (this
    # test, printing the maxima); 2e-11 is 10x the larger.
    assert np.max(np.abs(trajectory["energy"] - trajectory["energy"][0])) <= 2e-11
    # Exact by construction (both springs evaluated at one F): round-off, measured 5.6e-16 and
    # 1.3e-15; 2e-14 is 15x. The start splits z0 to round-off (measured 5.6e-17 and 0).
    assert np.max(solution.junction_residual(t)) <= 2e-14
    assert trajectory["z"][0] == pytest.approx(state.z0, abs=1e-15)
    assert trajectory["phi"][0] == state.phi0


# --- 3. units: L_s against L -----------------------------------------------------------------


def _solve_in_natural_length_unit(params, state, t_end):
    """The true equations in the unit L (radius 1 + z1r^L + z2r^L + z1^L + z2^L), written apart.

    Coordinate: spring 1's total elongation x1; spring 2's follows from the balance in closed
    form, so this shares nothing with the reference's force coordinate.
    """
    unit = natural_length_unit(params)
    c1, c2 = params.stiffnesses
    spring1, spring2 = CubicSpring(unit.alpha1), CubicSpring(unit.alpha2)
    w2 = unit.w**2

    def rhs(_tau, y):
        x1, v, phi, omega = y
        x2 = spring2.elongation(c1 * spring1.force(x1) / c2)
        radius = 1.0 + x1 + x2  # natural length 1 in L
        dx_dx1 = 1.0 + c1 * spring1.slope(x1) / (c2 * spring2.slope(x2))
        return [
            v / dx_dx1,
            radius * omega**2 + w2 * math.cos(phi) - c1 * spring1.force(x1),
            omega,
            -(2.0 * v * omega + w2 * math.sin(phi)) / radius,
        ]

    chain = SeriesChain.cubic(params.stiffnesses, (unit.alpha1, unit.alpha2))
    x0 = sum(unit.static_elongations) + unit.ratio * state.z0
    x1_0 = chain.elongations(chain.force_at(x0))[0]
    y0 = [x1_0, unit.ratio * state.v0, state.phi0, state.omega0]
    result = integrate.solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
    assert result.success
    return unit, result.sol


def test_natural_length_unit_gives_the_same_motion_scaled():
    t_end = _swing_periods(FIG6, 5)
    reference = solve_pendulum_reference(FIG6, FIG6_STATE, t_end=t_end)
    unit, dense = _solve_in_natural_length_unit(FIG6, FIG6_STATE, t_end)
    t = np.linspace(0.0, t_end, 2001)
    x1, v, phi, omega = dense(t)
    ours = reference.evaluate(t)
    q = unit.ratio
    # Two DOP853 runs at rtol 1e-12 over 5 swings: measured 9.1e-13 (z1), 7.4e-13 (v), 1.2e-12
    # (phi), 1.3e-12 (omega) (this test, printing the maxima); 1.5e-11 is 12x the largest.
    assert np.max(np.abs((x1 - unit.static_elongations[0]) / q - ours["z1"])) <= 1.5e-11
    assert np.max(np.abs(v / q - ours["v"])) <= 1.5e-11
    assert np.max(np.abs(phi - ours["phi"])) <= 1.5e-11
    assert np.max(np.abs(omega - ours["omega"])) <= 1.5e-11


def _periods(solution) -> dict[str, float]:
    """T_z and T_phi of a solution by the frequency estimator, located near its linear periods
    (the swing's of a pendulum of length ``rest_radius``)."""
    longitudinal, swing = linear_periods(solution.chain, solution.w)
    measured = longitudinal_and_swing_periods(solution, (longitudinal, swing * math.sqrt(solution.rest_radius)))
    return {motion: period.value for motion, period in measured.items()}


@pytest.mark.parametrize("w", [0.3, 0.7, 1.0])
def test_paper_length_unit_reading_swings_faster_by_sqrt_of_one_plus_s_L(w):
    # ERRATA item 5 claims the L-unit reading's swing period is 4-38 % LONGER. Measured with the
    # same physical system (L-unit parameters from natural_length_unit), it is SHORTER: its
    # pendulum has length L instead of L_s. T_ref / T_paper = sqrt(1 + s_L) = 1.048, 1.381, 3.296
    # at w = 0.3, 0.7, 1.0: the 4-38 % covers w in [0.3, 0.7], and w = 1 (near the bound 1.059,
    # natural length 0.09 L_s) gives 230 %.
    params = PendulumParams(lam=FIG6.lam, alpha1=FIG6.alpha1, alpha2=FIG6.alpha2, w=w)
    unit = natural_length_unit(params)
    # A pure swing of 0.01 rad: z0 = 0 and phi0 are the same numbers in either unit.
    state, t_end = PendulumState(0.0, 0.0, 0.01, 0.0), _swing_periods(params, 5)
    reference = solve_pendulum_reference(params, state, t_end=t_end)
    paper = solve_paper_length_unit_reading(params, state, t_end=t_end)
    ratio = _periods(reference)["phi"] / _periods(paper)["phi"]
    factor = math.sqrt(1.0 + sum(unit.static_elongations))
    # Both are linear pendulums of length L_s and L up to O(amplitude^2) = 1e-4 shifts; measured
    # |ratio / factor - 1| = 1.4e-6, 1.8e-5, 1.0e-4.
    assert ratio == pytest.approx(factor, rel=5e-4)
    assert ratio > 1.04


@pytest.mark.parametrize("w", [0.3, 0.7, 1.0])
def test_same_numbers_read_in_the_natural_unit_swing_slower_by_sqrt_of_one_plus_s(w):
    # ERRATA item 5 in its own reading: the same numbers (lam, alpha_i, w) taken in the unit L
    # give the radius 1 + z1r + z2r + z1 + z2 instead of 1 + z1 + z2, so the swing is slower by
    # sqrt(1 + s). With the Fig. 6 springs s = 0.090, 0.476, 0.908 at w = 0.3, 0.7, 1.0: 4.4 %,
    # 21.5 % and 38.1 % longer, the 4-38 % of the claim.
    params = PendulumParams(lam=FIG6.lam, alpha1=FIG6.alpha1, alpha2=FIG6.alpha2, w=w)
    s = sum(params.static_elongations)
    state, t_end = PendulumState(0.0, 0.0, 0.01, 0.0), _swing_periods(params, 5)
    ls_reading = solve_pendulum_reference(params, state, t_end=t_end)
    l_reading = solve_chain_pendulum(params.chain, w, 1.0 + s, state, t_end=t_end * math.sqrt(1.0 + s), source="L reading")
    ratio = _periods(l_reading)["phi"] / _periods(ls_reading)["phi"]
    # Linear pendulums of lengths 1 + s and 1 up to O(amplitude^2) = 1e-4 shifts.
    assert ratio == pytest.approx(math.sqrt(1.0 + s), rel=5e-4)
    assert 1.04 < ratio < 1.39


# --- 4. limits -------------------------------------------------------------------------------

LINEAR = PendulumParams(lam=2.5, alpha1=0.0, alpha2=0.0, w=0.7)


def test_purely_radial_motion_of_linear_springs_is_harmonic_with_frequency_one():
    # phi = 0 stays 0, and at alpha = 0 X(F) = F: r'' = -(r - 1) exactly, at any amplitude.
    solution = solve_pendulum_reference(LINEAR, PendulumState(0.3, 0.1, 0.0, 0.0), t_end=20 * math.pi)
    # Measured 3.3e-16 relative (this test, printing it): DOP853's phase error at rtol 1e-12 and
    # the crossing interpolation are at round-off here; 1e-14 is 30x.
    assert crossing_period(solution, "z") == pytest.approx(2.0 * math.pi, rel=1e-14)


def _deviations(states, index, limit):
    deviations = []
    for state in states:
        solution = solve_pendulum_reference(LINEAR, state, t_end=_swing_periods(LINEAR, 10))
        deviations.append(2.0 * math.pi / _periods(solution)[index] - limit)
    return np.array(deviations)


def test_swing_frequency_tends_to_w_quadratically_in_amplitude():
    amplitudes = (0.04, 0.02, 0.01)
    deviations = _deviations([PendulumState(0.0, 0.0, a, 0.0) for a in amplitudes], "phi", LINEAR.w)
    # Halving the amplitude quarters the deviation (measured ratios 3.994, 3.998: the O(a^4)
    # term); deviation / a^2 was measured 0.118.
    np.testing.assert_allclose(deviations[:-1] / deviations[1:], 4.0, rtol=0.01)
    assert abs(deviations[-1]) < 2e-5


def test_longitudinal_frequency_tends_to_one_quadratically_in_swing_amplitude():
    # At alpha = 0 only the swing shifts Omega_z (the test above). A fixed small z0 keeps the
    # 2 w ripple of z (~phi0^2) proportional to the shift, so its bias on the crossings scales
    # with phi0^2 too; with z0 = phi0 it would scale as phi0 / (periods) and mask the phi0^2.
    amplitudes = (0.04, 0.02, 0.01)
    deviations = _deviations([PendulumState(0.05, 0.0, a, 0.0) for a in amplitudes], "z", 1.0)
    # Measured ratios 4.097, 4.024 (O(a^4) term); deviation / a^2 was measured -0.32.
    np.testing.assert_allclose(deviations[:-1] / deviations[1:], 4.0, rtol=0.04)
    assert abs(deviations[-1]) < 5e-5


# --- 5. physical units -----------------------------------------------------------------------


def test_si_integration_matches_the_dimensionless_reference():
    physical = PhysicalPendulumParams(m=0.3, k1=40.0, k2=90.0, Lambda1=3.0, Lambda2=5.0, L10=0.2, L20=0.35, g=9.81)
    params = physical.to_dimensionless()
    scales = physical.scales
    length, omega = scales.length, scales.omega

    def split(total):
        """(Z1, Z2) with k1 f1(Z1) = k2 f2(Z2), Z1 + Z2 = total: Brent on Z1, physical units."""

        def imbalance(z1):
            z2 = total - z1
            return physical.k1 * z1 * (1 + physical.Lambda1 * z1**2) - physical.k2 * z2 * (1 + physical.Lambda2 * z2**2)

        lo, hi = min(0.0, total), max(0.0, total)
        z1 = optimize.brentq(imbalance, lo, hi, xtol=1e-16, rtol=4 * np.finfo(float).eps) if hi > lo else 0.0
        return z1, total - z1

    def rhs(_t, y):
        radius, rate, phi, phi_rate = y
        _, z2 = split(radius - physical.L10 - physical.L20)
        spring2 = physical.k2 * z2 * (1 + physical.Lambda2 * z2**2)
        return [
            rate,
            radius * phi_rate**2 + physical.g * math.cos(phi) - spring2 / physical.m,
            phi_rate,
            -(2.0 * rate * phi_rate + physical.g * math.sin(phi)) / radius,
        ]

    state = FIG6_STATE
    t_end = _swing_periods(params, 3) / omega
    y0 = [length * (1 + state.z0), length * omega * state.v0, state.phi0, omega * state.omega0]
    scale = np.array([length, length * omega, 1.0, omega])
    si = integrate.solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-13 * scale, dense_output=True)
    assert si.success
    reference = solve_pendulum_reference(params, state, t_end=omega * t_end)
    t = np.linspace(0.0, t_end, 1001)
    radius, rate, phi, phi_rate = si.sol(t)
    ours = reference.evaluate(omega * t)
    z1r = physical.static_elongations[0]
    z1 = np.array([split(r - physical.L10 - physical.L20)[0] for r in radius])
    # Two DOP853 runs at rtol 1e-12 over 3 swings: measured 1.9e-12 (r), 1.3e-12 (z1), 1.3e-12
    # (v), 2.5e-12 (phi), 1.1e-12 (omega) (this test, printing the maxima); 3e-11 is 12x the largest.
    assert np.max(np.abs(radius / length - ours["r"])) <= 3e-11
    assert np.max(np.abs((z1 - z1r) / length - ours["z1"])) <= 3e-11
    assert np.max(np.abs(rate / (length * omega) - ours["v"])) <= 3e-11
    assert np.max(np.abs(phi - ours["phi"])) <= 3e-11
    assert np.max(np.abs(phi_rate / omega - ours["omega"])) <= 3e-11


@pytest.mark.parametrize(
    "alphas",
    [(FIG6.alpha1, FIG6.alpha2), (0.0, 0.8), (-0.05, 0.3)],
    ids=["fig6 (hardening)", "one linear spring", "one softening spring"],
)
def test_the_compiled_right_hand_side_is_the_python_one_bit_for_bit(alphas):
    # The fast path (harness.solvers.reference.pendulum_rhs) against its plain twin, in this
    # process: the same libm calls in the same order, so equal bits, not a tolerance. The
    # softening spring's states reach past its largest force too (NaN in both).
    from harness.solvers.reference.pendulum_rhs import compiled_rhs

    chain = SeriesChain.cubic(FIG6.chain.stiffnesses, alphas)
    plain, compiled = reduced_rhs(chain, FIG6.w, 1.0), compiled_rhs(chain, FIG6.w, 1.0)
    rng = np.random.default_rng(16)
    for _ in range(2000):
        y = np.array([FIG6.w**2 * (1.0 + rng.normal(0.0, 0.5)), *rng.normal(0.0, 0.5, 3)])
        expected, got = np.array(plain(0.0, y)), np.array(compiled(0.0, y))
        assert np.array_equal(expected, got, equal_nan=True), (y, expected, got)


def test_a_law_other_than_the_cubic_keeps_the_python_right_hand_side():
    from harness.core.laws import PolynomialSpring
    from harness.solvers.reference.pendulum_rhs import compiled_rhs

    chain = SeriesChain(FIG6.chain.stiffnesses, (CubicSpring(FIG6.alpha1), PolynomialSpring((0.0, 1.0, 0.0, FIG6.alpha2))))
    assert compiled_rhs(chain, FIG6.w, 1.0) is None


def test_the_dense_output_evaluated_at_once_is_scipys_bit_for_bit():
    # harness.solvers.reference.driver.DenseDop853 against the OdeSolution it is built from, in
    # this process: the same segment lookup and the same elementwise operations, so equal bits.
    # The times include the step times themselves (the lookup's ties), times before and after
    # the run (the first and last segment extrapolate), and more times than one pass takes.
    from scipy import integrate

    from harness.solvers.reference import driver

    rhs = reduced_rhs(FIG6.chain, FIG6.w, 1.0)
    result = integrate.solve_ivp(rhs, (0.0, 30.0), [FIG6.w**2 + 0.1, 0.0, 0.3, 0.0], method="DOP853", rtol=1e-10, dense_output=True)
    dense = driver.DenseDop853.of_scipy(result.sol, result.nfev)
    rng = np.random.default_rng(16)
    t = np.concatenate([result.sol.ts, [-0.5, 30.5], rng.uniform(0.0, 30.0, driver.DENSE_CHUNK + 1000)])
    assert np.array_equal(dense(t), result.sol(t))
    with pytest.raises(ValueError, match="t must be a float or 1-D"):
        dense(np.zeros((2, 2)))
