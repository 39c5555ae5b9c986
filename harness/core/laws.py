"""Spring laws beyond the paper's cubic: linear, polynomial, and user laws given as Python functions.

Every law satisfies `harness.core.springs.SpringLaw` (dimensionless f(z), f(0) = 0, f'(0) > 0);
the cubic law of the paper is `harness.core.springs.CubicSpring`. A law is used only where it is
strictly increasing, on ``monotone_range()``, the interval around 0 where f' > 0:

* `LinearSpring`: f = z, on the whole line.
* `PolynomialSpring`: f = sum_k a_k z^k with a_0 = 0 and a_1 > 0 (odd or full). The stiffness c_i
  of the chain multiplies the law, so with a_1 = 1 (the presets' normalisation, as for the cubic
  law) c_i is the spring's stiffness at rest; a_1 != 1 scales it. The range ends at the real roots
  of f' nearest 0; potential and divided differences are closed-form polynomials.
* `FunctionSpring`: f and f' as Python functions that numba can compile, from an import path
  (``"module:function"``, `FunctionSpring.from_import_path`) or from an expression in z, read
  by a whitelisted walk (`harness.core.expression`) and differentiated by sympy
  (`FunctionSpring.from_expression`). A user's slope must be the derivative of its force
  (checked against a central difference). The range is found by a
  scan up to ``search_bound`` (`FunctionSpring.monotone_range`).

Laws without a closed-form inverse invert by `monotone_inverse`, a bracketed Newton iteration
inside the monotone range. Divided differences of a user law are integrals over the segment,
P[a, b] = int_0^1 f(b + s (a - b)) ds and f[a, b] = int_0^1 f'(b + s (a - b)) ds, so no
difference of nearly equal values is formed; they are taken by adaptive Gauss-Kronrod (scipy's
``quad``) to the round-off of the largest |f| on the segment. A fixed Gauss-Legendre rule was
measured too weak for laws with a feature much narrower than the segment: 64 nodes missed
int_0^1 tanh(-20 + 50 s) ds by 2e-4 relative and a FENE law near its pole by 1e-5.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import math
import warnings
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy import integrate

from harness.core.errors import ParameterError
from harness.core.springs import force_range

if TYPE_CHECKING:
    import sympy

#: The scan of a user law's monotone range: from the search bound down 40 octaves (to 1e-12 of
#: it), 8 points per octave, then bisection to the first point where f stops increasing.
SCAN_OCTAVES = 40
SCAN_STEPS_PER_OCTAVE = 8
#: Default search bound of a user law's monotone range, in the length unit: the paper's runs
#: stay below amplitudes of 1e3.
DEFAULT_SEARCH_BOUND = 1e3

_EPS = float(np.finfo(float).eps)


def monotone_inverse(force: Callable[[float], float], slope: Callable[[float], float], target: float, lo: float, hi: float) -> float:
    """The z in [lo, hi] with force(z) = target, for force increasing on [lo, hi] (ends finite or not).

    Newton from the linear guess target / slope(0), bisecting where Newton would leave the
    bracket, which shrinks every step; an infinite end is first replaced by doubling. Stops
    when the step or the bracket is a few ulp of z: z is then as exact as the law's round-off
    allows. Callers keep ``target`` inside the law's force range.
    """
    if target == 0.0:
        return 0.0
    if target > 0.0:
        lo = 0.0
    else:
        hi = 0.0
    guess = target / slope(0.0)
    if math.isinf(hi):
        hi = max(guess, _EPS)
        while force(hi) < target:
            hi *= 2.0
    if math.isinf(lo):
        lo = min(guess, -_EPS)
        while force(lo) > target:
            lo *= 2.0
    z = guess if lo < guess < hi else 0.5 * (lo + hi)
    # Bisection alone halves the bracket: 2200 halvings span every float64 exponent.
    for _ in range(2200):
        residual = force(z) - target
        if residual == 0.0:
            return z
        if residual > 0.0:
            hi = z
        else:
            lo = z
        candidate = z - residual / slope(z)
        if not lo < candidate < hi:  # also catches NaN
            candidate = 0.5 * (lo + hi)
        if abs(candidate - z) <= 2.0 * math.ulp(z) or hi - lo <= 4.0 * math.ulp(max(abs(lo), abs(hi))):
            return candidate
        z = candidate
    raise RuntimeError(f"inverse law did not converge for f = {target!r}")


class _InvertedLaw:
    """The inverse law by `monotone_inverse`, for laws with ``force``, ``slope`` and ``monotone_range``."""

    def elongation(self, f):
        """The inverse law z(f); NaN outside the forces of the monotone range."""
        if isinstance(f, (float, int)):
            return self._invert(float(f))
        return np.frompyfunc(self._invert, 1, 1)(np.asarray(f, dtype=float)).astype(float)

    @functools.cached_property
    def _force_range(self) -> tuple[float, float]:
        return force_range(self)

    def _invert(self, target: float) -> float:
        lo, hi = self.monotone_range()
        f_lo, f_hi = self._force_range
        if not f_lo <= target <= f_hi:
            return math.nan
        if target == f_hi:
            return hi
        if target == f_lo:
            return lo
        return monotone_inverse(self.force, self.slope, target, lo, hi)


def _ones_like(z):
    return np.ones_like(z, dtype=float) if isinstance(z, np.ndarray) else 1.0


@dataclasses.dataclass(frozen=True)
class LinearSpring:
    """f(z) = z: Hooke's law (the cubic law at alpha = 0, reproduced operation by operation)."""

    def force(self, z):
        return z * 1.0

    def slope(self, z):
        return _ones_like(z)

    def curvature(self, z):
        return 0.0 * _ones_like(z)

    def potential(self, z):
        return 0.5 * (z * z)

    def elongation(self, f):
        return f * 1.0

    def force_divided_difference(self, a, b):
        return _ones_like(a * b)

    def potential_divided_difference(self, a, b):
        return 0.5 * (a + b)

    def monotone_range(self) -> tuple[float, float]:
        return (-math.inf, math.inf)

    def is_odd(self) -> bool:
        return True

    def polynomial_coefficients(self) -> tuple[float, ...]:
        return (0.0, 1.0)

    def describe(self) -> str:
        return "linear"


def _horner(coefficients: Sequence[float], z):
    result = coefficients[-1] * _ones_like(z)
    for a in coefficients[-2::-1]:
        result = result * z + a
    return result


def _complete_homogeneous_sums(coefficients: Sequence[float], a, b):
    """sum_m coefficients[m] h_m(a, b), h_m = sum_{j=0}^m a^j b^(m-j) = (a^(m+1) - b^(m+1))/(a - b)."""
    h = _ones_like(a * b)
    power = h
    total = coefficients[0] * h
    for c in coefficients[1:]:
        power = power * b
        h = a * h + power
        total = total + c * h
    return total


@dataclasses.dataclass(frozen=True)
class PolynomialSpring(_InvertedLaw):
    """f(z) = sum_k a_k z^k, a_0 = 0, a_1 > 0 (module docstring for the normalisation).

    Attributes
    ----------
    coefficients : tuple of float
        (a_0, a_1, ..., a_d), d >= 1; e.g. (0, 1, 0, alpha) is `CubicSpring(alpha)`.
    """

    coefficients: tuple[float, ...]

    def __post_init__(self) -> None:
        try:
            coefficients = tuple(float(a) for a in self.coefficients)
        except (TypeError, ValueError):
            raise ParameterError(f"polynomial coefficients must be real numbers, got {self.coefficients!r}") from None
        if len(coefficients) < 2 or not all(math.isfinite(a) for a in coefficients):
            raise ParameterError(f"polynomial coefficients must be at least (a_0, a_1), all finite, got {self.coefficients!r}")
        if coefficients[0] != 0.0:
            raise ParameterError(f"polynomial coefficient a_0 must be 0 (f(0) = 0), got {coefficients[0]!r}")
        object.__setattr__(self, "coefficients", coefficients)
        if not coefficients[1] > 0.0:
            increasing = ", ".join(f"({lo:.6g}, {hi:.6g})" for lo, hi in self._increasing_intervals()) or "nowhere"
            raise ParameterError(
                f"spring law {self.describe()} must be strictly increasing at z = 0 (a_1 = f'(0) > 0), "
                f"got f'(0) = {coefficients[1]!r}; f' > 0 only on {increasing}"
            )

    @functools.cached_property
    def _derivatives(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        a = self.coefficients
        slope = tuple(k * a[k] for k in range(1, len(a)))
        return slope, tuple(k * slope[k] for k in range(1, len(slope))) or (0.0,)

    def force(self, z):
        return _horner(self.coefficients, z)

    def slope(self, z):
        return _horner(self._derivatives[0], z)

    def curvature(self, z):
        return _horner(self._derivatives[1], z)

    def potential(self, z):
        return _horner((0.0, *(a / (k + 1) for k, a in enumerate(self.coefficients))), z)

    def force_divided_difference(self, a, b):
        """sum_k a_k h_(k-1)(a, b): no cancellation where a and b have one sign."""
        return _complete_homogeneous_sums(self.coefficients[1:], a, b)

    def potential_divided_difference(self, a, b):
        """sum_k a_k/(k+1) h_k(a, b)."""
        return _complete_homogeneous_sums([a_k / (k + 1) for k, a_k in enumerate(self.coefficients)], a, b)

    def _real_slope_roots(self) -> list[float]:
        """Real roots of f', each polished by Newton (complex pairs within 1e-7 count as real: double roots)."""
        slope, curvature = self._derivatives
        roots = []
        for root in np.polynomial.polynomial.polyroots(slope) if len(slope) > 1 else ():
            if abs(root.imag) > 1e-7 * max(1.0, abs(root.real)):
                continue
            z = float(root.real)
            for _ in range(50):
                dz = _horner(slope, z) / _horner(curvature, z) if _horner(curvature, z) != 0.0 else 0.0
                if not math.isfinite(dz) or abs(dz) <= 2.0 * math.ulp(z):
                    break
                z -= dz
            roots.append(z)
        return sorted(roots)

    def _increasing_intervals(self) -> list[tuple[float, float]]:
        """The intervals between consecutive real roots of f' on which f' > 0."""
        ends = [-math.inf, *self._real_slope_roots(), math.inf]
        intervals = []
        for lo, hi in zip(ends[:-1], ends[1:]):
            if math.isinf(lo) and math.isinf(hi):
                inside = 0.0
            elif math.isinf(lo):
                inside = hi - max(1.0, abs(hi))
            elif math.isinf(hi):
                inside = lo + max(1.0, abs(lo))
            else:
                inside = 0.5 * (lo + hi)
            if _horner(self._derivatives[0], inside) > 0.0:
                intervals.append((lo, hi))
        return intervals

    @functools.cached_property
    def _monotone_range(self) -> tuple[float, float]:
        roots = self._real_slope_roots()
        return (max((r for r in roots if r < 0.0), default=-math.inf), min((r for r in roots if r > 0.0), default=math.inf))

    def monotone_range(self) -> tuple[float, float]:
        """Between the real roots of f' nearest 0 (f' > 0 at 0)."""
        return self._monotone_range

    def is_odd(self) -> bool:
        return all(a == 0.0 for a in self.coefficients[::2])

    def polynomial_coefficients(self) -> tuple[float, ...]:
        return self.coefficients

    def describe(self) -> str:
        return f"polynomial({', '.join(f'{a:g}' for a in self.coefficients)})"


def _quad_mean(function: Callable[[float], float], a: float, b: float, scale: float) -> float:
    """int_0^1 function(b + s (a - b)) ds to the round-off of ``scale`` (the largest |function|)."""
    with warnings.catch_warnings():
        # A round-off warning means the sum is already at the tolerance's floor.
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        value, _ = integrate.quad(
            lambda s: function(b + s * (a - b)), 0.0, 1.0, epsabs=4.0 * _EPS * scale, epsrel=1e-14, limit=200
        )
    return value


def _elementwise(method):
    """Apply a scalar method of two scalars elementwise to arrays."""

    @functools.wraps(method)
    def wrapper(self, a, b):
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            return np.frompyfunc(lambda x, y: method(self, float(x), float(y)), 2, 1)(a, b).astype(float)
        return method(self, float(a), float(b))

    return wrapper


def _load(path: str) -> Callable[[float], float]:
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise ParameterError(f"a spring law function must be given as 'module:function', got {path!r}")
    try:
        function = getattr(importlib.import_module(module_name), attribute)
    except (ImportError, AttributeError) as error:
        raise ParameterError(f"a spring law function must be an importable 'module:function', got {path!r} ({error})") from None
    if not callable(function):
        raise ParameterError(f"a spring law function must be callable, got {path!r} = {function!r}")
    return function


#: Sympy functions whose appearance in a law or its first two derivatives means that it is not
#: smooth at 0 (``sqrt(z**2)`` is ``Abs(z)`` for real z; its derivatives bring sign and DiracDelta).
_NOT_SMOOTH = ("Abs", "sign", "Piecewise", "DiracDelta", "Heaviside")


@functools.lru_cache(maxsize=64)
def parse_law(expression: str, variable: str = "z") -> sympy.Expr:
    """The sympy form of a law's text, in a real symbol named ``variable``.

    The text is read by the whitelisted walker `harness.core.expression.parse` (numbers, the
    variable, pi, E, ``+ - * / **`` and smooth functions), never evaluated as Python.
    """
    import sympy

    from harness.core import expression as formulas

    grammar = formulas.Grammar({variable: sympy.Symbol(variable, real=True)}, constants=formulas.CONSTANTS)
    return formulas.parse(expression, grammar, what=f"spring law expression in {variable}", field="springs")


@functools.lru_cache(maxsize=64)
def _lambdified(expression: str, variable: str) -> tuple[Callable, Callable, Callable]:
    """(f, f', f'') of ``expression`` in ``variable`` (`parse_law`), derived by sympy once per expression."""
    import sympy

    z = sympy.Symbol(variable, real=True)
    law = parse_law(expression, variable)
    derivatives = [law, sympy.diff(law, z), sympy.diff(law, z, 2)]
    for derivative in derivatives:
        found = sorted({type(a).__name__ for a in derivative.atoms(*(getattr(sympy, n) for n in _NOT_SMOOTH))})
        if found:
            raise ParameterError(
                f"spring law {expression!r} must be smooth at 0 (no {', '.join(_NOT_SMOOTH)} in it or its "
                f"derivatives), got {', '.join(found)} in {sympy.sstr(derivative)}",
                field="springs",
            )
        if derivative.has(sympy.I):
            raise ParameterError(f"spring law {expression!r} must be real, got {sympy.sstr(derivative)}", field="springs")
    return tuple(sympy.lambdify(z, d, modules="math") for d in derivatives)


def _evaluate(function: Callable[[float], float], z: float, *, law: str, role: str) -> float:
    """function(z) as a float, for the ``role`` ("force", "slope", ...) function of spring law ``law``.

    ArithmeticError and ValueError (a pole, a domain error) propagate. Any other exception of
    the user's function, or a value that is not a real number, is a `ParameterError` naming the
    law, the function and what went wrong.
    """
    try:
        value = function(z)
    except (ArithmeticError, ValueError):
        raise
    except Exception as error:  # noqa: BLE001 - the user's code: any failure is the user's to fix
        raise ParameterError(
            f"spring law {law}: its {role} function {_name_of(function)} raised {type(error).__name__}: {error} "
            f"(at z = {z!r})",
            field="springs",
        ) from None
    if isinstance(value, (complex, np.complexfloating)):
        raise ParameterError(f"spring law {law} must be real, got {role} {value!r} at z = {z!r}", field="springs")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError(
            f"spring law {law}: its {role} function {_name_of(function)} must return a float, got {value!r} (at z = {z!r})",
            field="springs",
        ) from None


def _name_of(function: Callable) -> str:
    return f"{getattr(function, '__module__', '?')}.{getattr(function, '__qualname__', repr(function))}"


#: Where `FunctionSpring` compares a user's slope with a central difference of its force:
#: these fractions of min(1, search_bound) on each side of 0 (a run's dimensionless elongations
#: stay below 1).
SLOPE_CHECK_FRACTIONS = (0.0123, 0.1234, 0.4567, 0.8765)  # not round: users put poles at round numbers
#: The attribute of each function of a `FunctionSpring`, by its role in messages.
_ROLES = {"force": "force_function", "slope": "slope_function", "curvature": "curvature_function"}


@dataclasses.dataclass(frozen=True)
class FunctionSpring(_InvertedLaw):
    """A user law: f and f' as Python functions of one float that numba can compile.

    Attributes
    ----------
    force_function, slope_function : callable
        f(z) with f(0) = 0 and f'(z), scalar floats in and out (numba compiles them for the native
        MuJoCo callback, `native_functions`).
    curvature_function : callable, optional
        f''(z); when None a central difference of f' (relative error ~1e-10) stands in.
    name : str
        How messages and reports name the law (the import path or the expression).
    search_bound : float
        How far from 0 the monotone range is searched (`monotone_range`).
    expression : str, optional
        The sympy expression the functions come from (`from_expression`); pickling rebuilds them from it.
    """

    force_function: Callable[[float], float]
    slope_function: Callable[[float], float]
    curvature_function: Callable[[float], float] | None = None
    name: str = "user"
    search_bound: float = DEFAULT_SEARCH_BOUND
    expression: str | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.search_bound) and self.search_bound > 0.0):
            raise ParameterError(f"search_bound of spring law {self.name} must be finite and > 0, got {self.search_bound!r}")
        if self._safe("force", 0.0) != 0.0:
            raise ParameterError(f"spring law {self.name} must give f(0) = 0, got {self._safe('force', 0.0)!r}", field="springs")
        slope0 = self._safe("slope", 0.0)
        if not slope0 > 0.0:
            raise ParameterError(
                f"spring law {self.name} must be strictly increasing at z = 0 (f'(0) > 0), got f'(0) = {slope0!r}", field="springs"
            )
        bound = min(1.0, self.search_bound)
        self.check_slope([side * fraction * bound for side in (-1.0, 1.0) for fraction in SLOPE_CHECK_FRACTIONS])

    def _call(self, role: str, z: float) -> float:
        """The ``role`` ("force", "slope", "curvature") function at z (`_evaluate`)."""
        function = getattr(self, _ROLES[role])
        try:
            # The fast path of every evaluation; a failure is evaluated again for its message.
            return float(function(z))
        except (ArithmeticError, ValueError):
            raise
        except Exception:  # noqa: BLE001 - the user's code: `_evaluate` names what went wrong
            return _evaluate(function, z, law=self.name, role=role)

    def _safe(self, role: str, z: float) -> float:
        """`_call`, NaN where the function raises an arithmetic or domain error (a pole)."""
        try:
            return self._call(role, z)
        except ParameterError:
            raise
        except (ArithmeticError, ValueError):
            return math.nan

    def check_slope(self, points: Sequence[float]) -> None:
        """Refuse a slope function that is not the derivative of the force function.

        Construction checks z = +-`SLOPE_CHECK_FRACTIONS` of min(1, ``search_bound``); a caller
        that knows the motion's range may check points of it too. At each z, f'(z) is compared
        with the central difference D(h) = (f(z + h) - f(z - h)) / 2h, h = eps^(1/3) max(1, |z|) (which
        balances truncation and round-off on the unit scale). D(h) = f' + f^(3) h^2/6 + O(h^4),
        so |D(2h) - D(h)| is 3 times its truncation error; its round-off is eps M / h, with M
        the larger of |f(z +- h)| and f'(0) (the law's size at the unit elongation: a formula
        such as exp(z) - 1 rounds on that scale, not on |f(z)|). The slope is refused beyond
        10 times their sum (f to a few ulp, the estimate an estimate) plus 4 ulp of the slope
        itself: ~4e-10 relative here, where a wrong slope is off by O(1). Points where f or f'
        is not finite, or where the steps do not resolve f (|D(2h) - D(h)| > 1e-3 |D(h)|: at a
        pole), give no verdict.
        """
        slope0 = self._safe("slope", 0.0)
        for z in map(float, points):
            h = _EPS ** (1.0 / 3.0) * max(1.0, abs(z))
            values = [self._safe("force", z + k * h) for k in (-2.0, -1.0, 1.0, 2.0)]
            slope = self._safe("slope", z)
            if not all(math.isfinite(v) for v in (*values, slope)):
                continue
            near = (values[2] - values[1]) / (2.0 * h)
            far = (values[3] - values[0]) / (4.0 * h)
            round_off = _EPS * max(abs(values[1]), abs(values[2]), slope0) / h
            if abs(far - near) > 1e-3 * abs(near):
                continue  # the steps do not resolve f here (a pole or a narrow feature): no verdict
            tolerance = 10.0 * (abs(far - near) + round_off) + 4.0 * _EPS * abs(slope)
            if abs(slope - near) > tolerance:
                raise ParameterError(
                    f"spring law {self.name} must give a slope that is the derivative of its force: at "
                    f"z = {z:.6g} the slope function {_name_of(self.slope_function)} gives {slope!r}, a central "
                    f"difference of the force function {_name_of(self.force_function)} {near!r} (to {tolerance:.2g})",
                    field="springs",
                )

    @classmethod
    def from_import_path(
        cls, force: str, slope: str, *, curvature: str | None = None, search_bound: float = DEFAULT_SEARCH_BOUND
    ) -> FunctionSpring:
        """The law of the functions at ``"module:function"`` paths: f, f' and optionally f''."""
        return cls(
            _load(force),
            _load(slope),
            None if curvature is None else _load(curvature),
            name=force,
            search_bound=search_bound,
        )

    @classmethod
    def from_expression(cls, expression: str, *, variable: str = "z", search_bound: float = DEFAULT_SEARCH_BOUND) -> FunctionSpring:
        """The law f = ``expression`` (e.g. ``"z + 0.3*z**2 + z**3"``), f' and f'' derived by sympy.

        The text is read by a whitelisted walk (`harness.core.expression`), never evaluated:
        numbers, the variable, pi, E, ``+ - * / **`` and smooth functions; a law that is not
        smooth (``sqrt(z**2)`` is Abs(z)) or not real is refused. The functions are lambdified
        over ``math``, so numba compiles them.
        """
        force, slope, curvature = _lambdified(expression, variable)
        return cls(force, slope, curvature, name=expression, search_bound=search_bound, expression=expression)

    def __reduce__(self):
        if self.expression is not None:
            return (_expression_law, (self.expression, self.search_bound))
        return (FunctionSpring, tuple(getattr(self, field.name) for field in dataclasses.fields(self)))

    def _map(self, role: str, z):
        if isinstance(z, np.ndarray):
            try:
                return np.frompyfunc(getattr(self, _ROLES[role]), 1, 1)(z).astype(float)
            except (ArithmeticError, ValueError):
                raise
            except Exception:  # noqa: BLE001 - evaluated again point by point, for the message
                return np.frompyfunc(functools.partial(self._call, role), 1, 1)(z).astype(float)
        return self._call(role, z)

    def force(self, z):
        return self._map("force", z)

    def slope(self, z):
        return self._map("slope", z)

    def curvature(self, z):
        if self.curvature_function is not None:
            return self._map("curvature", z)
        # Central difference: step eps^(1/3) balances truncation (h^2 f'''') and round-off (eps/h).
        h = _EPS ** (1.0 / 3.0) * np.maximum(1.0, np.abs(z))
        return (self.slope(z + h) - self.slope(z - h)) / (2.0 * h)

    def potential(self, z):
        """P(z) = z P[z, 0], the integral of f from 0."""
        return z * self.potential_divided_difference(z, 0.0 * z)

    @_elementwise
    def force_divided_difference(self, a: float, b: float) -> float:
        """int_0^1 f'(b + s (a - b)) ds (f' at a = b)."""
        if a == b:
            return self.slope(a)
        return _quad_mean(functools.partial(self._call, "slope"), a, b, max(abs(self.slope(a)), abs(self.slope(b))))

    @_elementwise
    def potential_divided_difference(self, a: float, b: float) -> float:
        """int_0^1 f(b + s (a - b)) ds (f at a = b); f monotone, so |f| peaks at an end."""
        if a == b:
            return self.force(a)
        return _quad_mean(functools.partial(self._call, "force"), a, b, max(abs(self.force(a)), abs(self.force(b))))

    def _increasing_to(self, z: float, previous: float, direction: float) -> bool:
        """f finite and increasing at z, and past the previous value ``previous`` (no pole between)."""
        f, slope = self._safe("force", z), self._safe("slope", z)
        return math.isfinite(f) and math.isfinite(slope) and slope > 0.0 and direction * (f - previous) > 0.0

    def _range_end(self, direction: float) -> float:
        grid = direction * self.search_bound * 2.0 ** (
            -np.arange(SCAN_OCTAVES * SCAN_STEPS_PER_OCTAVE, -1, -1) / SCAN_STEPS_PER_OCTAVE
        )
        good, previous = 0.0, 0.0
        for z in grid:
            if not self._increasing_to(float(z), previous, direction):
                bad = float(z)
                # Bisection on "still increasing": ends at the root of f' or at the pole. The
                # value compared stays the last grid point's: near a root of f' f is flat to
                # round-off, and comparing with a nearer point would stop sqrt(eps) short.
                while abs(bad - good) > 2.0 * math.ulp(bad):
                    middle = 0.5 * (good + bad)
                    if self._increasing_to(middle, previous, direction):
                        good = middle
                    else:
                        bad = middle
                return good
            good, previous = float(z), self._safe("force", float(z))
        return good

    @functools.cached_property
    def _monotone_range(self) -> tuple[float, float]:
        return (self._range_end(-1.0), self._range_end(1.0))

    def monotone_range(self) -> tuple[float, float]:
        """The interval around 0 where f' > 0, found by a scan out to +-``search_bound``.

        The scan steps through 8 points per octave from 1e-12 ``search_bound`` outward and stops
        at the first point where f or f' is not finite, f' <= 0 or f did not increase since
        the last point (a pole between them); bisection then refines that end to an ulp. A dip
        of f' below 0 narrower than the grid spacing (1/8 octave) is missed. Where f stays
        increasing the range ends at the search bound: beyond it the law is not verified.
        """
        return self._monotone_range

    @functools.cached_property
    def _odd(self) -> bool:
        lo, hi = self.monotone_range()
        points = np.geomspace(1e-3, 0.9, 16) * min(-lo, hi)
        return all(self._safe("force", -z) == -self._safe("force", z) for z in points)

    def is_odd(self) -> bool:
        """f(-z) = -f(z) bit for bit at 16 points across the range (the asymmetric period is exact
        for odd laws too, only slower, so a law taken as not odd loses nothing but time)."""
        return self._odd

    def polynomial_coefficients(self) -> None:
        return None

    def describe(self) -> str:
        return self.name

    @functools.cached_property
    def _native(self) -> tuple[Callable[[float], float], Callable[[float], float]]:
        import numba

        compiled = []
        for function in (self.force_function, self.slope_function):
            dispatcher = function if isinstance(function, numba.core.registry.CPUDispatcher) else numba.njit(function)
            try:
                dispatcher(0.0)
            except Exception as error:  # noqa: BLE001 - numba's errors are not all NumbaError (UnsupportedBytecodeError)
                first = (str(error).strip().splitlines() or [type(error).__name__])[0]
                raise ParameterError(
                    f"spring law {self.name}: {_name_of(function)} must be a function numba can compile "
                    f"(nopython), got {type(error).__name__}: {first}",
                    field="springs",
                ) from None
            compiled.append(dispatcher)
        return tuple(compiled)

    def native_functions(self) -> tuple[Callable[[float], float], Callable[[float], float]]:
        """(f, f') compiled by numba (nopython), for native callers; raises `ParameterError` if numba cannot."""
        return self._native


def _expression_law(expression: str, search_bound: float) -> FunctionSpring:
    return FunctionSpring.from_expression(expression, search_bound=search_bound)
