"""Validators of user input: each returns the value as a float or raises naming the field and its range."""

from __future__ import annotations

import math
import os

from harness.core.errors import HarnessInputError, OptionError, ParameterError


def require_finite(name: str, value: float, error: type[HarnessInputError] = ParameterError) -> float:
    """Return ``value`` as a float, or raise ``error`` if it is not a finite real number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise error(f"{name} must be a finite real number, got {value!r}", field=name) from None
    if not math.isfinite(number):
        raise error(f"{name} must be a finite real number, got {value!r}", field=name)
    return number


def require_finite_fields(instance, names) -> None:
    """Make each named field of a frozen dataclass a finite float, or raise naming it."""
    for name in names:
        object.__setattr__(instance, name, require_finite(name, getattr(instance, name)))


#: The shortest run: one period, the window of the first-period errors. Below it the energy
#: drift and the amplitude of a fraction of a swing say nothing. (A measured period needs two
#: upward crossings, about two periods: shorter runs report it as n/a.)
MIN_PERIODS = 1.0
MAX_PERIODS = 1e4


def require_run_length(periods: float) -> float:
    """A run's length in periods: in [`MIN_PERIODS`, `MAX_PERIODS`]."""
    number = require_finite("periods", periods, OptionError)
    if not MIN_PERIODS <= number <= MAX_PERIODS:
        raise OptionError(
            f"periods must be in [{MIN_PERIODS:g}, {MAX_PERIODS:g}] (one period at least: the first-period "
            f"window), got {periods!r}",
            field="periods",
        )
    return number


def require_positive(name: str, value: float) -> float:
    number = require_finite(name, value)
    if number <= 0.0:
        raise ParameterError(f"{name} must be > 0, got {value!r}", field=name)
    return number


def require_nonnegative(name: str, value: float) -> float:
    number = require_finite(name, value)
    if number < 0.0:
        raise ParameterError(f"{name} must be >= 0 (hard springs, paper Section 2), got {value!r}", field=name)
    return number


def require_open_unit(name: str, value: float) -> float:
    number = require_finite(name, value)
    if not 0.0 < number < 1.0:
        raise ParameterError(f"{name} must be in (0, 1), got {value!r}", field=name)
    return number


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def require_process_count(name: str, value: object) -> int:
    """A count of worker processes (``jobs``, ``workers``): a whole number >= 1, or `OptionError`."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise OptionError(f"{name} must be a whole number >= 1, got {value!r}", field=name)
    return value
