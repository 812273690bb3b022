"""One constant-velocity Kalman track per marker: predict, gate, correct, coast.

The two image axes have the same dynamics and noise, so they share one 2x2 covariance
``[[p00, p01], [p01, p11]]`` (position, velocity) and one gain: the filter is exact and costs a
few float operations, which matters at hundreds of frames per second.

States: ``tentative`` (seen fewer than ``confirm_hits`` times in a row), ``tracked`` (seen this
frame), ``coasting`` (not seen, moving on its prediction, confidence decaying) and ``missing``
(not seen for more than ``max_coast_frames``; the next plausible blob starts a new track).

Confidence says how near the truth the reported position is likely to be: a measured track
takes its blob's confidence (shape quality and body consistency, ``body``), a tentative one
stays below 0.5, and a coasting one starts below 0.5 (a prediction is a guess) and decays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from services.vision.config import TrackerConfig

TrackStatus = Literal["tentative", "tracked", "coasting", "missing"]


@dataclass(slots=True)
class Track:
    """The state of one marker's track, pixels and pixels per second."""

    name: str
    track_id: int
    u_px: float
    v_px: float
    du_px_s: float
    dv_px_s: float
    p00: float
    p01: float
    p11: float
    status: TrackStatus = "tentative"
    hits: int = 1
    misses: int = 0
    confidence: float = 0.5
    area_px: float = 0.0
    # True when a blob was associated in the current frame.
    measured: bool = True

    @property
    def active(self) -> bool:
        """True while the track has a position worth reporting (not missing)."""
        return self.status != "missing"


def start_track(
    name: str, track_id: int, uv_px: tuple[float, float], *, cfg: TrackerConfig
) -> Track:
    """Return a new tentative track at a first measurement, at rest."""
    r2 = cfg.measurement_sigma_px**2
    return Track(
        name=name,
        track_id=track_id,
        u_px=uv_px[0],
        v_px=uv_px[1],
        du_px_s=0.0,
        dv_px_s=0.0,
        p00=r2,
        p01=0.0,
        p11=cfg.initial_speed_sigma_px_s**2,
        status="tracked" if cfg.confirm_hits <= 1 else "tentative",
        confidence=1.0 if cfg.confirm_hits <= 1 else cfg.tentative_confidence,
    )


def predict(track: Track, dt_secs: float, cfg: TrackerConfig) -> None:
    """Move the track ``dt_secs`` ahead on its velocity and grow its covariance (in place)."""
    if not track.active:
        return
    track.u_px += track.du_px_s * dt_secs
    track.v_px += track.dv_px_s * dt_secs
    q = cfg.acceleration_sigma_px_s2**2
    p00, p01, p11 = track.p00, track.p01, track.p11
    track.p00 = p00 + 2.0 * dt_secs * p01 + dt_secs**2 * p11 + q * dt_secs**4 / 4.0
    track.p01 = p01 + dt_secs * p11 + q * dt_secs**3 / 2.0
    track.p11 = p11 + q * dt_secs**2
    track.measured = False


def gate_distance(track: Track, uv_px: tuple[float, float], cfg: TrackerConfig) -> float | None:
    """Return the squared Mahalanobis distance of a measurement, or None outside the gate."""
    du, dv = uv_px[0] - track.u_px, uv_px[1] - track.v_px
    d2_px = du * du + dv * dv
    d2 = d2_px / (track.p00 + cfg.measurement_sigma_px**2)
    if d2 <= cfg.gate_chi2 or d2_px <= cfg.min_gate_px**2:
        return d2
    return None


def correct(
    track: Track, uv_px: tuple[float, float], cfg: TrackerConfig, *, sigma_px: float | None = None
) -> None:
    """Fuse one position measurement into the track (in place).

    Args:
        track: the track, already predicted to this frame.
        uv_px: the measured position, pixels.
        cfg: tracker settings.
        sigma_px: the measurement's standard deviation; ``measurement_sigma_px`` when None.
    """
    r2 = (sigma_px if sigma_px is not None else cfg.measurement_sigma_px) ** 2
    s = track.p00 + r2
    k0, k1 = track.p00 / s, track.p01 / s
    du, dv = uv_px[0] - track.u_px, uv_px[1] - track.v_px
    track.u_px += k0 * du
    track.v_px += k0 * dv
    track.du_px_s += k1 * du
    track.dv_px_s += k1 * dv
    p00, p01, p11 = track.p00, track.p01, track.p11
    track.p00 = (1.0 - k0) * p00
    track.p01 = (1.0 - k0) * p01
    track.p11 = p11 - k1 * p01


def record_hit(
    track: Track, area_px: float, cfg: TrackerConfig, *, confidence: float = 1.0
) -> None:
    """Count a frame in which the track was measured with a blob of this confidence (in place)."""
    track.measured = True
    track.misses = 0
    track.hits += 1
    track.area_px = area_px
    if track.status != "tentative" or track.hits >= cfg.confirm_hits:
        track.status = "tracked"
        track.confidence = confidence


def record_miss(track: Track, cfg: TrackerConfig) -> None:
    """Count a frame without a measurement: coast, decay, or give up (in place)."""
    track.measured = False
    if not track.active:
        return
    track.misses += 1
    track.confidence = min(track.confidence, cfg.coast_confidence) * cfg.confidence_decay
    track.du_px_s *= cfg.coast_velocity_decay
    track.dv_px_s *= cfg.coast_velocity_decay
    if track.status == "tentative" or track.misses > cfg.max_coast_frames:
        # A tentative track that misses was probably noise; drop it at once.
        track.status = "missing"
        track.confidence = 0.0
        track.du_px_s = track.dv_px_s = 0.0
    else:
        track.status = "coasting"
