"""The check that no MuJoCo passive callback is left installed (process-global state)."""

import mujoco

from harness.solvers.mujoco import callback


def assert_nothing_installed() -> None:
    assert callback.installed_callback_count() == 0
    assert mujoco.get_mjcb_passive() is None
