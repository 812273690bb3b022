"""Which services exist in this installation, and how each one is started.

A service exists when its package has a Zenoh node (``services/<name>/node.py``); services not yet
built are simply absent, from ``imitate up`` and from ``imitate serve``.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable

from shared import keys


def available_services() -> list[str]:
    """Return the names of the services that can run, in start order (robot first)."""
    order = ("robot", "schema", "library", "planner", "vision")
    assert set(order) == set(keys.SERVICE_NAMES)
    return [name for name in order if _has_node(name)]


def _has_node(name: str) -> bool:
    # find_spec of a submodule imports its parent, which fails for a package not built yet.
    if importlib.util.find_spec(f"services.{name}") is None:
        return False
    return importlib.util.find_spec(f"services.{name}.node") is not None


def service_main(name: str) -> Callable[[list[str] | None], int]:
    """Return ``main(argv)`` of service ``name``.

    Raises:
        KeyError: when ``name`` is not an available service; the message lists those that are.
    """
    names = available_services()
    if name not in names:
        raise KeyError(f"no service {name!r}; available: {', '.join(names) or 'none'}")
    module = importlib.import_module(f"services.{name}.__main__")
    main: Callable[[list[str] | None], int] = module.main
    return main
