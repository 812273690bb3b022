"""What every service shares: the Zenoh contract, configuration, the service runtime, logging.

Nothing here imports a service; services import this package and talk to each other over Zenoh.
"""

from __future__ import annotations

__version__ = "0.1.0"
