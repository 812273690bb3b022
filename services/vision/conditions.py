"""Named camera conditions for checking the body percept: seeded renders with known truth.

Each condition is a ``RenderConfig`` of 120 frames at 640x480 in front of a background cluttered
with boxes of the markers' hue families (``hard_scene``), plus one camera effect: light drift,
motion blur, noise with JPEG, occlusions or static same-coloured distractors. The seed picks the
letter the wrist writes, the clutter, shake and noise; ``plain`` is the renderer's default room.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from services.vision.hard_scene import SceneExtras
from services.vision.render import Distractor, MarkerOcclusion, RenderConfig

# Letters the wrist writes, one per seed (pbdlib, shipped with the project).
_LETTERS = "SCOWGJLMNPUVZ"
_CLUTTER = SceneExtras(marker_clutter=16)


def _base(seed: int, num_frames: int) -> RenderConfig:
    return RenderConfig(
        num_frames=num_frames, seed=seed, letter=_LETTERS[seed % len(_LETTERS)], extras=_CLUTTER
    )


def _with_extras(cfg: RenderConfig, **changes: Any) -> RenderConfig:
    return dataclasses.replace(cfg, extras=dataclasses.replace(cfg.extras, **changes))


def _plain(cfg: RenderConfig) -> RenderConfig:
    return dataclasses.replace(cfg, extras=SceneExtras())


def _clutter(cfg: RenderConfig) -> RenderConfig:
    return cfg


def _drift(cfg: RenderConfig) -> RenderConfig:
    # Brightness from 1.15 down to 0.6 while the light turns warmer (red up, blue down).
    lit = dataclasses.replace(cfg, gain_start=1.15, gain_end=0.6)
    return _with_extras(lit, white_balance_end=(0.8, 1.0, 1.2))


def _blur(cfg: RenderConfig) -> RenderConfig:
    return _with_extras(cfg, motion_blur_px=9.0)


def _noise_jpeg(cfg: RenderConfig) -> RenderConfig:
    return _with_extras(dataclasses.replace(cfg, noise_sigma=18.0), jpeg_quality=40)


def _occlusion(cfg: RenderConfig) -> RenderConfig:
    n = cfg.num_frames
    hidden = tuple(
        MarkerOcclusion(marker=name, start_frame=int(n * share), num_frames=8)
        for name, share in (("elbow", 0.3), ("wrist", 0.55), ("head", 0.75))
    )
    return dataclasses.replace(cfg, occlusions=hidden)


def _distractors(cfg: RenderConfig) -> RenderConfig:
    # Marker-sized discs of every marker colour, away from the arm (which is on the right).
    w, h = cfg.width_px, cfg.height_px
    places = ((0.08, 0.15), (0.2, 0.9), (0.04, 0.6), (0.3, 0.08), (0.2, 0.45))
    names = ("head", "neck", "shoulder", "elbow", "wrist")
    discs = tuple(
        Distractor(
            colour_of=name,
            u_px=fu * w,
            v_px=fv * h,
            start_frame=0,
            num_frames=cfg.num_frames,
            radius_px=cfg.marker_radius_px,
        )
        for name, (fu, fv) in zip(names, places, strict=True)
    )
    return dataclasses.replace(cfg, distractors=discs)


CONDITIONS = {
    "plain": _plain,
    "clutter": _clutter,
    "drift": _drift,
    "blur": _blur,
    "noise_jpeg": _noise_jpeg,
    "occlusion": _occlusion,
    "distractors": _distractors,
}


def condition_config(name: str, *, seed: int = 0, num_frames: int = 120) -> RenderConfig:
    """Return the render of condition ``name`` (one of ``CONDITIONS``) for ``seed``.

    Raises:
        KeyError: for an unknown condition, naming the known ones.
    """
    if name not in CONDITIONS:
        raise KeyError(f"no condition {name!r}; have {', '.join(CONDITIONS)}")
    return CONDITIONS[name](_base(seed, num_frames))
