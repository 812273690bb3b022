"""Which services exist in this installation, and how each one is started.

A service exists when its package has a Zenoh node (``services/<name>/node.py``) and the
third-party modules of its extra are installed, so a robot laptop with only
``pip install '.[robot]'`` sees just the robot. The check reads files and module specs only: it
imports no service package (their ``__init__`` may need numpy).
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from pathlib import Path

#: Start order (robot first, vision last) and the top-level modules each service's extra brings.
REQUIREMENTS: dict[str, tuple[str, ...]] = {
    "robot": ("serial",),
    "schema": ("numpy",),
    "library": ("numpy", "scipy"),
    # Plain Python but for its Rerun view: its extra is what places it on a machine, so a
    # robot laptop with only the robot's extra does not start a second planner.
    "planner": ("rerun",),
    "vision": ("numpy", "cv2"),
}

_SERVICES = Path(__file__).resolve().parent


def available_services() -> list[str]:
    """Return the names of the services that can run here, in start order."""
    return [name for name, needs in REQUIREMENTS.items() if _runnable(name, needs)]


def _runnable(name: str, needs: tuple[str, ...]) -> bool:
    if not (_SERVICES / name / "node.py").is_file():
        return False
    return all(importlib.util.find_spec(module) is not None for module in needs)


def has_module(name: str, module: str) -> bool:
    """True when ``services/<name>/<module>.py`` exists and the service can run here."""
    return name in available_services() and (_SERVICES / name / f"{module}.py").is_file()


def service_main(name: str) -> Callable[[list[str] | None], int]:
    """Return ``main(argv)`` of service ``name``.

    Raises:
        KeyError: when ``name`` is not an available service; the message lists those that are.
    """
    names = available_services()
    if name not in names:
        raise KeyError(f"no service {name!r} here; available: {', '.join(names) or 'none'}")
    module = importlib.import_module(f"services.{name}.__main__")
    main: Callable[[list[str] | None], int] = module.main
    return main
