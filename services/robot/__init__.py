"""Robot service: Pioneer 2-DX + Pioneer Arm over ARCOS (pyserial), and its simulator.

Light on purpose: only the standard library and pyserial (Zenoh and msgspec come with the node
layer), so it installs on an old robot laptop. No numpy.
"""

from __future__ import annotations
