"""Springs in series given as a list, each with its law: the ``--spring`` and ``[[springs]]`` forms.

A spring is given physically (SI) by its law, its stiffness at rest k [N/m] and its natural
length L0 [m]; with L = sum L0 the chain's length unit, its force is

    F(Z) = k L f(Z / L),   f(0) = 0, f'(0) = 1 for the built-in laws,

so that k is the stiffness at rest. The laws and their keys (`LAWS`):

- ``linear``: f = z;
- ``cubic``: f = z (1 + alpha z^2) with alpha = Lambda L^2 (``Lambda`` [1/m^2], the paper's law;
  Lambda < 0 is a soft spring, monotone only for |Z| < 1/sqrt(3 |Lambda|));
- ``polynomial``: F = k (Z + a2 Z^2 + a3 Z^3 + ...), keys ``a2`` ... ``a9`` [m^(1-n)];
- ``expression``: f given as an expression in the dimensionless z = Z / L (key ``f``), read by
  a whitelisted walk (`harness.core.expression`: numbers, z, ``+ - * / **`` and smooth
  functions, never evaluated as Python); sympy derives f';
- ``user``: f and f' as Python functions numba can compile, by import path (keys ``force``,
  ``slope``: ``"module:function"``), of the dimensionless z.

Two cubic springs are the paper's chain (`is_paper_chain`): the systems take them as their
lam, alpha1, alpha2 (`paper_overrides`), so that the MSM applies; the oscillator takes any
other list as its general chain (`harness.systems.oscillator.chain`).
"""


from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from harness.core.errors import ParameterError
from harness.core.laws import FunctionSpring, LinearSpring, PolynomialSpring, parse_law
from harness.core.springs import CubicSpring, SpringLaw
from harness.core.validation import require_finite, require_positive

if TYPE_CHECKING:
    import sympy

#: The largest power of a polynomial law (keys a2 ... a9).
MAX_POWER = 9
#: Each law's keys besides ``k`` and ``L0``: numbers, or (expression, user) text.
LAWS: Mapping[str, tuple[str, ...]] = {
    "linear": (),
    "cubic": ("Lambda",),
    "polynomial": tuple(f"a{n}" for n in range(2, MAX_POWER + 1)),
    "expression": ("f",),
    "user": ("force", "slope"),
}
TEXT_KEYS = ("f", "force", "slope")
#: Keys that must be given: k always; L0 defaults to 1/N m, so that L = 1 m.
REQUIRED = {"linear": (), "cubic": ("Lambda",), "polynomial": (), "expression": ("f",), "user": ("force", "slope")}


@dataclasses.dataclass(frozen=True)
class Spring:
    """One spring of a chain, physical (SI) or dimensionless (`ChainParams.springs`).

    Attributes
    ----------
    law : str
        A key of `LAWS`.
    k : float
        Stiffness at rest: [N/m], or c = k / k_e in a dimensionless chain.
    L0 : float or None
        Natural length: [m], or in units of L; None for an even share (1/N).
    values : tuple of (str, float or str)
        The law's keys (`LAWS`), SI in a physical spring and dimensionless (alpha, a_n L^(n-1))
        in a dimensionless one; text keys (f, force, slope) are the same in both.
    """

    law: str
    k: float
    L0: float | None = None
    values: tuple[tuple[str, float | str], ...] = ()

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ParameterError(f"spring law must be one of {', '.join(LAWS)}, got {self.law!r}", field="springs")
        object.__setattr__(self, "k", require_positive("spring k", self.k))
        if self.L0 is not None:
            object.__setattr__(self, "L0", require_positive("spring L0", self.L0))
        given = dict(self.values)
        unknown = [key for key in given if key not in LAWS[self.law]]
        if unknown:
            allowed = ", ".join(("k", "L0", *LAWS[self.law]))
            raise ParameterError(f"{self.law} spring keys must be among {allowed}, got {unknown[0]!r}", field="springs")
        missing = [key for key in REQUIRED[self.law] if key not in given]
        if missing:
            raise ParameterError(f"{self.law} spring must give {missing[0]}, got only {', '.join(('k', *given)) or 'k'}", field="springs")
        for key, value in given.items():
            if key in TEXT_KEYS:
                if not isinstance(value, str) or not value.strip():
                    raise ParameterError(f"{self.law} spring {key} must be text, got {value!r}", field="springs")
            else:
                require_finite(f"{self.law} spring {key}", value)
        object.__setattr__(self, "values", tuple(sorted((k, v if k in TEXT_KEYS else float(v)) for k, v in given.items())))
        if self.law == "expression":
            # Eager: a formula outside the grammar is refused where the spring is given.
            self.dimensionless_law()

    def value(self, key: str, default: float = 0.0) -> float | str:
        return dict(self.values).get(key, default)

    def scaled(self, *, stiffness: float, length: float) -> Spring:
        """This spring with k divided by ``stiffness`` and lengths by ``length`` (or, with the
        reciprocals, multiplied): coefficients of Z^n scale by length^(n-1)."""
        values = []
        for key, value in self.values:
            if key == "Lambda":
                value = value * length**2
            elif key.startswith("a") and key[1:].isdigit():
                value = value * length ** (int(key[1:]) - 1)
            values.append((key, value))
        return Spring(self.law, self.k / stiffness, None if self.L0 is None else self.L0 / length, tuple(values))

    def dimensionless_law(self) -> SpringLaw:
        """The law f(z) of a dimensionless spring."""
        if self.law == "linear":
            return LinearSpring()
        if self.law == "cubic":
            return CubicSpring(float(self.value("Lambda")))
        if self.law == "polynomial":
            return PolynomialSpring((0.0, 1.0, *(float(self.value(f"a{n}")) for n in range(2, self._degree() + 1))))
        if self.law == "expression":
            return FunctionSpring.from_expression(str(self.value("f")))
        return FunctionSpring.from_import_path(str(self.value("force")), str(self.value("slope")))

    def expression(self) -> sympy.Expr | None:
        """The dimensionless law f(z) as a sympy expression in a symbol z, or None for a user law
        (no symbolic form)."""
        import sympy

        z = sympy.Symbol("z")
        if self.law == "linear":
            return z
        if self.law == "cubic":
            return z * (1 + sympy.Float(float(self.value("Lambda"))) * z**2)
        if self.law == "polynomial":
            return z + sum(sympy.Float(float(self.value(f"a{n}"))) * z**n for n in range(2, self._degree() + 1))
        if self.law == "expression":
            return parse_law(str(self.value("f")))
        return None

    def _degree(self) -> int:
        powers = [int(key[1:]) for key, value in self.values if value != 0.0]
        return max(powers, default=1)

    def describe(self, *, dimensionless: bool = False) -> str:
        """``cubic(k=1, Lambda=0.8)``; dimensionless: ``cubic(c=1.125, alpha=0.8)``."""
        names = {"k": "c", "Lambda": "alpha"} if dimensionless else {}
        values = ", ".join(
            f"{names.get(key, key)}={value if isinstance(value, str) else format(value, 'g')}" for key, value in self.values
        )
        return f"{self.law}({names.get('k', 'k')}={self.k:g}{', ' + values if values else ''})"


#: A comma that starts the next entry of the ``--spring`` form: at parenthesis depth 0 and
#: followed by ``KEY=`` (or by nothing), so that commas inside a formula stay in it.
_NEXT_ENTRY = re.compile(r"\s*(?:[A-Za-z_]\w*\s*=(?!=)|$)")


def _entries(text: str) -> list[str]:
    """``"k=1,f=atan(z)+z**3,L0=0.5"`` -> its KEY=VALUE entries (`_NEXT_ENTRY`)."""
    entries, start, depth = [], 0, 0
    for index, character in enumerate(text):
        depth += {"(": 1, ")": -1}.get(character, 0)
        if character == "," and depth == 0 and _NEXT_ENTRY.match(text, index + 1):
            entries.append(text[start:index])
            start = index + 1
    entries.append(text[start:])
    return [entry.strip() for entry in entries if entry.strip()]


def parse_spring(text: str) -> Spring:
    """``"cubic:k=1,Lambda=0.8,L0=0.5"`` (the ``--spring`` form) -> a physical `Spring`.

    Entries are split at commas followed by the next ``KEY=``, outside parentheses: a formula
    may hold commas (``expression:k=1,f=z+0.1*z**3,L0=0.5``; ``f=g(z, 1)`` is one entry).
    """
    law, _, rest = text.partition(":")
    law = law.strip()
    if law not in LAWS:
        raise ParameterError(
            f"spring law must be one of {', '.join(LAWS)} (as LAW:k=...,KEY=VALUE), got {text!r}", field="springs"
        )
    fields: dict[str, float | str] = {}
    for item in _entries(rest):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise ParameterError(f"spring entries must be KEY=VALUE, got {item!r} in {text!r}", field="springs")
        if key in fields:
            raise ParameterError(f"spring {key} must be given once, got it twice in {text!r}", field="springs")
        fields[key] = value.strip() if key in TEXT_KEYS else _number(key, value.strip())
    return spring_of(law, fields, where="spring")


def _number(key: str, value: str) -> float:
    try:
        return require_finite(f"spring {key}", value)
    except ParameterError as error:
        raise ParameterError(str(error), field="springs") from None


def spring_of(law: str, fields: Mapping[str, float | str], *, where: str) -> Spring:
    """A physical `Spring` from its law and keys (k and L0 among them), messages naming ``where``."""
    if "k" not in fields:
        given = f"only {', '.join(fields)}" if fields else "no keys"
        raise ParameterError(f"{where} k must be given (the stiffness at rest, N/m), got {given}", field="springs")
    values = tuple((key, value) for key, value in fields.items() if key not in ("k", "L0"))
    L0 = fields.get("L0")
    return Spring(law, float(fields["k"]), None if L0 is None else float(L0), values)


def is_paper_chain(springs: Sequence[Spring]) -> bool:
    """Two cubic springs: the paper's chain, whose parameters are lam, alpha1, alpha2."""
    return len(springs) == 2 and all(spring.law == "cubic" for spring in springs)


def paper_overrides(springs: Sequence[Spring]) -> dict[str, float]:
    """The physical ``--set`` names (k1, Lambda1, L10, k2, ...) of the paper's two cubic springs."""
    values = {}
    for index, (spring, length) in enumerate(zip(springs, rest_lengths(springs)), start=1):
        values.update({f"k{index}": spring.k, f"Lambda{index}": float(spring.value("Lambda")), f"L{index}0": length})
    return values


def rest_lengths(springs: Sequence[Spring]) -> tuple[float, ...]:
    """Each spring's L0, or an even share 1/N of the unit length where it gives none."""
    share = 1.0 / len(springs)
    return tuple(share if spring.L0 is None else spring.L0 for spring in springs)
