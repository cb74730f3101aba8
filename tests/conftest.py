"""Shared fixtures. Importing sag_app first selects headless EGL rendering for MuJoCo."""

from __future__ import annotations

import sag_app  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
