"""Spring laws beyond the paper's cubic (issue 11, part 1): linear, soft cubic, polynomial and user laws.

Every law must be strictly increasing where it is used: `monotone_range` states where, and a law
that is not increasing at z = 0 is refused. Divided differences are formed without cancellation.
"""

from __future__ import annotations

import math
import pickle

import numba
import numpy as np
import pytest

from harness.cli import main
from harness.core import example_laws
from harness.core.chain_spec import parse_spring
from harness.core.errors import ParameterError
from harness.core.laws import (
    FunctionSpring,
    LinearSpring,
    PolynomialSpring,
    monotone_inverse,
)
from harness.core.springs import (
    CubicSpring,
    MonotoneSpringLaw,
    SpringLaw,
    force_range,
    is_odd,
    monotone_range,
)

EPS = np.finfo(float).eps
FENE = ("harness.core.example_laws:fene", "harness.core.example_laws:fene_slope")
ASYMMETRIC = (0.0, 1.0, 0.3, 1.0)  # f = z + 0.3 z^2 + z^3: f' = 1 + 0.6 z + 3 z^2 > 0 everywhere


def test_every_law_satisfies_both_protocols():
    laws = [
        CubicSpring(0.8),
        CubicSpring(-0.5),
        LinearSpring(),
        PolynomialSpring(ASYMMETRIC),
        FunctionSpring.from_expression("z + z**3"),
        FunctionSpring.from_import_path(*FENE),
    ]
    for law in laws:
        assert isinstance(law, SpringLaw) and isinstance(law, MonotoneSpringLaw), law


def test_soft_cubic_spring_is_monotone_below_one_over_sqrt_three_alpha_and_inverts_there():
    spring = CubicSpring(-0.5)
    bound = 1.0 / math.sqrt(1.5)
    assert spring.monotone_range() == (-bound, bound)
    assert spring.slope(bound) == pytest.approx(0.0, abs=4 * EPS)
    z = np.linspace(-0.999, 0.999, 201) * bound
    # The trigonometric root is well conditioned away from the bound, where z'(f) = 1/f' blows up:
    # measured 6.7e-16 relative on |z| < 0.9 of the bound, 1.9e-14 out to 0.999 of it.
    inner = np.abs(z) < 0.9 * bound
    assert np.max(np.abs(spring.elongation(spring.force(z))[inner] / z[inner] - 1.0)) < 4 * EPS
    assert all(spring.elongation(float(spring.force(zi))) == pytest.approx(zi, rel=1e-12) for zi in z)
    largest = force_range(spring)[1]
    assert largest == pytest.approx(2.0 / (3.0 * math.sqrt(1.5)), rel=4 * EPS)
    assert math.isnan(spring.elongation(1.01 * largest)) and np.isnan(spring.elongation(np.array([-1.01 * largest])))[0]


def test_hard_cubic_spring_keeps_the_sinh_root_bit_for_bit():
    spring = CubicSpring(0.8)
    s = math.sqrt(3.0 * 0.8)
    for f in (1e-8, 0.3, -2.0, 1e6):
        assert spring.elongation(f) == (2.0 / s) * math.sinh(math.asinh(1.5 * s * f) / 3.0)
    assert spring.monotone_range() == (-math.inf, math.inf)
    assert spring.polynomial_coefficients() == (0.0, 1.0, 0.0, 0.8)


def test_linear_spring_is_the_cubic_law_at_alpha_zero_operation_by_operation():
    linear, cubic = LinearSpring(), CubicSpring(0.0)
    z = np.array([-3.0, -1e-7, 0.0, 0.4, 7.5])
    for method in ("force", "slope", "curvature", "potential", "elongation"):
        assert np.array_equal(getattr(linear, method)(z), getattr(cubic, method)(z)), method
    assert linear.potential_divided_difference(0.3, -0.2) == cubic.potential_divided_difference(0.3, -0.2)


@pytest.mark.parametrize("alpha", [0.8, -0.5])
def test_polynomial_law_reproduces_the_cubic_law(alpha):
    cubic, polynomial = CubicSpring(alpha), PolynomialSpring((0.0, 1.0, 0.0, alpha))
    z = np.linspace(-0.8, 0.8, 33)
    for method in ("force", "slope", "curvature", "potential"):
        assert np.allclose(getattr(polynomial, method)(z), getattr(cubic, method)(z), rtol=4 * EPS, atol=0.0), method
    a, b = z, 0.5 * z[::-1] + 0.1
    for method in ("force_divided_difference", "potential_divided_difference"):
        # Same sums in another order: measured 2.2e-16 relative where the value is not ~0.
        assert np.allclose(getattr(polynomial, method)(a, b), getattr(cubic, method)(a, b), rtol=8 * EPS, atol=8 * EPS)
    # The bracketed Newton inverse against the closed form: measured 1.9e-16 relative (1 ulp).
    f = np.linspace(-0.5, 0.5, 41)
    assert np.allclose(polynomial.elongation(f), cubic.elongation(f), rtol=4 * EPS, atol=0.0)
    lo, hi = polynomial.monotone_range()
    assert (lo, hi) == pytest.approx(cubic.monotone_range(), rel=4 * EPS)


def test_monotone_inverse_solves_a_law_with_an_unbounded_range_from_its_linear_guess():
    law = PolynomialSpring(ASYMMETRIC)
    for target in (1e-12, 0.7, -0.7, 1e9, -1e9):
        z = monotone_inverse(law.force, law.slope, target, -math.inf, math.inf)
        assert law.force(z) == pytest.approx(target, rel=8 * EPS)


def test_expression_law_is_differentiated_by_sympy_and_matches_the_polynomial():
    expression = FunctionSpring.from_expression("z + 0.3*z**2 + z**3")
    polynomial = PolynomialSpring(ASYMMETRIC)
    z = np.linspace(-3.0, 3.0, 25)
    for method in ("force", "slope", "curvature"):
        assert np.allclose(getattr(expression, method)(z), getattr(polynomial, method)(z), rtol=4 * EPS, atol=4 * EPS)
    # Gauss-Kronrod of f against the closed form: measured 3.5e-16 relative.
    assert np.allclose(expression.potential(z), polynomial.potential(z), rtol=8 * EPS, atol=0.0)
    assert not expression.is_odd() and not polynomial.is_odd()
    assert FunctionSpring.from_expression("z + z**3").is_odd()


@pytest.mark.parametrize("gap", [1e-3, 1e-9, 0.0])
def test_divided_differences_of_a_user_law_have_no_cancellation(gap):
    # (P(a) - P(b)) / (a - b) formed directly loses 1/gap digits; the integral over the segment does not.
    user, cubic = FunctionSpring.from_expression("z + z**3"), CubicSpring(1.0)
    for a in (1e-4, 0.7, -2.0, 30.0):
        b = a * (1.0 - gap)
        # Measured 2.2e-16 relative at every gap and a.
        assert user.potential_divided_difference(a, b) == pytest.approx(cubic.potential_divided_difference(a, b), rel=8 * EPS)
        assert user.force_divided_difference(a, b) == pytest.approx(cubic.force_divided_difference(a, b), rel=8 * EPS)


def test_monotone_range_of_a_soft_law_is_where_its_slope_vanishes():
    bound = 1.0 / math.sqrt(1.5)
    # The scan of a user law ends at the root of f' to a few ulp (measured 3 ulp), the polynomial's
    # root-finder to 1 ulp.
    scanned = FunctionSpring.from_expression("z - 0.5*z**3").monotone_range()
    assert scanned == pytest.approx((-bound, bound), rel=16 * EPS)
    assert PolynomialSpring((0.0, 1.0, 0.0, -0.5)).monotone_range() == pytest.approx((-bound, bound), rel=4 * EPS)
    # A full polynomial: f' = 1 + 2 z - 3 z^2 vanishes at z = -1/3 and z = 1.
    assert PolynomialSpring((0.0, 1.0, 1.0, -1.0)).monotone_range() == pytest.approx((-1.0 / 3.0, 1.0), rel=4 * EPS)


def test_monotone_range_of_a_law_with_a_pole_ends_at_the_pole():
    fene = FunctionSpring.from_import_path(*FENE)
    assert fene.monotone_range() == pytest.approx((-2.0, 2.0), rel=4 * EPS)
    assert fene.is_odd()


def test_monotone_range_of_a_law_increasing_everywhere_ends_at_the_search_bound():
    law = FunctionSpring.from_import_path(
        "harness.core.example_laws:tanh_like", "harness.core.example_laws:tanh_like_slope", search_bound=50.0
    )
    assert law.monotone_range() == (-50.0, 50.0)
    assert PolynomialSpring(ASYMMETRIC).monotone_range() == (-math.inf, math.inf)


@pytest.mark.parametrize(
    "make, slope_at_zero",
    [
        (lambda: PolynomialSpring((0.0, -1.0, 0.0, 1.0)), "-1"),
        (lambda: PolynomialSpring((0.0, 0.0, 0.0, 1.0)), "0"),
        (lambda: FunctionSpring.from_expression("z**3"), "0"),
        (lambda: FunctionSpring.from_expression("-z + z**3"), "-1"),
    ],
)
def test_a_law_not_increasing_at_zero_is_refused(make, slope_at_zero):
    with pytest.raises(ParameterError, match=rf"must be strictly increasing at z = 0 .*got f'\(0\) = {slope_at_zero}"):
        make()


def test_a_non_monotone_polynomial_states_where_it_is_increasing():
    with pytest.raises(ParameterError, match=r"f' > 0 only on \(-inf, -0.57735\), \(0.57735, inf\)"):
        PolynomialSpring((0.0, -1.0, 0.0, 1.0))


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: PolynomialSpring((0.1, 1.0)), "a_0 must be 0"),
        (lambda: FunctionSpring.from_expression("1 + z"), r"f\(0\) = 0"),
        (lambda: FunctionSpring.from_expression("z + k*z**3"), "must not contain the name 'k'"),
        (lambda: FunctionSpring.from_import_path("harness.core.example_laws:nothing", FENE[1]), "importable"),
        (lambda: FunctionSpring.from_import_path("fene", FENE[1]), "'module:function'"),
    ],
)
def test_malformed_laws_are_refused_with_the_field_named(make, message):
    with pytest.raises(ParameterError, match=message):
        make()


def test_example_laws_compile_with_numba_and_agree_with_python():
    for name in ("fene", "fene_slope", "tanh_like", "tanh_like_slope"):
        function = getattr(example_laws, name)
        assert numba.njit(function)(0.1) == pytest.approx(function(0.1), rel=2 * EPS)
    force, slope = FunctionSpring.from_import_path(*FENE).native_functions()
    assert force(1.0) == example_laws.fene(1.0) and slope(1.0) == example_laws.fene_slope(1.0)
    expression_force, _ = FunctionSpring.from_expression("z + 0.3*z**2 + z**3").native_functions()
    assert expression_force(2.0) == pytest.approx(2.0 + 1.2 + 8.0, rel=2 * EPS)


def _uncompilable(z: float) -> float:
    """f = z, through a builtin numba has no nopython form for."""
    return z * len(object.__repr__(z)) / len(object.__repr__(z))


def _unit_slope(z: float) -> float:
    return 1.0


def _importing(z: float) -> float:
    """f = z, through an import numba has no bytecode for (its UnsupportedBytecodeError is no NumbaError)."""
    import math

    return math.fabs(1.0) * z


@pytest.mark.parametrize("force", [_uncompilable, _importing])
def test_a_law_numba_cannot_compile_is_refused_naming_the_function(force):
    law = FunctionSpring(force, _unit_slope)
    with pytest.raises(ParameterError, match=rf"{force.__name__} must be a function numba can compile") as refused:
        law.native_functions()
    assert refused.value.field == "springs"


def _exploding(z: float) -> float:
    raise RuntimeError("my law exploded")


def test_a_user_law_that_raises_is_refused_naming_the_law_the_function_and_its_message():
    with pytest.raises(ParameterError, match=r"spring law mine: its force function test_spring_laws\._exploding raised "
                       r"RuntimeError: my law exploded \(at z = 0\.0\)") as refused:
        FunctionSpring(_exploding, _unit_slope, name="mine")
    assert refused.value.field == "springs"


def _complex_force(z: float) -> complex:
    return z + 1j * z**3


def test_a_user_law_with_complex_values_is_refused_as_not_real():
    with pytest.raises(ParameterError, match="must be real"):
        FunctionSpring(_complex_force, _unit_slope)


def _cubic_half(z: float) -> float:
    return z + 0.5 * z**3


def _wrong_slope(z: float) -> float:
    return 5.0


def _cubic_half_slope(z: float) -> float:
    return 1.0 + 1.5 * z**2


def test_a_slope_that_is_not_the_derivative_of_the_force_is_refused_with_both_values():
    # f = z + 0.5 z^3 with f' given as 5: off by ~4 at every point, the tolerance is ~1e-9.
    with pytest.raises(ParameterError, match=r"at z = -0\.0123 the slope function .*_wrong_slope gives 5\.0, a central "
                       r"difference of the force function .*_cubic_half 1\.0002") as refused:
        FunctionSpring(_cubic_half, _wrong_slope)
    assert refused.value.field == "springs"
    # The true slope passes; so do laws with a pole near or at a checked point (FENE; a pole at
    # 0.8765, where the difference resolves nothing and gives no verdict), and a formula that
    # rounds on the unit scale rather than on |f| (exp(z) - 1 near 0).
    FunctionSpring(_cubic_half, _cubic_half_slope)
    FunctionSpring.from_import_path(*FENE)
    for expression in ("z/(1 - z/0.8765)**2", "exp(z) - 1", "tanh(50*z)", "1e-8*z + 1e-8*z**3"):
        FunctionSpring.from_expression(expression)


def test_a_slope_off_by_one_part_in_a_million_is_refused():
    # The difference's own error bound (truncation + round-off) is ~1e-10 relative here, so a
    # slope wrong in the sixth digit cannot hide in it.
    with pytest.raises(ParameterError, match="derivative of its force"):
        FunctionSpring(_cubic_half, lambda z: _cubic_half_slope(z) * (1.0 + 1e-6))


@pytest.mark.parametrize(
    "expression, unsupported",
    [("z + sqrt(z**2)*z", "Abs"), ("z + sqrt(z**2)", "Abs")],
)
def test_an_expression_not_smooth_at_zero_is_refused_naming_what_is_unsupported(expression, unsupported):
    # sqrt(z**2) is Abs(z) for real z; its derivatives bring sign and DiracDelta, which cannot run.
    with pytest.raises(ParameterError, match=rf"must be smooth at 0 .*got {unsupported}"):
        FunctionSpring.from_expression(expression)


@pytest.mark.parametrize(
    "expression, message",
    [
        ("z + Abs(z)*z", r"the function 'Abs' \(it must be smooth at 0\)"),
        ("z + I*z**3", r"the name 'I' \(it must be real\)"),
        ("z + 1j*z**3", r"the complex number '1j' \(it must be real\)"),
        ("z + sqrt(-1)*z**3", r"'sqrt\(-1\)', which is not a finite real number"),
        ("z^3", r"use \*\* for powers"),
    ],
)
def test_an_expression_outside_the_smooth_real_grammar_is_refused_naming_the_token(expression, message):
    with pytest.raises(ParameterError, match=message) as refused:
        FunctionSpring.from_expression(expression)
    assert refused.value.field == "springs"


def test_an_expression_law_uses_pi_and_smooth_functions_and_keeps_its_numbers():
    law = FunctionSpring.from_expression("z + 0.1*z**3 + atan(z)**3/pi")
    for z in (0.3, -1.2):
        assert law.force(z) == pytest.approx(z + 0.1 * z**3 + math.atan(z) ** 3 / math.pi, rel=4 * EPS)
    # A float literal is the double Python reads: 0.1 is exactly float 0.1 in the law.
    assert law.force(1.0) == pytest.approx(1.0 + 0.1 + math.atan(1.0) ** 3 / math.pi, rel=2 * EPS)


def test_user_laws_pickle_for_process_pools():
    for law in (FunctionSpring.from_expression("z + 0.3*z**2 + z**3"), FunctionSpring.from_import_path(*FENE)):
        copy = pickle.loads(pickle.dumps(law))
        assert copy.force(0.7) == law.force(0.7) and copy.describe() == law.describe()


def test_a_plain_protocol_law_is_taken_as_increasing_everywhere_and_not_odd():
    class Plain:
        def force(self, z):
            return z

        slope = curvature = potential = elongation = force

        def force_divided_difference(self, a, b):
            return 1.0

        potential_divided_difference = force_divided_difference

    assert isinstance(Plain(), SpringLaw) and not isinstance(Plain(), MonotoneSpringLaw)
    assert monotone_range(Plain()) == (-math.inf, math.inf) and not is_odd(Plain())


# --- the same refusals through the command line: exit 2, one line, no output (issue 15 rows 4-8) --


@pytest.mark.parametrize(
    "spring, words",
    [
        # Row 4: increasing, but Abs is not smooth at 0 (its derivatives are sign and DiracDelta).
        ("expression:k=1,f=z+Abs(z)*z", ("'Abs'", "smooth at 0")),
        ("expression:k=1,f=z+sqrt(z**2)*z", ("smooth at 0", "Abs")),
        # Row 5: a complex law.
        ("expression:k=1,f=z+I*z**3", ("'I'", "must be real")),
        # Row 6: a user law that raises: the law, the function and its message.
        ("user:k=1,force=test_spring_laws:_exploding,slope=test_spring_laws:_unit_slope",
         ("test_spring_laws:_exploding", "test_spring_laws._exploding", "RuntimeError: my law exploded")),
        # Row 7: numba cannot compile it (UnsupportedBytecodeError, which is not a NumbaError).
        ("user:k=1,force=test_spring_laws:_importing,slope=test_spring_laws:_unit_slope",
         ("test_spring_laws._importing", "must be a function numba can compile")),
        # Row 8: force z + 0.5 z^3 with slope 5.
        ("user:k=1,force=test_spring_laws:_cubic_half,slope=test_spring_laws:_wrong_slope",
         ("_wrong_slope gives 5.0", "derivative of its force")),
    ],
)
def test_a_bad_law_on_the_command_line_is_one_line_and_exit_2(spring, words, tmp_path, capsys):
    out = tmp_path / "out"
    arguments = ["run", "oscillator", "--spring", spring, "--spring", "linear:k=1", "--set", "z0=0.1", "--set", "v0=0",
                 "--periods", "1", "--out", str(out)]
    assert main(arguments) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("harness: error: "), captured.err
    assert all(word in lines[0] for word in words), lines[0]
    assert not out.exists()


@pytest.mark.parametrize(
    "text, f, L0",
    [
        ("expression:k=1,f=z+0.1*z**3,L0=0.5", "z+0.1*z**3", 0.5),
        ("expression:k=1, f = atan(z) + z**3 , L0=0.5", "atan(z) + z**3", 0.5),
        ("expression:k=1,f=z+0.1*z**3,", "z+0.1*z**3", None),
    ],
)
def test_a_comma_splits_spring_entries_only_before_the_next_key(text, f, L0):
    spring = parse_spring(text)
    assert spring.value("f") == f and spring.L0 == L0


def test_a_comma_inside_a_call_is_not_a_new_entry():
    # atan(z, 1) stays one formula, which the grammar then refuses for its two arguments.
    with pytest.raises(ParameterError, match=r"the call 'atan\(z, 1\)' \(atan\(\) takes one argument") as refused:
        parse_spring("expression:k=1,f=atan(z, 1),L0=0.5")
    assert refused.value.field == "springs"
    with pytest.raises(ParameterError, match=r"spring k must be given .*got only f, L0") as refused:
        parse_spring("expression:f=z,L0=0.5")
    assert "--spring" not in str(refused.value)


def _right_near_zero(z: float) -> float:
    """The slope of _cubic_half for |z| < 1, and wrong (by 1) beyond: only a check out there sees it."""
    return _cubic_half_slope(z) + (1.0 if abs(z) > 1.0 else 0.0)


def test_a_slope_wrong_only_far_out_is_refused_where_the_motion_goes():
    law = FunctionSpring(_cubic_half, _right_near_zero)  # right at every construction point (|z| < 1)
    law.check_slope([0.3, -0.7])
    with pytest.raises(ParameterError, match=r"at z = 1\.5 the slope function .*_right_near_zero gives 5\.375, a central difference .* 4\.375"):
        law.check_slope([0.3, 1.5])


def test_a_run_whose_motion_reaches_a_wrong_slope_is_refused_before_computing(tmp_path, capsys):
    # One spring, so its elongation is x: the motion from z0 = 1.5 at rest spans [-1.5, 1.5],
    # beyond the construction checks (|z| < 1); the run checks its own range first.
    law = "user:k=1,force=test_spring_laws:_cubic_half,slope=test_spring_laws:_right_near_zero"
    arguments = ["run", "oscillator", "--spring", law, "--periods", "2", "--out", str(tmp_path / "out")]
    assert main([*arguments, "--set", "z0=1.5", "--set", "v0=0"]) == 2
    line = capsys.readouterr().err.strip()
    assert "_right_near_zero" in line and "derivative of its force" in line and len(line.splitlines()) == 1, line
    assert not (tmp_path / "out").exists()
