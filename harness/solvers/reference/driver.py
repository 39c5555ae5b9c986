"""What every reference solve shares: the tolerance, the step cap and scipy's DOP853 driver."""

from __future__ import annotations

from scipy import integrate

#: Default relative tolerance; DOP853 then holds energy to ~1e-13 over 10 periods (test_reference).
REFERENCE_RTOL = 1e-12
#: Steps per exact period at least (the step cap): 64 left energy errors of 1e-10 at x0 = 3,
#: Fig. 2(a) springs; 128 gives 8e-12 (tests/test_reference.py).
MIN_STEPS_PER_PERIOD = 128


def integrate_dop853(rhs, y0, t_end: float, *, rtol: float, atol: float, max_step: float):
    """scipy's DOP853 from tau = 0 with dense output: (dense solution, nfev); raises on failure."""
    result = integrate.solve_ivp(
        rhs, (0.0, t_end), y0, method="DOP853", rtol=rtol, atol=atol, max_step=max_step, dense_output=True
    )
    if not result.success:
        raise RuntimeError(f"reference integration failed: {result.message}")
    return result.sol, result.nfev
