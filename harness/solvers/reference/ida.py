"""The oscillator's semi-explicit index-1 DAE, eqs. (5)-(7), solved by SUNDIALS IDA.

State y = (x, v, z2): x and v are differential, z2 is algebraic and z1 = x - z2::

    0 = x' - v
    0 = v' + (1 + lam) f2(z2)
    0 = f1(x - z2) - lam f2(z2),        f_i(z) = z (1 + alpha_i z^2).

Unlike the reference integrator (harness.solvers.reference.oscillator), which takes the chain force as its
coordinate so that the balance holds by construction, IDA keeps the balance as an equation and
meets it to its Newton tolerance (~rtol |F|) at every step: an independent check of that
reduction, and a variable-order BDF benchmark against its DOP853.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from harness.systems.oscillator.params import OscillatorParams
from harness.core.springs import SeriesChain
from harness.core.trajectory import Trajectory

# IDA's step budget applies per output interval and t_eval may be coarse (two points over many
# periods): far above what a run needs (~3e3 steps per period at rtol = 1e-13), finite so a
# runaway integration still stops.
MAX_STEPS_PER_OUTPUT = 10_000_000


@dataclasses.dataclass(frozen=True)
class IdaResult:
    """An IDA trajectory and its cost.

    Attributes
    ----------
    trajectory : Trajectory
        source "ida", signals z1, z2, x, v on t_eval.
    nfev : int
        Residual evaluations (IDAGetNumResEvals). The Jacobian is analytic, so this is every
        call of the residual function.
    njev : int
        Jacobian evaluations (IDAGetNumJacEvals).
    """

    trajectory: Trajectory
    nfev: int
    njev: int


def consistent_initial_state(params: OscillatorParams, x0: float, v0: float) -> tuple[np.ndarray, np.ndarray]:
    """(y0, yp0) of the DAE at tau = 0, consistent with the balance and its derivative.

    Parameters
    ----------
    params : OscillatorParams
        The system.
    x0, v0 : float
        Initial body displacement and velocity.

    Returns
    -------
    y0, yp0 : ndarray, shape (3,)
        y0 = (x0, v0, z2) with f1(x0 - z2) = lam f2(z2); yp0 = (v0, -(1+lam) f2(z2), r2 v0) with
        r2 = dz2/dx = f1'(z1) / (f1'(z1) + lam f2'(z2)), the balance differentiated along x.
    """
    lam, alpha1, alpha2 = params.lam, params.alpha1, params.alpha2
    x0, v0 = float(x0), float(v0)
    _, (_, z2) = SeriesChain.cubic(params.stiffnesses, params.alphas).split(x0)
    # The split balances the chain with its own z1 and force; one Newton step on IDA's residual,
    # with z1 = x0 - z2, leaves y0 consistent to round-off however the split rounds. The step
    # is itself at round-off, so the slopes stay valid for r2.
    z1 = x0 - z2
    slope1 = 1.0 + 3.0 * alpha1 * z1 * z1
    slope2 = 1.0 + 3.0 * alpha2 * z2 * z2
    z2 += (z1 * (1.0 + alpha1 * z1 * z1) - lam * z2 * (1.0 + alpha2 * z2 * z2)) / (slope1 + lam * slope2)
    z1 = x0 - z2
    f2 = z2 * (1.0 + alpha2 * z2 * z2)
    r2 = slope1 / (slope1 + lam * slope2)
    y0 = np.array([x0, v0, z2], dtype=float)
    yp0 = np.array([v0, -(1.0 + lam) * f2, r2 * v0], dtype=float)
    return y0, yp0


def solve_oscillator_ida(
    params: OscillatorParams,
    *,
    x0: float,
    v0: float,
    t_eval: np.ndarray,
    rtol: float = 1e-11,
    atol: float = 1e-13,
) -> IdaResult:
    """Integrate eqs. (5)-(7) with IDA from (x0, v0) at tau = 0; return samples and cost.

    Parameters
    ----------
    params : OscillatorParams
        The system (lam, alpha1, alpha2).
    x0, v0 : float
        Initial body displacement and velocity at tau = 0.
    t_eval : ndarray, shape (n,)
        Output times, strictly increasing, t_eval[0] >= 0 and t_eval[-1] > 0.
    rtol, atol : float
        IDA's relative and absolute tolerances, applied to all of x, v, z2.

    Returns
    -------
    IdaResult
        The trajectory (z1, z2, x, v on t_eval) and the residual/Jacobian evaluation counts.

    Raises
    ------
    ValueError
        If t_eval is not a strictly increasing 1-D array in [0, inf) ending at > 0.
    RuntimeError
        If IDA fails; the message is IDA's.
    ModuleNotFoundError
        If scikit-sundae is not installed (the ``ida`` extra); the message says how to install it.
    """
    try:
        from sksundae.ida import IDA
    except ModuleNotFoundError as error:
        # IDA is an extra (only `harness bench` and the tests use it): say how to get it.
        raise ModuleNotFoundError(
            "SUNDIALS IDA (scikit-sundae) is not installed; it is an optional dependency of harness: "
            "pip install 'harness[ida]'",
            name=error.name,
        ) from None

    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or t_eval.size == 0 or t_eval[0] < 0.0 or t_eval[-1] <= 0.0 or np.any(np.diff(t_eval) <= 0.0):
        raise ValueError("t_eval must be a strictly increasing 1-D array in [0, inf) ending at > 0")

    lam, alpha1, alpha2 = params.lam, params.alpha1, params.alpha2
    mass_force = 1.0 + lam

    # The residual is the inner loop: tolist() turns the three entries into Python floats in one
    # call, about half the cost of indexing numpy scalars one by one.
    def residual(t: float, y: np.ndarray, yp: np.ndarray, res: np.ndarray) -> None:
        x, v, z2 = y.tolist()
        xp, vp, _ = yp.tolist()
        z1 = x - z2
        f2 = z2 * (1.0 + alpha2 * z2 * z2)
        res[0] = xp - v
        res[1] = vp + mass_force * f2
        res[2] = z1 * (1.0 + alpha1 * z1 * z1) - lam * f2

    # Analytic dF/dy + cj dF/dyp: SUNDIALS' difference quotient would cost three residual calls
    # per Jacobian, uncounted in nfev. Entries never written stay zero (the buffer persists).
    def jacobian(t: float, y: np.ndarray, yp: np.ndarray, res: np.ndarray, cj: float, jac: np.ndarray) -> None:
        x, _, z2 = y.tolist()
        z1 = x - z2
        slope1 = 1.0 + 3.0 * alpha1 * z1 * z1
        slope2 = 1.0 + 3.0 * alpha2 * z2 * z2
        jac[0, 0] = cj
        jac[0, 1] = -1.0
        jac[1, 1] = cj
        jac[1, 2] = mass_force * slope2
        jac[2, 0] = slope1
        jac[2, 2] = -slope1 - lam * slope2

    y0, yp0 = consistent_initial_state(params, x0, v0)

    # IDA.solve starts at tspan[0] and, given only two times, returns its internal steps
    # instead: prepend tau = 0 if needed and pad a two-point span with its midpoint. In
    # IDA_NORMAL mode output times are interpolated, so extra ones do not change the steps.
    tspan = t_eval if t_eval[0] == 0.0 else np.concatenate(([0.0], t_eval))
    if tspan.size == 2:
        tspan = np.array([0.0, 0.5 * tspan[1], tspan[1]])
    solver = IDA(
        residual,
        jacfn=jacobian,
        algebraic_idx=[2],
        rtol=rtol,
        atol=atol,
        max_num_steps=MAX_STEPS_PER_OUTPUT,
    )
    solution = solver.solve(tspan, y0, yp0)
    if not solution.success:
        raise RuntimeError(f"IDA failed at tau = {float(solution.t[-1])!r}: {solution.message}")

    y = solution.y[np.searchsorted(tspan, t_eval)]
    x, v, z2 = y[:, 0].copy(), y[:, 1].copy(), y[:, 2].copy()
    trajectory = Trajectory(source="ida", t=t_eval, signals={"z1": x - z2, "z2": z2, "x": x, "v": v})
    return IdaResult(trajectory=trajectory, nfev=int(solution.nfev), njev=int(solution.njev))

