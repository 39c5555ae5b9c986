"""Small-amplitude asymptotics of the oscillator: the leading period error of the MSM's eq. (33), and
(33) corrected by it.

The relative period error of (33),

    e(b0) = (T_33(b0) - T_exact(b0)) / T_exact(b0) = C b0^4 + O(b0^6),

with T_exact the exact period of the motion started from the MSM's own initial state
(31)-(32) at psi0 = 0 (v0 = 0, z0 = z0(b0)), has the closed-form coefficient

    C = -3 [ alpha1^2 lam^5 (53 lam + 80) - 6 alpha1 alpha2 lam^3 (8 lam + 17) + alpha2^2 (32 lam + 5) ]
        / (256 (1 + lam)^2).

(33) is exact to O(b0^2): the b0^2 terms cancel (ERRATA item 3). C grows like
alpha1^2 lam^4 for large lam (fig2a: C = -1489; fig2b: C = -0.153, both < 0: (33) runs short).
Its sign is not fixed: the bracket is a quadratic form in (alpha1 lam^3, alpha2) that is
indefinite for some lam (at lam = 1: 133 alpha1^2 - 150 alpha1 alpha2 + 37 alpha2^2, so C > 0,
and (33) runs long, for 0.364 < alpha1 / alpha2 < 0.763, and C = 0 at the ends, where the
error is O(b0^6)).

Derivation (each step re-done in sympy by ``tests/test_period_coefficient.py``):

1. Effective restoring law. The springs carry the common force F: c_i z_i (1 + alpha_i z_i^2) = F
   with c_1 = (1 + lam)/lam, c_2 = 1 + lam (k_i / k_e). Inverting each law as a series,
   z_i = F/c_i - alpha_i (F/c_i)^3 + 3 alpha_i^2 (F/c_i)^5 + O(F^7), and summing
   (1/c_1 + 1/c_2 = 1):

       x = z_1 + z_2 = F - p F^3 + q F^5 + O(F^7),
       p = (alpha1 lam^3 + alpha2) / (1 + lam)^3,   q = 3 (alpha1^2 lam^5 + alpha2^2) / (1 + lam)^5.

   Inverting that, x'' = -F(x) with

       F(x) = x + e1 x^3 + e2 x^5 + O(x^7),   e1 = p,
       e2 = 3 p^2 - q = -3 lam (alpha1 lam^2 - alpha2)^2 / (1 + lam)^6.

2. Exact period at amplitude A (turning point x = A), from T = 4 int_0^A dx / sqrt(2 (V(A) - V(x)))
   with x = A sin(theta), or equally by Lindstedt-Poincare:

       omega^2 = 1 + (3/4) e1 A^2 + (5/8 e2 - 3/128 e1^2) A^4 + O(A^6),
       T_exact = 2 pi [1 - (3/8) e1 A^2 + (57/256 e1^2 - 5/16 e2) A^4] + O(A^6).

3. The amplitude is the MSM's initial displacement (31) at psi0 = 0:
   A = z0(b0) = (1 + lam) b0 - kappa b0^3 / 32, kappa = 23 alpha1 lam^3 - alpha2 (1 + 24 lam).

4. (33) is T_33 = 2 pi / Gamma, Gamma = 1 + g b0^2, g = 3 (alpha2 + alpha1 lam^3) / (8 (1 + lam)),
   so T_33 = 2 pi (1 - g b0^2 + g^2 b0^4) + O(b0^6). Since (3/8) e1 (1 + lam)^2 = g, the b0^2
   terms of T_33 / T_exact - 1 cancel and the b0^4 term is C.

Measured (tests/test_period_coefficient.py): e / (C b0^4) = 1 + k b0^2 + ... with k = -1.158
(fig2b springs), -72.5 (fig2a springs), +8.11 (lam = 1, alpha1 = 0.8, alpha2 = 1.4), which a
b0^6 expansion of the same steps (one order further; not in the tests) gives as -1.1583,
-72.557 and +8.1144. At the presets' own amplitudes C b0^4 overstates the error:
e / (C b0^4) = 0.765 at fig2b (b0 = 0.5) and 0.568 at fig2a (b0 = 0.1).

Corrected period (`improved_period`): T_improved = T_33 / (1 + C b0^4), i.e. (33) with the b0^4
term of the frequency, 2 pi / T_exact = Gamma (1 + C b0^4) + O(b0^6). Its relative error is
D b0^6 + O(b0^8), D = C k with the k above: measured e_improved / b0^6 -> 0.17719, 108004 and
0.24625 at the three springs above (C k = 0.17714, 108032, 0.24628), slopes 5.999, 5.997, 5.995
(``tests/test_oscillator_msm_study.py``). At the presets' amplitudes the correction overshoots,
as C b0^4 overstates e there: fig2b -0.731 % -> +0.227 %, fig2a -8.45 % -> +7.56 %
(``harness validate``, section "msm_validity_oscillator", measures where it gains).
"""

from __future__ import annotations

from harness.systems.oscillator.params import OscillatorParams


def restoring_law_coefficients(lam, alpha1, alpha2):
    """(e1, e2) of the effective law F(x) = x + e1 x^3 + e2 x^5 + O(x^7) of the chain (step 1).

    Plain arithmetic, so it takes floats, fractions or sympy symbols alike.
    """
    e1 = (alpha1 * lam**3 + alpha2) / (1 + lam) ** 3
    e2 = -3 * lam * (alpha1 * lam**2 - alpha2) ** 2 / (1 + lam) ** 6
    return e1, e2


def coefficient_formula(lam, alpha1, alpha2):
    """C(lam, alpha1, alpha2) of the module docstring.

    Plain arithmetic, so it takes floats, fractions or sympy symbols alike.
    """
    numerator = (
        alpha1**2 * lam**5 * (53 * lam + 80)
        - 6 * alpha1 * alpha2 * lam**3 * (8 * lam + 17)
        + alpha2**2 * (32 * lam + 5)
    )
    return -3 * numerator / (256 * (1 + lam) ** 2)


def period_error_coefficient(params: OscillatorParams) -> float:
    """C with (T_33 - T_exact) / T_exact = C b0^4 + O(b0^6), for the motion from (31)-(32) at psi0 = 0."""
    return float(coefficient_formula(params.lam, params.alpha1, params.alpha2))


def next_order_frequency_factor(params: OscillatorParams, b0: float) -> float:
    """1 + C b0^4: the exact frequency is Gamma (1 + C b0^4) + O(b0^6), Gamma that of (33).

    From e = T_33 / T_exact - 1 = C b0^4 + O(b0^6) (module docstring), 2 pi / T_exact =
    Gamma (1 + e) = Gamma (1 + C b0^4) + O(b0^6): the b0^4 term of the frequency that (33) omits,
    with the amplitude b0 read as in (31) at psi0 = 0.
    """
    return 1.0 + period_error_coefficient(params) * b0**4


def improved_period(params: OscillatorParams, b0: float, *, eq33_period: float) -> float:
    """T_improved = T_33 / (1 + C b0^4): (33) with its next-order frequency correction.

    Its relative error against the exact period of the motion from (31)-(32) at psi0 = 0 is

        T_improved / T_exact - 1 = (1 + e) / (1 + C b0^4) - 1 = (e - C b0^4) / (1 + C b0^4) = O(b0^6),

    (e - C b0^4 is the b0^6 term of e, measured in ``tests/test_oscillator_msm_study.py``). The
    correction changes sign with C; where C < 0 it lengthens (33), which runs short there.

    Parameters
    ----------
    params : OscillatorParams
    b0 : float
        The MSM amplitude (> 0).
    eq33_period : float
        T_33 at (params, b0), `harness.solvers.msm.oscillator.msm_period` (a layer above this one).

    Raises
    ------
    ValueError
        Where 1 + C b0^4 <= 0 (C < 0 and b0 >= |C|^(-1/4)): the truncated series has no
        meaning there, far outside the range where the b0^4 term is a correction.
    """
    factor = next_order_frequency_factor(params, b0)
    if not factor > 0.0:
        raise ValueError(
            f"1 + C b0^4 must be > 0 for the corrected period, got {factor!r} (C = "
            f"{period_error_coefficient(params):.6g}, b0 = {b0!r})"
        )
    return eq33_period / factor
