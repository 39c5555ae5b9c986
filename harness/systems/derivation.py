"""Small-amplitude asymptotics of any springs in series, derived by sympy.

A chain of N springs with laws f_i and stiffnesses c_i (units of k_e) carries one force F
(`harness.core.springs`): c_i f_i(z_i) = F, x = sum_i z_i, and the body obeys x'' = -F(x).
`derive` builds, for laws analytic at z = 0 with f_i(0) = 0 and f_i'(0) > 0 (any normalisation:
the linear frequency is omega_0 = sqrt(K1), K1 = 1 / sum_i 1/(c_i f_i'(0)), which is 1 for the
paper's normalisation f_i'(0) = 1, sum 1/c_i = 1):

1. the effective law. Each law c_i f_i(z) = F is inverted as a series, z_i = e_i(F); the sum
   x(F) = sum_i e_i(F) is inverted again: F(x) = K1 x + K2 x^2 + ... + K_M x^M, M = order + 1;
   and each elongation as a function of x, z_i = h_i(x) = e_i(F(x)).
2. the Lindstedt-Poincare solution of x'' + F(x) = 0. With s = omega_0 tau and
   g = F / K1, theta = Omega s, X(theta) = sum_j A^j X_j(theta), Omega = 1 + sum_m Omega_m A^m:
   at order A^j, X_j'' + X_j + R_j = 0, where R_j collects the lower orders; the cos(theta)
   part of R_j (secular) fixes Omega_{j-1}, the other harmonics solve as -R_jk / (1 - k^2)
   (k = 0 is the mean shift of a non-odd law), and the free multiple of cos(theta) is fixed by
   the amplitude's definition (`Amplitude`). Every X_j is even in theta: theta = 0 is a
   turning point. omega = omega_0 Omega(A) is truncated at A^order, the waveforms at
   A^(order + 1) (the paper's "second order" is order = 2: Gamma to b0^2, (29)-(30) to b0^3).
3. the waveforms of the signals: x = X(theta), z_i = h_i(X(theta)), each a cosine series in
   theta with coefficients polynomial in A; the body rate is v = omega dX/dtheta.

The motion from the derivation is x(tau) = X(omega tau + psi0), started from
x0 = X(psi0), v0 = omega X'(psi0) (`Derivation.initial_state`), with omega not expanded in
the product, as in eq. (32).

Odd and non-odd laws are both supported. For odd laws Omega is even in A; for non-odd laws it
is even in a first-harmonic amplitude, but not in a turning-point amplitude (x_max and x_min
differ), so there its truncation error is O(A^(order + 1)).

The series work is done once per (order, amplitude definition) on placeholder symbols (the
coefficients of the laws) and the inputs go in at the end: sympy is slow at expanding series
whose coefficients are rational functions of the parameters. Results are cached in memory and
on disk (`derive`). The disk cache is text, never code: JSON holding each expression as sympy
prints it, read back by the whitelisted walker `harness.core.expression` with the
derivation's own symbols; laws given as text go through the same walker.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import functools
import hashlib
import json
import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import sympy as sp
from sympy.printing.str import StrPrinter

from harness.core import expression as formulas
from harness.core.errors import OptionError, ParameterError
from harness.core.version import __version__

#: The variable of a spring law f(z).
Z = sp.Symbol("z")
#: The body displacement, the variable of the effective law F(x).
X = sp.Symbol("x")
#: The amplitude parameter (`Amplitude`) the results are expanded in.
A = sp.Symbol("A")
#: The phase theta = omega tau + psi0 of the waveforms.
THETA = sp.Symbol("theta")
#: The initial phase.
PSI0 = sp.Symbol("psi0")
_RESERVED = frozenset({X, A, THETA, PSI0})

#: Bump when the derivation's results change, so stale disk-cache entries are not read.
_FORMAT = 2
#: The versions a cached derivation depends on: sympy's canonical forms, harness's algorithm.
_VERSIONS = (f"sympy {sp.__version__}", f"harness {__version__}")
#: Laws and stiffnesses given as text: numbers, z, pi, E, arithmetic and smooth functions.
_LAW_GRAMMAR = formulas.Grammar({Z.name: Z}, constants=formulas.CONSTANTS)
_NUMBER_GRAMMAR = formulas.Grammar({}, constants=formulas.CONSTANTS)


class Measure(enum.Enum):
    """How the amplitude A is read off a signal's waveform."""

    #: The signal at theta = 0 (its turning point, the largest value) is A.
    TURNING_POINT = "turning_point"
    #: The cos(theta) coefficient of the signal is A; no higher power of A enters it.
    FIRST_HARMONIC = "first_harmonic"


@dataclasses.dataclass(frozen=True)
class Amplitude:
    """Which amplitude the results are expanded in.

    Attributes
    ----------
    signal : str
        "x" (the body) or "z1" ... "zN" (an elongation).
    measure : Measure
    """

    signal: str = "x"
    measure: Measure = Measure.TURNING_POINT

    def __post_init__(self) -> None:
        if not isinstance(self.measure, Measure):
            raise OptionError(f"amplitude measure must be a Measure, got {self.measure!r}")

    def spring(self, count: int) -> int | None:
        """The index of the measured spring (0-based), None for x; checks it against ``count``."""
        if self.signal == "x":
            return None
        names = [f"z{i + 1}" for i in range(count)]
        if self.signal not in names:
            raise OptionError(f"amplitude signal must be 'x' or one of {names}, got {self.signal!r}")
        return names.index(self.signal)


#: The default: A is the body's turning point x_max.
BODY_TURNING_POINT = Amplitude()

#: The paper's b0: by (20) and (25) z20 = b0 cos(theta), and (30) adds no b0^3 cos(theta) term,
#: so b0 is the first-harmonic amplitude of z2 (the spring at the body), not of z1 or x.
PAPER_AMPLITUDE = Amplitude("z2", Measure.FIRST_HARMONIC)


@dataclasses.dataclass(frozen=True)
class Derivation:
    """The asymptotics of one chain, as sympy expressions; numeric evaluation on demand.

    Attributes
    ----------
    laws : tuple of sympy.Expr
        f_i(z), in the symbol `Z`.
    stiffnesses : tuple of sympy.Expr
        c_i.
    order : int
        omega is expanded to A^order, the waveforms to A^(order + 1).
    amplitude : Amplitude
        What A is.
    effective_law : sympy.Expr
        F(x) = K1 x + ... + K_M x^M (M = order + 1) in the symbol `X`, truncated.
    frequency : sympy.Expr
        omega(A) = omega_0 (1 + Omega_1 A + ... + Omega_order A^order), truncated.
    signals : tuple of str
        "x", "z1", ..., "zN".
    harmonics : tuple of tuple of sympy.Expr
        For each signal, its cos(k theta) coefficients, k = 0 ... order + 1, each a
        polynomial in `A` of degree <= order + 1.
    """

    laws: tuple[sp.Expr, ...]
    stiffnesses: tuple[sp.Expr, ...]
    order: int
    amplitude: Amplitude
    effective_law: sp.Expr
    frequency: sp.Expr
    signals: tuple[str, ...]
    harmonics: tuple[tuple[sp.Expr, ...], ...]

    def waveform(self, signal: str) -> sp.Expr:
        """The signal as a function of `THETA` and `A`: sum_k c_k(A) cos(k theta)."""
        coefficients = self.harmonics[self._index(signal)]
        return sum((c * sp.cos(k * THETA) for k, c in enumerate(coefficients)), sp.Integer(0))

    @property
    def period(self) -> sp.Expr:
        """T(A) = 2 pi / omega(A), omega truncated (as eq. (33) is 2 pi / Gamma)."""
        return 2 * sp.pi / self.frequency

    @property
    def initial_state(self) -> tuple[sp.Expr, sp.Expr]:
        """(x0, v0) in `A` and `PSI0`: x0 = X(psi0), v0 = omega X'(psi0) (cf. eqs. (31)-(32))."""
        x = self.waveform("x")
        return x.subs(THETA, PSI0), (self.frequency * sp.diff(x, THETA)).subs(THETA, PSI0)

    @property
    def parameters(self) -> frozenset[sp.Symbol]:
        """The free symbols other than `A`: they must be given numbers before numeric use."""
        symbols = self.frequency.free_symbols.union(*(c.free_symbols for h in self.harmonics for c in h))
        return frozenset(symbols - {A})

    def substitute(self, values: Mapping[sp.Symbol, object]) -> Derivation:
        """The same derivation with parameters replaced (e.g. numbers for a symbolic derivation)."""

        def put(expression):
            return sp.sympify(expression, strict=True).xreplace({k: sp.sympify(v, strict=True) for k, v in values.items()})

        return dataclasses.replace(
            self,
            laws=tuple(put(f) for f in self.laws),
            stiffnesses=tuple(put(c) for c in self.stiffnesses),
            effective_law=put(self.effective_law),
            frequency=put(self.frequency),
            harmonics=tuple(tuple(put(c) for c in h) for h in self.harmonics),
        )

    def angular_frequency(self, amplitude: float) -> float:
        """omega(A) at a number A."""
        return float(self._lambdified(float(amplitude))[0])

    def state(self, theta, amplitude: float) -> dict[str, np.ndarray]:
        """Every signal and the body rate "v" = omega dx/dtheta at the phases ``theta``."""
        theta = np.asarray(theta, dtype=float)
        values = self._lambdified(float(amplitude))
        omega, count = values[0], len(self.harmonics[0])
        k = np.arange(count)
        cosines = np.cos(np.multiply.outer(theta, k))
        result = {}
        for index, signal in enumerate(self.signals):
            coefficients = np.array(values[1 + index * count : 1 + (index + 1) * count], dtype=float)
            result[signal] = cosines @ coefficients
            if signal == "x":
                result["v"] = -omega * (np.sin(np.multiply.outer(theta, k)) @ (k * coefficients))
        return result

    def _index(self, signal: str) -> int:
        if signal not in self.signals:
            raise OptionError(f"signal must be one of {list(self.signals)}, got {signal!r}")
        return self.signals.index(signal)

    @functools.cached_property
    def _lambdified(self):
        if self.parameters:
            names = sorted(str(s) for s in self.parameters)
            raise ParameterError(f"derivation must have numbers for its parameters to be evaluated, got symbols {names}")
        return sp.lambdify(A, [self.frequency, *(c for h in self.harmonics for c in h)], "math")

    def __getstate__(self) -> dict:
        # The lambdified function is not picklable; it is rebuilt on first use.
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclasses.dataclass(frozen=True)
class CacheStatistics:
    """What `derive` did since the process started (or since `clear_memory_cache`)."""

    derived: int
    disk_hits: int
    memory_hits: int


def derive(
    laws: Sequence[sp.Expr],
    stiffnesses: Sequence[object],
    *,
    order: int,
    amplitude: Amplitude = BODY_TURNING_POINT,
) -> Derivation:
    """The effective law and the Lindstedt-Poincare solution of a series chain.

    Parameters
    ----------
    laws : sequence of sympy.Expr or str
        Each f_i(z) in the symbol `Z` (any symbol named z; a string is read by the whitelisted
        walker `harness.core.expression`, in z alone), analytic at 0, f_i(0) = 0, f_i'(0) > 0;
        other symbols are parameters (assumed to keep f_i'(0) > 0 and c_i > 0).
    stiffnesses : sequence of numbers or sympy expressions
        c_i > 0 (units of k_e).
    order : int
        >= 0: omega to A^order, waveforms to A^(order + 1).
    amplitude : Amplitude
        What A is; default the turning point x_max of the body. `PAPER_AMPLITUDE` is the
        paper's b0.

    Returns
    -------
    Derivation

    Notes
    -----
    A call with the same inputs (compared by `sympy.srepr`) is answered from memory, else from
    the disk cache ``$HARNESS_CACHE/derivations/<sha256>.json`` (``~/.cache/harness`` without
    ``HARNESS_CACHE``), keyed on the inputs and the sympy and harness versions and written
    atomically. It holds text (`_to_text`), which is read back by the whitelisted walker, never
    executed; an entry that does not parse is ignored and rewritten, and a derivation whose
    text would not read back exactly is not stored.
    """
    laws = tuple(_checked_law(f, i) for i, f in enumerate(laws))
    stiffnesses = tuple(_checked_stiffness(c, i) for i, c in enumerate(stiffnesses))
    if not laws or len(laws) != len(stiffnesses):
        raise ParameterError(
            f"laws and stiffnesses must be non-empty and of equal length, got {len(laws)} and {len(stiffnesses)}"
        )
    if isinstance(order, bool) or not isinstance(order, int) or order < 0:
        raise OptionError(f"order must be an integer >= 0, got {order!r}")
    amplitude.spring(len(laws))
    key = "\n".join(
        [f"format {_FORMAT}", *_VERSIONS, f"order {order}", f"amplitude {amplitude.signal} {amplitude.measure.value}"]
        + [f"law {sp.srepr(f)}" for f in laws]
        + [f"stiffness {sp.srepr(c)}" for c in stiffnesses]
    )
    return _cached(_Inputs(key, laws, stiffnesses, order, amplitude))


def cache_statistics() -> CacheStatistics:
    info = _cached.cache_info()
    return CacheStatistics(derived=_COUNTS["derived"], disk_hits=_COUNTS["disk"], memory_hits=info.hits)


def clear_memory_cache() -> None:
    """Forget the in-memory caches (the disk cache stays) and reset the statistics.

    The placeholder derivations go too, so the next `derive` costs what an uncached one does.
    """
    for cache in (_cached, _reversion, _composition, _lindstedt):
        cache.cache_clear()
    _COUNTS.update(derived=0, disk=0)


def cache_directory() -> Path:
    root = os.environ.get("HARNESS_CACHE")
    return (Path(root) if root else Path.home() / ".cache" / "harness") / "derivations"


# --- caching -----------------------------------------------------------------------------------

_COUNTS = {"derived": 0, "disk": 0}


@dataclasses.dataclass(frozen=True, eq=False)
class _Inputs:
    """The validated inputs, equal and hashed by their srepr key only."""

    key: str
    laws: tuple[sp.Expr, ...]
    stiffnesses: tuple[sp.Expr, ...]
    order: int
    amplitude: Amplitude

    def __eq__(self, other) -> bool:
        return isinstance(other, _Inputs) and other.key == self.key

    def __hash__(self) -> int:
        return hash(self.key)


@functools.cache
def _cached(inputs: _Inputs) -> Derivation:
    path = cache_directory() / f"{hashlib.sha256(inputs.key.encode()).hexdigest()}.json"
    loaded = _load(path, inputs)
    if loaded is not None:
        _COUNTS["disk"] += 1
        return loaded
    derivation = _derive(inputs.laws, inputs.stiffnesses, inputs.order, inputs.amplitude)
    _COUNTS["derived"] += 1
    text = _to_text(inputs, derivation)
    if text is not None:
        _store(path, text)
    return derivation


class _ExactPrinter(StrPrinter):
    """`sympy.sstr` with each Float as the shortest text of its double, which reads back exactly."""

    def _print_Float(self, expr: sp.Float) -> str:
        if expr._prec != 53:
            raise _NotText(f"a Float of {expr._prec} bits")
        return repr(float(expr))


class _NotText(Exception):
    """A derivation that has no exact text form (a Float of other precision); it is not cached."""


def _cache_symbols(inputs: _Inputs) -> list[sp.Symbol]:
    """The symbols of a derivation's results, in a fixed order: X, A and the parameters by name."""
    parameters = set().union(*(e.free_symbols for e in (*inputs.laws, *inputs.stiffnesses))) - {Z}
    return [X, A, *sorted(parameters, key=sp.srepr)]


def _cache_grammar(inputs: _Inputs) -> tuple[formulas.Grammar, dict[sp.Symbol, sp.Symbol]]:
    """The walker's grammar for a cached entry, with the names s0, s1, ... the text gives the
    symbols (any name is then readable, even a Python keyword such as ``lambda``), and the map
    from the symbols to those names."""
    symbols = _cache_symbols(inputs)
    names = {symbol: sp.Symbol(f"s{i}") for i, symbol in enumerate(symbols)}
    grammar = formulas.Grammar(
        {name.name: symbol for symbol, name in names.items()},
        constants=formulas.CONSTANTS,
        # Sizes of exact results, not of user input: long sums, long rationals.
        max_length=10**7,
        max_nodes=10**7,
        max_depth=200,
        max_literal_chars=300,
        max_magnitude=math.inf,
    )
    return grammar, names


def _to_text(inputs: _Inputs, derivation: Derivation) -> str | None:
    """The cache entry of ``derivation``: JSON of its key and results, each expression printed
    by `_ExactPrinter`; None where that text would not read back to the same expressions."""
    _, names = _cache_grammar(inputs)
    printer = _ExactPrinter()

    def text(expression: sp.Expr) -> str:
        return printer.doprint(expression.xreplace(names))

    try:
        entry = {
            "key": inputs.key,
            "symbols": [str(symbol) for symbol in names],
            "effective_law": text(derivation.effective_law),
            "frequency": text(derivation.frequency),
            "harmonics": [[text(c) for c in row] for row in derivation.harmonics],
        }
    except _NotText:
        return None
    serialised = json.dumps(entry, indent=1)
    try:
        if _from_text(serialised, inputs) != derivation:
            return None
    except (ValueError, KeyError, TypeError, RecursionError):  # ValueError: ParameterError of the walker too
        return None
    return serialised


def _from_text(serialised: str, inputs: _Inputs) -> Derivation | None:
    """The derivation of a cache entry (`_to_text`) for ``inputs``; None if it is another's."""
    entry = json.loads(serialised)
    if not isinstance(entry, dict) or entry.get("key") != inputs.key:
        return None
    grammar, _ = _cache_grammar(inputs)

    def read(text) -> sp.Expr:
        return formulas.parse(text, grammar, what="cached derivation")

    harmonics = entry["harmonics"]
    if not isinstance(harmonics, list) or not all(isinstance(row, list) for row in harmonics):
        raise ValueError(f"cached harmonics must be a list of lists, got {type(harmonics).__name__}")
    return Derivation(
        laws=inputs.laws,
        stiffnesses=inputs.stiffnesses,
        order=inputs.order,
        amplitude=inputs.amplitude,
        effective_law=read(entry["effective_law"]),
        frequency=read(entry["frequency"]),
        signals=("x", *(f"z{i + 1}" for i in range(len(inputs.laws)))),
        harmonics=tuple(tuple(read(c) for c in row) for row in harmonics),
    )


def _load(path: Path, inputs: _Inputs) -> Derivation | None:
    try:
        return _from_text(path.read_text(encoding="utf-8"), inputs)
    except FileNotFoundError:
        return None
    except Exception:  # noqa: BLE001 - any unreadable entry (truncated, foreign, old format) is rederived
        return None


def _store(path: Path, text: str) -> None:
    temporary: Path | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", encoding="utf-8", dir=path.parent, suffix=".tmp", delete=False) as file:
            temporary = Path(file.name)
            file.write(text)
        os.replace(temporary, path)
        temporary = None
    except OSError:
        # The cache is an optimisation: a read-only or full disk must not fail the derivation.
        return
    finally:
        # On any failure, an interrupt included, no temporary file is left behind.
        if temporary is not None:
            with contextlib.suppress(OSError):
                temporary.unlink()


# --- input checks ------------------------------------------------------------------------------


def _sympy(value, grammar: formulas.Grammar, name: str) -> sp.Expr:
    """A sympy expression or a number as is; text through the whitelisted walker, never sympify."""
    if isinstance(value, str):
        return formulas.parse(value, grammar, what=name)
    try:
        return sp.sympify(value, strict=True)
    except sp.SympifyError:
        raise ParameterError(f"{name} must be a sympy expression, a number or text, got {value!r}") from None


def _checked_law(law, index: int) -> sp.Expr:
    name = f"law {index + 1}"
    law = _sympy(law, _LAW_GRAMMAR, name)
    # A z with assumptions (e.g. real=True, as `harness.core.laws` parses) is the same variable.
    law = law.xreplace({s: Z for s in law.free_symbols if isinstance(s, sp.Symbol) and s.name == Z.name})
    if Z not in law.free_symbols:
        raise ParameterError(f"{name} must be an expression in the symbol z, got {law}")
    reserved = law.free_symbols & _RESERVED
    if reserved:
        raise ParameterError(f"{name} must not use the reserved symbols {sorted(map(str, reserved))}, got {law}")
    at_zero = sp.simplify(law.subs(Z, 0))
    if at_zero != 0:
        raise ParameterError(f"{name} must have f(0) = 0, got f(0) = {at_zero}")
    slope = sp.simplify(sp.diff(law, Z).subs(Z, 0))
    if slope == 0 or (slope.is_number and not (slope.is_real and slope > 0)) or slope.is_nonpositive:
        raise ParameterError(f"{name} must have f'(0) > 0, got f'(0) = {slope}")
    return law


def _checked_stiffness(stiffness, index: int) -> sp.Expr:
    value = _sympy(stiffness, _NUMBER_GRAMMAR, f"stiffness {index + 1}")
    if (value.is_number and not (value.is_real and value > 0)) or value.is_nonpositive:
        raise ParameterError(f"stiffness {index + 1} must be > 0, got {value}")
    return value


def _series_coefficients(law: sp.Expr, degree: int, index: int) -> list[sp.Expr]:
    """[0, f_1, ..., f_degree]: the Taylor coefficients of the law at z = 0 (`_taylor`)."""
    return [sp.Integer(0)] + _taylor(law, degree, index)[1:]


def _taylor(expression: sp.Expr, degree: int, index: int) -> list[sp.Expr]:
    """[c_0, ..., c_degree] of ``expression`` at z = 0, by truncated series arithmetic over its tree.

    Sums, products and non-negative integer powers are combined truncated at z^degree, so a
    power is never expanded whole: (1 + z + ... + z^9)^64 has ~1e11 terms expanded, and its
    first few coefficients take milliseconds. Other nodes (functions, other powers) go to
    `sympy.series`; an expansion that is not a power series (z^(3/2)) is refused.
    """
    zero = sp.Integer(0)
    if Z not in expression.free_symbols:
        return [expression] + [zero] * degree
    if expression == Z:
        return [zero, sp.Integer(1)] + [zero] * (degree - 1)
    if isinstance(expression, sp.Add):
        parts = [_taylor(term, degree, index) for term in expression.args]
        return [sp.expand(sum(column, zero)) for column in zip(*parts)]
    if isinstance(expression, sp.Mul):
        result = [sp.Integer(1)] + [zero] * degree
        for factor in expression.args:
            result = _mul(result, _taylor(factor, degree, index), degree)
        return result
    if isinstance(expression, sp.Pow) and expression.exp.is_Integer and expression.exp >= 0:
        base, exponent = _taylor(expression.base, degree, index), int(expression.exp)
        result = [sp.Integer(1)] + [zero] * degree
        while exponent:  # by squaring
            if exponent & 1:
                result = _mul(result, base, degree)
            exponent >>= 1
            if exponent:
                base = _mul(base, base, degree)
        return result
    expansion = sp.series(expression, Z, 0, degree + 1).removeO()
    if not expansion.is_polynomial(Z):
        raise ParameterError(f"law {index + 1} must be analytic at z = 0, got the expansion {expansion} of {expression}")
    expansion = sp.expand(expansion)
    return [sp.cancel(expansion.coeff(Z, m)) for m in range(degree + 1)]


# --- truncated power series [c_0, c_1, ..., c_M] and their universal operations ------------------


def _mul(p: list, q: list, degree: int) -> list:
    return [sp.expand(sum(p[i] * q[n - i] for i in range(n + 1))) for n in range(degree + 1)]


def _placeholders(name: str, degree: int) -> list[sp.Symbol]:
    return [sp.Integer(0)] + [sp.Symbol(f"{name}{m}") for m in range(1, degree + 1)]


@functools.cache
def _reversion(degree: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Expr, ...]]:
    """(a, b): b(y) = sum b_n y^n solves sum_m a_m b(y)^m = y to O(y^(degree + 1)), in the
    placeholders a_1 ... a_degree (b_1 = 1/a_1; b_n from the y^n coefficient, linear in b_n)."""
    a = _placeholders("a", degree)
    b = [sp.Integer(0), 1 / a[1]] + [sp.Integer(0)] * (degree - 1)
    for n in range(2, degree + 1):
        power, rest = list(b), sp.Integer(0)
        for m in range(2, n + 1):
            power = _mul(power, b, degree)
            rest += a[m] * power[n]
        b[n] = sp.expand(-rest / a[1])
    return tuple(a), tuple(b)


@functools.cache
def _composition(degree: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...], tuple[sp.Expr, ...]]:
    """(p, q, r): r = p(q(y)) to O(y^(degree + 1)) for p, q without constant terms."""
    p, q = _placeholders("p", degree), _placeholders("q", degree)
    result, power = [sp.Integer(0)] * (degree + 1), list(q)
    for m in range(1, degree + 1):
        result = [r + p[m] * c for r, c in zip(result, power)]
        power = _mul(power, q, degree)
    return tuple(p), tuple(q), tuple(sp.expand(r) for r in result)


def _apply(universal: Sequence[sp.Expr], values: Mapping[sp.Symbol, sp.Expr]) -> list[sp.Expr]:
    return [sp.cancel(sp.expand(e.xreplace(values))) if e != 0 else sp.Integer(0) for e in universal]


def _revert(series: list[sp.Expr]) -> list[sp.Expr]:
    a, b = _reversion(len(series) - 1)
    return _apply(b, dict(zip(a[1:], series[1:])))


def _compose(outer: list[sp.Expr], inner: list[sp.Expr]) -> list[sp.Expr]:
    p, q, r = _composition(len(outer) - 1)
    return _apply(r, {**dict(zip(p[1:], outer[1:])), **dict(zip(q[1:], inner[1:]))})


# --- Lindstedt-Poincare on placeholders ------------------------------------------------------------

# A double series sum_{j, k} c_jk A^j cos(k theta) is a dict {(j, k): c_jk}.


def _product(p: dict, q: dict, degree: int) -> dict:
    """Truncated at A^degree; cos a cos b = (cos(a + b) + cos(a - b)) / 2."""
    result: dict = {}
    for (j1, k1), c1 in p.items():
        for (j2, k2), c2 in q.items():
            if j1 + j2 <= degree:
                half = c1 * c2 / 2
                for k in (k1 + k2, abs(k1 - k2)):
                    result[(j1 + j2, k)] = result.get((j1 + j2, k), 0) + half
    return {key: sp.expand(c) for key, c in result.items()}


def _part(series: dict, j: int) -> dict:
    """The A^j part, as {k: c}."""
    return {k: c for (jj, k), c in series.items() if jj == j}


def _polynomial_of(series: dict, coefficients: Sequence[sp.Expr], j: int) -> dict:
    """The A^j part of sum_{m >= 2} coefficients[m] series^m (series = O(A)), as {k: c}."""
    result: dict = {}
    power = series
    for m in range(2, len(coefficients)):
        power = _product(power, series, j)
        for k, c in _part(power, j).items():
            result[k] = result.get(k, 0) + coefficients[m] * c
    return result


@dataclasses.dataclass(frozen=True)
class _Universal:
    """The LP solution on placeholders: g_m (the normalised effective law), eta_m (the measured
    signal's h), H_m (any signal's h); Omega_m and the cosine series of X and of H(X)."""

    law: tuple[sp.Expr, ...]
    measured: tuple[sp.Expr, ...]
    signal: tuple[sp.Expr, ...]
    omega: tuple[sp.Expr, ...]
    x: tuple[tuple[sp.Expr, ...], ...]
    composed: tuple[tuple[sp.Expr, ...], ...]


@functools.cache
def _lindstedt(order: int, measure: Measure, measures_x: bool, zero_law_terms: frozenset[int]) -> _Universal:
    """omega^2 X'' + g(X) = 0, g(x) = x + sum_{m >= 2} g_m x^m (module docstring, step 2)."""
    degree = order + 1
    g = [sp.Integer(0) if m in zero_law_terms or m < 2 else sp.Symbol(f"g{m}") for m in range(degree + 1)]
    g[1] = sp.Integer(1)
    if measures_x:
        eta = [sp.Integer(0), sp.Integer(1)] + [sp.Integer(0)] * (degree - 1)
    else:
        eta = _placeholders("eta", degree)

    def read(part: dict) -> sp.Expr:  # the amplitude functional
        return sum(part.values(), sp.Integer(0)) if measure is Measure.TURNING_POINT else part.get(1, sp.Integer(0))

    beta = 1 / eta[1]
    x = {(1, 1): beta}
    omega = [sp.Integer(1)] + [sp.Integer(0)] * order

    def squared(m: int) -> sp.Expr:  # the A^m coefficient of Omega^2
        return sp.expand(sum(omega[p] * omega[m - p] for p in range(m + 1)))

    for j in range(2, degree + 1):
        residual = _polynomial_of(x, g, j)
        for m in range(1, j - 1):
            for k, c in _part(x, j - m).items():
                residual[k] = residual.get(k, 0) - squared(m) * k**2 * c
        # Omega^2's A^(j-1) coefficient times X_1'' = -beta cos(theta) must cancel the secular rest.
        secular = sp.expand(residual.get(1, 0)) / beta
        omega[j - 1] = sp.expand((secular - (squared(j - 1) - 2 * omega[j - 1])) / 2)
        for k, c in residual.items():
            if k != 1 and sp.expand(c) != 0:
                x[(j, k)] = sp.expand(-c / (1 - k**2))
        particular = {k: eta[1] * c for k, c in _part(x, j).items()}
        for k, c in _polynomial_of(x, eta, j).items():
            particular[k] = particular.get(k, 0) + c
        x[(j, 1)] = sp.expand(-read(particular) / eta[1])

    signal = _placeholders("H", degree)
    composed = {key: signal[1] * c for key, c in x.items()}
    for j in range(2, degree + 1):
        for k, c in _polynomial_of(x, signal, j).items():
            composed[(j, k)] = composed.get((j, k), 0) + c

    def table(series: dict) -> tuple[tuple[sp.Expr, ...], ...]:
        return tuple(
            tuple(sp.expand(series.get((j, k), 0)) for k in range(degree + 1)) for j in range(degree + 1)
        )

    return _Universal(tuple(g), tuple(eta), tuple(signal), tuple(omega), table(x), table(composed))


def _derive(laws, stiffnesses, order: int, amplitude: Amplitude) -> Derivation:
    degree = order + 1
    elongations = []  # e_i(F), the inverse of c_i f_i
    for i, (law, c) in enumerate(zip(laws, stiffnesses)):
        force = [sp.cancel(c * f) for f in _series_coefficients(law, degree, i)]
        elongations.append(_revert(force))
    compliance = [sp.cancel(sum(e[m] for e in elongations)) for m in range(degree + 1)]
    effective = _revert(compliance)
    linear = effective[1]
    maps = [_compose(e, effective) for e in elongations]  # h_i(x)
    normalised = [sp.cancel(k / linear) for k in effective]

    spring = amplitude.spring(len(laws))
    zero = frozenset(m for m in range(2, degree + 1) if normalised[m] == 0)
    universal = _lindstedt(order, amplitude.measure, spring is None, zero)
    values = {g: k for g, k in zip(universal.law, normalised) if isinstance(g, sp.Symbol)}
    if spring is not None:
        values.update(zip(universal.measured[1:], maps[spring][1:]))

    def powers_of_a(table) -> tuple[sp.Expr, ...]:
        columns = [[sp.cancel(sp.expand(row[k].xreplace(values))) for row in table] for k in range(degree + 1)]
        return tuple(sum((c * A**j for j, c in enumerate(column)), sp.Integer(0)) for column in columns)

    x_harmonics = powers_of_a(universal.x)
    z_harmonics = []
    for h in maps:
        values.update(zip(universal.signal[1:], h[1:]))
        z_harmonics.append(powers_of_a(universal.composed))
    omega_0 = sp.sqrt(linear)
    frequency = omega_0 * sum(
        (sp.cancel(sp.expand(w.xreplace(values))) * A**m for m, w in enumerate(universal.omega)), sp.Integer(0)
    )
    return Derivation(
        laws=laws,
        stiffnesses=stiffnesses,
        order=order,
        amplitude=amplitude,
        effective_law=sum((k * X**m for m, k in enumerate(effective)), sp.Integer(0)),
        frequency=frequency,
        signals=("x", *(f"z{i + 1}" for i in range(len(laws)))),
        harmonics=(x_harmonics, *z_harmonics),
    )

