"""The body percept (vision service): coloured markers to the demonstrator and an arm target.

Pure modules (no Zenoh, no Rerun): ``sources`` (frames), ``detect`` (colour blobs),
``calibrate`` (learn colours), ``tracking`` and ``body`` (marker tracks, body model),
``correspondence`` (paper eq. 3-10), ``objects`` (bearings and distances), ``pipeline``
(``process_frame`` and ``track``), ``results`` (what a frame gives), ``render`` with ``scene``
and ``truth`` (synthetic demonstrations with ground truth), ``bench`` (the benchmark).
"""

from __future__ import annotations
