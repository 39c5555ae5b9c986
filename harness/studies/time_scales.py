"""Three time scales against two for the 1-DoF oscillator, by sympy (the paper's Conclusions).

The claim. Section 2.2, after (32): "Since the solutions of the equations of the order
epsilon^1 are equal to zero, only two time scales are required. It should be mentioned that the
approximate analytical solution (31) and (32) obtained using three time scales has the same
form, when only two time scales are adapted while solving this problem [15]." Section 4
(Conclusions): "It turned out that in the case of one dimensional oscillator the approximate
analytical solutions obtained using three time scales has the same form when only two time
scales are adapted while solving this problem. Hence, introducing the intermediate time scale
does no influence the quality of the received solution and application of only "slow" and
"fast" time scales are sufficient, in fact." The three scales are those of (11)-(12),
tau0 = tau, tau1 = eps tau, tau2 = eps^2 tau; the paper does not print the two-scale variant
(it cites [15]), so the two scales here are its "fast" and "slow" ones, tau0 and tau2: with
tau1 absent d/dtau = D0 + eps^2 D2 and d^2/dtau^2 = D0^2 + 2 eps^2 D0 D2 + O(eps^4).

The equation. The massless junction makes the body obey x'' + F(x) = 0 with the effective law
F(x) = x + c3 x^3 + c5 x^5 + O(x^7) (`harness.systems.derivation`, step 1), where
c3 = (alpha1 lam^3 + alpha2) / (1 + lam)^3 and c5 = -3 lam (alpha1 lam^2 - alpha2)^2 /
(1 + lam)^6 (`harness.systems.oscillator.asymptotics.restoring_law_coefficients`). The paper's
ordering (10), alpha_i = eps^2 alpha~_i with an O(1) amplitude, puts c3 at eps^2 and c5 at eps^4:

    x'' + x + eps^2 c3 x^3 + eps^4 c5 x^5 = 0                                   (`PAPER_TERMS`)

so to the paper's second order c5 does not enter, and the O(eps) equations (15)-(16) are
homogeneous, which is why T1 drops out. (Ordering c3 at eps^1 instead is a different problem,
where T1 carries the whole cubic correction; it is the negative control `FIRST_ORDER_CUBIC`.)

The method (`solve_multiple_scales`), for x'' + x + sum_terms eps^p c x^n = 0 and any set of
scales {0, ...} within 0 ... order: x = sum_m eps^m x_m(T0, T1, ...), d/dtau = sum_j eps^j D_j
over the scales present, so the eps^n equation is

    D0^2 x_n + x_n = R_n = - sum_{j + k + m = n, m < n} D_j D_k x_m - [eps^n] sum c eps^p x^n.

x0 = A E + conj, E = exp(i T0), with A a complex amplitude of the slow times; every x_m is a
Laurent polynomial in E. The secular condition [E^1] R_n = 0 fixes D_n A (a placeholder until
then, linear in R_n), and the slow derivatives of a solved expression follow by the chain rule,
D_j f(A, conj A) = f_A D_j A + f_conjA D_j conj A, since the solved rates are autonomous. When
scale n is absent D_n = 0 and the condition cannot be imposed: what is left of [E^1] R_n is kept
as the solution's secular residue (non-zero means the expansion is not uniformly valid). The
particular solution is x_n = sum_{k != +-1} r_k E^k / (1 - k^2), with no free first harmonic
(the paper's z11 = z21 = 0 at order eps): so b below is the first-harmonic amplitude of x.
With A = (b / 2) exp(i psi) the rates give db/dT_j = 0 and dpsi/dT_j = omega_j(b), hence
Omega = 1 + sum_j eps^j omega_j and x = sum_k h_k(eps, b) cos(k theta), theta = Omega tau + psi0.

"Same form", precisely (`compare_time_scales`): the two solutions have

(a) the same total amplitude equation dA/dtau = sum_j eps^j D_j A, as a polynomial identity in
    eps, A, conj A; in the three-scale solution D1 A = 0 identically, so A depends on T2 only;
(b) the same frequency Omega(eps, b), as a polynomial identity;
(c) the same waveform: every cos(k theta) coefficient h_k(eps, b) equal, as a polynomial
    identity, to the order derived;
(d) no secular residue in either.

All four are exact symbolic checks (`sympy.expand` of the difference is 0). The numerical cross-
check of Omega against the Lindstedt-Poincare frequency of `harness.systems.derivation.derive`
and against the exact period, at two amplitudes, is `frequency_cross_check`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence

import sympy as sp

from harness.core.errors import OptionError, ParameterError
from harness.core.springs import series_stiffnesses
from harness.systems.derivation import THETA, Z, Amplitude, Measure, derive
from harness.systems.oscillator import exact
from harness.systems.oscillator.asymptotics import restoring_law_coefficients
from harness.systems.two_springs import TwoCubicSprings

#: The small parameter, the first-harmonic amplitude b of x and the effective-law coefficients.
EPS = sp.Symbol("epsilon", positive=True)
B = sp.Symbol("b", positive=True)
C3, C5 = sp.symbols("c3 c5", real=True)
#: The complex amplitude and its conjugate, independent symbols; E = exp(i T0).
AMP, AMP_BAR = sp.symbols("A Abar")
_E = sp.Symbol("E")
#: exp(i theta) with theta = Omega tau + psi0, for reading the waveform off.
_W = sp.Symbol("W")
#: The two scales of the paper's claim (fast tau0, slow tau2) and the three of (11)-(12).
TWO_SCALES = (0, 2)
THREE_SCALES = (0, 1, 2)


def _require_integer(name: str, value: object, minimum: int, error: type[ValueError]) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise error(f"{name} must be an integer >= {minimum}, got {value!r}")


@dataclasses.dataclass(frozen=True)
class Term:
    """One nonlinear term eps^order * coefficient * x^power of x'' + x + ... = 0."""

    power: int
    order: int
    coefficient: sp.Expr

    def __post_init__(self) -> None:
        _require_integer("term power", self.power, 1, ParameterError)
        _require_integer("term order", self.order, 1, ParameterError)
        if not isinstance(self.coefficient, sp.Expr):
            raise ParameterError(f"term coefficient must be a sympy expression, got {self.coefficient!r}")


#: The paper's ordering (10): x'' + x + eps^2 c3 x^3 + eps^4 c5 x^5 = 0.
PAPER_TERMS = (Term(3, 2, C3), Term(5, 4, C5))
#: The negative control: the cubic at first order, x'' + x + eps c3 x^3 + eps^2 c5 x^5 = 0.
FIRST_ORDER_CUBIC = (Term(3, 1, C3), Term(5, 2, C5))


@dataclasses.dataclass(frozen=True)
class MultipleScalesSolution:
    """The multiple-scales solution of x'' + x + sum eps^p c x^n = 0 to eps^order.

    Attributes
    ----------
    scales : tuple of int
        The time scales T_j = eps^j tau used, 0 first.
    order : int
        The highest power of eps kept.
    rates : tuple of sympy.Expr
        D_j A for j = 1 ... order, in `AMP`, `AMP_BAR` (0 for an absent scale).
    secular_residues : tuple of sympy.Expr
        For each order 1 ... order, the [E^1] part of R_n left after the secular condition: 0
        unless scale n is absent and the resonant forcing is not zero.
    frequency : sympy.Expr
        Omega(eps, b) = 1 + sum_j eps^j omega_j(b).
    harmonics : tuple of sympy.Expr
        h_k(eps, b), k = 0 ... K: x = sum_k h_k cos(k theta), theta = Omega tau + psi0.
    """

    scales: tuple[int, ...]
    order: int
    rates: tuple[sp.Expr, ...]
    secular_residues: tuple[sp.Expr, ...]
    frequency: sp.Expr
    harmonics: tuple[sp.Expr, ...]

    @property
    def amplitude_equation(self) -> sp.Expr:
        """dA/dtau = sum_j eps^j D_j A, to eps^order."""
        return sp.expand(sum((EPS ** (j + 1) * rate for j, rate in enumerate(self.rates)), sp.Integer(0)))

    @property
    def waveform(self) -> sp.Expr:
        """x as a function of `harness.systems.derivation.THETA`."""
        return sum((h * sp.cos(k * THETA) for k, h in enumerate(self.harmonics)), sp.Integer(0))

    def as_json(self) -> dict:
        """The solution as text (sympy's printing), for report.json."""
        return {
            "scales": list(self.scales),
            "order": self.order,
            "rates": [str(r) for r in self.rates],
            "secular_residues": [str(r) for r in self.secular_residues],
            "frequency": str(self.frequency),
            "harmonics": [str(h) for h in self.harmonics],
        }


@dataclasses.dataclass(frozen=True)
class TimeScalesComparison:
    """The two-scale and the three-scale solutions and whether they have the same form.

    Attributes
    ----------
    two, three : MultipleScalesSolution
    t1_drops_out : bool
        D1 A = 0 identically in the three-scale solution: A depends on T2 only.
    same_amplitude_equation, same_frequency, same_waveform, no_secular_residue : bool
        (a)-(d) of the module docstring.
    same_form : bool
        All of the above.
    statement : str
        One line for a claims table.
    """

    two: MultipleScalesSolution
    three: MultipleScalesSolution
    t1_drops_out: bool
    same_amplitude_equation: bool
    same_frequency: bool
    same_waveform: bool
    no_secular_residue: bool
    same_form: bool
    statement: str

    def as_json(self) -> dict:
        """The comparison as text and booleans, for report.json."""
        return {
            "two": self.two.as_json(),
            "three": self.three.as_json(),
            **{
                name: getattr(self, name)
                for name in (
                    "t1_drops_out",
                    "same_amplitude_equation",
                    "same_frequency",
                    "same_waveform",
                    "no_secular_residue",
                    "same_form",
                    "statement",
                )
            },
        }


@dataclasses.dataclass(frozen=True)
class FrequencyCrossCheck:
    """The three-scale frequency of the paper's springs against two references, at two amplitudes.

    Attributes
    ----------
    amplitudes : tuple of float
        First-harmonic amplitudes b of the body, larger first.
    msm : tuple of float
        Omega(b) of the three-scale solution (eps = 1, c3 of the springs).
    lindstedt : tuple of float
        omega(b) of ``derive(order=4)`` with b the body's first harmonic: it carries the b^4
        term that Omega leaves out, so msm - lindstedt is exactly -Omega_4 b^4.
    exact : tuple of float
        2 pi / T of the exact period (`harness.systems.oscillator.exact.period`) through the
        turning point x_max = sum_k h_k(b) of the three-scale waveform (error O(b^5) in x_max,
        O(b^6) in the frequency).
    lindstedt_ratio, exact_ratio : float
        The ratio of the errors msm - reference at the two amplitudes.
    expected_ratio : float
        (b0 / b1)^4: Omega is exact to O(eps^3) and odd orders vanish, so its error is O(b^4).
    """

    amplitudes: tuple[float, float]
    msm: tuple[float, float]
    lindstedt: tuple[float, float]
    exact: tuple[float, float]
    lindstedt_ratio: float
    exact_ratio: float
    expected_ratio: float


def _check_scales(scales: Sequence[int], order: int) -> tuple[int, ...]:
    _require_integer("order", order, 1, OptionError)
    checked = tuple(scales)
    if (
        not checked
        or checked[0] != 0
        or any(isinstance(j, bool) or not isinstance(j, int) for j in checked)
        or list(checked) != sorted(set(checked))
        or checked[-1] > order
    ):
        raise OptionError(f"scales must be increasing integers from 0 to at most order {order}, got {scales!r}")
    return checked


def _coefficient(expression: sp.Expr, k: int, variable: sp.Symbol = _E) -> sp.Expr:
    """The variable^k coefficient of a Laurent polynomial in variable."""
    return sp.expand(expression * variable ** (-k)).coeff(variable, 0)


def _harmonics_of(expression: sp.Expr, variable: sp.Symbol = _E) -> dict[int, sp.Expr]:
    """{k: variable^k coefficient} of a Laurent polynomial in variable."""
    expanded = sp.expand(expression)
    powers = {term.as_coeff_exponent(variable)[1] for term in sp.Add.make_args(expanded)}
    return {int(k): _coefficient(expanded, int(k), variable) for k in powers}


def solve_multiple_scales(
    terms: Sequence[Term] = PAPER_TERMS, *, scales: Sequence[int] = THREE_SCALES, order: int = 2
) -> MultipleScalesSolution:
    """The multiple-scales solution of x'' + x + sum_terms eps^p c x^n = 0 (module docstring).

    Parameters
    ----------
    terms : tuple of Term
        The nonlinear terms; default the paper's ordering, `PAPER_TERMS`.
    scales : tuple of int
        The time scales T_j = eps^j tau, increasing from 0, none above ``order``.
    order : int
        >= 1: the highest power of eps kept.

    Returns
    -------
    MultipleScalesSolution
    """
    return _solve(_check_terms(terms), _check_scales(scales, order), order)


def _check_terms(terms: Sequence[Term]) -> tuple[Term, ...]:
    checked = tuple(terms)
    if not all(isinstance(t, Term) for t in checked):
        raise ParameterError(f"terms must be Term instances, got {terms!r}")
    return checked


@functools.cache
def _solve(terms: tuple[Term, ...], scales: tuple[int, ...], order: int) -> MultipleScalesSolution:
    rate_symbol, rate_bar_symbol = sp.symbols("P Pbar")  # D_n A, D_n conj A while unknown
    rates: dict[int, tuple[sp.Expr, sp.Expr]] = {j: (sp.Integer(0), sp.Integer(0)) for j in range(1, order + 1)}

    def derivative(j: int, f: sp.Expr) -> sp.Expr:
        if j == 0:
            return sp.expand(sp.I * _E * sp.diff(f, _E))
        rate, rate_bar = rates[j]
        return sp.expand(sp.diff(f, AMP) * rate + sp.diff(f, AMP_BAR) * rate_bar)

    x = [AMP * _E + AMP_BAR / _E]
    residues = []
    for n in range(1, order + 1):
        if n in scales:
            rates[n] = (rate_symbol, rate_bar_symbol)
        # The operator part: every D_j D_k x_m with j + k + m = n, m < n, over the scales present.
        operator = sp.Integer(0)
        for m in range(n):
            for j in scales:
                for k in scales:
                    if j + k + m == n:
                        operator += derivative(j, derivative(k, x[m]))
        series = sum((EPS**m * x_m for m, x_m in enumerate(x)), sp.Integer(0))
        nonlinear = sum((t.coefficient * EPS**t.order * series**t.power for t in terms if t.order <= n), sp.Integer(0))
        forcing = sp.expand(-operator - sp.expand(nonlinear).coeff(EPS, n))
        if n in scales:
            solved = sp.solve([_coefficient(forcing, 1), _coefficient(forcing, -1)], [rate_symbol, rate_bar_symbol])
            rates[n] = (sp.expand(solved[rate_symbol]), sp.expand(solved[rate_bar_symbol]))
            forcing = sp.expand(forcing.xreplace({rate_symbol: rates[n][0], rate_bar_symbol: rates[n][1]}))
        residues.append(_coefficient(forcing, 1))
        x.append(sum((r * _E**k / (1 - k**2) for k, r in _harmonics_of(forcing).items() if abs(k) != 1), sp.Integer(0)))

    # A = (b / 2) exp(i psi): D_j A / A = i omega_j(b), and E exp(i psi) = exp(i theta) = W.
    polar = {AMP: B / 2 * _W / _E, AMP_BAR: B / 2 * _E / _W}
    omegas = []
    for j in range(1, order + 1):
        omega = sp.expand(sp.cancel(rates[j][0] / (sp.I * AMP)).xreplace(polar))
        if omega.has(_E, _W, sp.I):
            raise ArithmeticError(f"D_{j} A / (i A) must be a real function of |A|, got {omega}")
        omegas.append(omega)
    frequency = sp.expand(1 + sum((EPS ** (j + 1) * w for j, w in enumerate(omegas)), sp.Integer(0)))
    body = sp.expand(sum((EPS**m * x_m for m, x_m in enumerate(x)), sp.Integer(0)).xreplace(polar))
    if body.has(_E):
        raise ArithmeticError(f"x must depend on T0 and psi through theta only, got {body}")
    parts = _harmonics_of(body, _W)
    if any(sp.expand(parts[k] - parts.get(-k, 0)) != 0 for k in parts):
        raise ArithmeticError(f"x must be even in theta, got {body}")
    harmonics = (parts.get(0, sp.Integer(0)), *(2 * parts.get(k, 0) for k in range(1, max(parts) + 1)))
    return MultipleScalesSolution(
        scales=scales,
        order=order,
        rates=tuple(rates[j][0] for j in range(1, order + 1)),
        secular_residues=tuple(residues),
        frequency=frequency,
        harmonics=tuple(sp.expand(h) for h in harmonics),
    )


def _identical(a: sp.Expr, b: sp.Expr) -> bool:
    # Both sides are polynomials in eps, b, A, conj A with rational-function coefficients.
    return sp.expand(a - b) == 0


def compare_time_scales(
    terms: Sequence[Term] = PAPER_TERMS, *, two: Sequence[int] = TWO_SCALES, order: int = 2
) -> TimeScalesComparison:
    """The paper's claim, checked: does the ``two``-scale solution have the form of the three-scale one?

    Parameters
    ----------
    terms : tuple of Term
        The nonlinear terms; default the paper's ordering, `PAPER_TERMS`.
    two : tuple of int
        The reduced set of scales; default the paper's fast and slow ones, (0, 2).
    order : int
        >= 2: the highest power of eps kept (T1 can first make a difference at eps^2).

    Returns
    -------
    TimeScalesComparison
        "Same form" is (a)-(d) of the module docstring; each is a polynomial identity.
    """
    _require_integer("order", order, 2, OptionError)
    return _compare(_check_terms(terms), _check_scales(two, order), order)


@functools.cache
def _compare(terms: tuple[Term, ...], two: tuple[int, ...], order: int) -> TimeScalesComparison:
    reduced = _solve(terms, two, order)
    full = _solve(terms, tuple(range(order + 1)), order)
    t1_drops_out = full.rates[0] == 0
    same_amplitude = _identical(reduced.amplitude_equation, full.amplitude_equation)
    same_frequency = _identical(reduced.frequency, full.frequency)
    count = max(len(reduced.harmonics), len(full.harmonics))
    padded = [h + (sp.Integer(0),) * (count - len(h)) for h in (reduced.harmonics, full.harmonics)]
    same_waveform = all(_identical(a, b) for a, b in zip(*padded, strict=True))
    no_residue = all(r == 0 for r in reduced.secular_residues + full.secular_residues)
    checks = {
        "dA/dT1 = 0": t1_drops_out,
        "amplitude equation": same_amplitude,
        "frequency": same_frequency,
        "waveform": same_waveform,
        "no secular residue": no_residue,
    }
    same_form = all(checks.values())
    if same_form:
        statement = (
            f"to eps^{order}, scales {reduced.scales} and {full.scales} give identical amplitude equations, "
            f"frequency Omega = {full.frequency} and waveform; dA/dT1 = 0"
        )
    else:
        failed = ", ".join(name for name, ok in checks.items() if not ok)
        statement = f"to eps^{order}, scales {reduced.scales} and {full.scales} differ in: {failed}"
    return TimeScalesComparison(
        two=reduced,
        three=full,
        t1_drops_out=t1_drops_out,
        same_amplitude_equation=same_amplitude,
        same_frequency=same_frequency,
        same_waveform=same_waveform,
        no_secular_residue=no_residue,
        same_form=same_form,
        statement=statement,
    )


def frequency_cross_check(
    params: TwoCubicSprings, *, amplitudes: tuple[float, float] = (0.1, 0.05)
) -> FrequencyCrossCheck:
    """The three-scale Omega of the paper's springs against ``derive`` and the exact period.

    Parameters
    ----------
    params : TwoCubicSprings
        lam, alpha1, alpha2 of (5)-(6) (e.g. an `OscillatorParams`).
    amplitudes : tuple of float
        Two first-harmonic amplitudes of the body, 0 < b1 < b0.

    Returns
    -------
    FrequencyCrossCheck
    """
    b0, b1 = (float(a) for a in amplitudes)
    if not 0 < b1 < b0:
        raise ParameterError(f"amplitudes must be (b0, b1) with 0 < b1 < b0, got {amplitudes!r}")
    c3, c5 = restoring_law_coefficients(params.lam, params.alpha1, params.alpha2)
    solution = solve_multiple_scales(PAPER_TERMS, scales=THREE_SCALES, order=2)
    values = {EPS: 1, C3: c3, C5: c5}
    omega = sp.lambdify(B, solution.frequency.subs(values), "math")
    turning = sp.lambdify(B, sum(solution.harmonics, sp.Integer(0)).subs(values), "math")
    laws = (Z * (1 + params.alpha1 * Z**2), Z * (1 + params.alpha2 * Z**2))
    lindstedt = derive(
        laws, series_stiffnesses(params.lam), order=4, amplitude=Amplitude("x", Measure.FIRST_HARMONIC)
    )
    chain = params.chain
    msm = (omega(b0), omega(b1))
    reference = (lindstedt.angular_frequency(b0), lindstedt.angular_frequency(b1))
    exact_frequency = tuple(
        2 * math.pi / exact.period(chain, exact.turning_point(chain, x0=turning(b), v0=0.0)) for b in (b0, b1)
    )

    def ratio(values: tuple[float, float]) -> float:
        return (msm[0] - values[0]) / (msm[1] - values[1])

    return FrequencyCrossCheck(
        amplitudes=(b0, b1),
        msm=msm,
        lindstedt=reference,
        exact=exact_frequency,
        lindstedt_ratio=ratio(reference),
        exact_ratio=ratio(exact_frequency),
        expected_ratio=(b0 / b1) ** 4,
    )
