"""The MJCF models, installed as ``harness.models`` (``[tool.setuptools.package-dir]`` in
pyproject.toml maps this folder there); `harness.solvers.mujoco.engine.model_path` loads them
through ``importlib.resources``."""
