"""Configuration of the movement library: segmentation, features, matching, templates, storage.

Every threshold of the paper (eq. 24-26), the initial cluster sigma lambda and the choices that go
beyond the paper are here, with defaults measured on the data sets of shared/data by the
procedure in services/library/README.md ("How the defaults were chosen").
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shared.config import require

FEATURE_MODES = ("resampled", "paper")
LOCAL_DISTANCES = ("sum", "product")
PROJECTIONS = ("auto", "xy", "yz", "xz")
CALIBRATIONS = ("label", "pooled", "fixed")


@dataclass(frozen=True)
class SegmentationConfig:
    """How a continuous hand stream is cut into movements."""

    # Hand speed (m/s) above which a movement starts.
    start_speed_m_per_s: float = 0.05
    # Hand speed (m/s) below which the hand counts as resting (lower than start: hysteresis).
    # Above the percept's own jitter on a resting hand (median 0.02 m/s at 30 fps on the
    # rendered demonstrator, where 0.02 never saw a rest and cut nothing); README, experiments.
    stop_speed_m_per_s: float = 0.04
    # A rest at least this long ends the movement.
    pause_secs: float = 0.4
    # No sample for longer than this is a gap of the target stream (the pen lifted, the hand
    # out of view), not a rest: the speed across it is no hand speed (30 Hz frames: 8 missed).
    gap_secs: float = 0.25
    # Strokes separated by a gap up to this long are one movement, joined (the path runs on
    # from where one stroke ended to where the next began, as multi-stroke letters are drawn);
    # a longer gap ends the movement at its last sample before the gap.
    max_gap_secs: float = 1.5
    # Movements shorter than this are dropped as twitches.
    min_duration_secs: float = 0.2
    # Movements with fewer points than this are dropped.
    min_points: int = 5
    # Finished movements kept in memory for deferred imitation (oldest dropped first).
    memory_size: int = 32

    def __post_init__(self) -> None:
        require(self.start_speed_m_per_s > 0, "start_speed_m_per_s must be > 0")
        require(
            0 <= self.stop_speed_m_per_s <= self.start_speed_m_per_s,
            "stop_speed_m_per_s must be in [0, start_speed_m_per_s]",
        )
        require(self.pause_secs > 0, "pause_secs must be > 0")
        require(self.gap_secs > 0, "gap_secs must be > 0")
        require(self.max_gap_secs >= self.gap_secs, "max_gap_secs must be >= gap_secs")
        require(self.min_duration_secs >= 0, "min_duration_secs must be >= 0")
        require(self.min_points >= 2, "min_points must be >= 2")
        require(self.memory_size >= 1, "memory_size must be >= 1")


@dataclass(frozen=True)
class FeatureConfig:
    """From raw points to the feature sequence ``[x, y, theta]``."""

    # Points along the arc after resampling the spline (48: sharper corners than 32, for
    # novelty detection, at about half the cost of 64).
    resample_points: int = 48
    # "resampled": every resampled point is a feature (default, measured best);
    # "paper": only the points picked by eq. 13-16.
    feature_mode: str = "resampled"
    # Hysteresis of the eq. 16 turn test in "paper" mode (radians); 0 is the paper's rule.
    paper_min_turn_rad: float = 0.1
    # Smoothing of the position spline (penalty of a smoothing spline on positions scaled to a
    # unit box, parameter = chord length in [0, 1]); 0 interpolates the points exactly.
    smoothing: float = 0.0
    # Normalisation: each axis is scaled to 1, but never stretched by more than 1 / min_aspect
    # relative to the larger side. 1.0 is uniform scaling (the data README's baseline); 0.4 keeps
    # narrow gestures (brackets vs braces) apart and is what novelty detection needs.
    min_aspect: float = 0.4
    # 3-D input: which plane the movement is read in; "auto" drops the axis of least variance.
    projection: str = "auto"

    def __post_init__(self) -> None:
        require(self.resample_points >= 4, "resample_points must be >= 4")
        require(self.feature_mode in FEATURE_MODES, f"feature_mode must be one of {FEATURE_MODES}")
        require(self.paper_min_turn_rad >= 0, "paper_min_turn_rad must be >= 0")
        require(self.smoothing >= 0, "smoothing must be >= 0")
        require(0 < self.min_aspect <= 1, "min_aspect must be in (0, 1]")
        require(self.projection in PROJECTIONS, f"projection must be one of {PROJECTIONS}")


@dataclass(frozen=True)
class MatchConfig:
    """DTW matching (eq. 18-21)."""

    # Local distance of eq. 19: "sum" (weighted sum, default, measured best) or "product".
    local_distance: str = "sum"
    # Position scale alpha of eq. 19, in normalised units.
    alpha: float = 1.0
    # Angle scale beta of eq. 19, radians; in "sum" mode it weighs angle against position.
    beta_rad: float = 2.0
    # Sakoe-Chiba band half-width in template cells; None matches without a band.
    band_radius: int | None = None
    # Templates whose full cluster scores (eq. 22-25) are computed and reported per query.
    candidates: int = 5

    def __post_init__(self) -> None:
        require(
            self.local_distance in LOCAL_DISTANCES,
            f"local_distance must be one of {LOCAL_DISTANCES}",
        )
        require(self.alpha > 0 and self.beta_rad > 0, "alpha and beta_rad must be > 0")
        require(self.band_radius is None or self.band_radius >= 0, "band_radius must be >= 0")
        require(self.candidates >= 1, "candidates must be >= 1")


@dataclass(frozen=True)
class TemplateConfig:
    """Cluster templates, novelty thresholds (eq. 22-26) and template growth."""

    # lambda: sigma of a new cluster's position (normalised units); the median sigma that
    # clusters of 10+ samples converge to on the $1 logs, so a new cluster starts typical.
    lambda_position: float = 0.035
    # lambda for the angle (radians), chosen the same way.
    lambda_angle_rad: float = 0.12
    # Weight (in samples) of lambda in the running sigma, so a few samples cannot shrink it to 0.
    sigma_prior_weight: float = 1.0
    # A cluster is active when DistCluster (eq. 23) exceeds this.
    activation: float = 0.05
    # Threshold delta of eq. 26 on DC_k. Eq. 26 stays the paper's gate but only for gross misfits:
    # at 0.05 / 0.2 / 0.2 it rejected 1.3 % of known $1 gestures (LOWO), at 0.01 / 0.05 / 0.05
    # 0.08 %, and the novelty score below detects better (README "How the defaults were chosen").
    dc_threshold: float = 0.01
    # Threshold epsilon of eq. 26 on ActPerCluster_k.
    act_cluster_threshold: float = 0.05
    # Threshold rho of eq. 26 on ActPerFeature_k.
    act_feature_threshold: float = 0.05
    # Beyond the paper: a movement whose DTW distance to a template exceeds this is novel for it,
    # however far the other labels are (a small library has no near rival). 0.35 lies above
    # 99.5 % of known gestures' distances in the $1 leave-one-writer-out runs (README).
    max_distance: float = 0.35
    # Beyond the paper: the novelty score of a label is d^2 / (min(d_other, rival_cap_distance)
    # * diagonal), d its DTW distance, d_other the nearest other label's, diagonal the share of
    # diagonal steps in its alignment path: a far match that is nearly as far from another
    # label, or that needs much warping, is novel. A label is accepted when its score is at
    # most this while the library holds too few calibration scores, or always with
    # novelty_calibration "fixed" (else the calibrated threshold replaces it). 0.71 is the
    # 99th percentile of known gestures' scores in the $1 leave-one-writer-out open set
    # (seed 0), but detection moves by several points with the learning order (86 % at 0.71
    # for one of six orders measured), so the default is 0.65:
    # 89.4-94.8 % over those six orders (README "How the defaults were chosen").
    max_novelty_score: float = 0.65
    # Where the novelty thresholds come from (services/library/calibration.py): "pooled" (the
    # default) is the split-conformal quantile of every learnt movement's calibration score,
    # "label" the quantile of each label's own scores (the pooled one while a label has too few),
    # "fixed" max_novelty_score everywhere. Either conformal mode falls back to
    # max_novelty_score while the library holds too few scores. On the $1 tune writers (open set,
    # one writer out) "pooled" detected 71.7 % of left-out gestures at 0.67 % false rejects,
    # "label" 61.8 % at 0.78 % (README "Novelty calibrated from the library's contents").
    novelty_calibration: str = "pooled"
    # Target share of known movements called novel: the conformal level alpha of the thresholds.
    novelty_false_reject: float = 0.01
    # A learnt movement's calibration score is kept once its label has this many samples
    # already (the first few are scored against templates of one or two samples).
    calibration_after_samples: int = 5
    # The rival distance is capped (a library of one label has no rival at all). 0.3, about the
    # distance of a rectangle to a circle, keeps a lone far match novel in a small library: with
    # circle, x, v and star learnt, 97 / 93 % of rectangles come back novel (two seeds; cap 0.5:
    # 33 / 13 %).
    rival_cap_distance: float = 0.3
    # A labelled sample farther than this from every template of its label starts a new template
    # of that label (several templates cover different writers); nearer ones update the nearest.
    merge_distance: float = 0.15
    # At most this many templates per label; past it samples update the nearest one, so query
    # time stays flat however many samples are learnt.
    max_templates_per_label: int = 16

    def __post_init__(self) -> None:
        require(self.lambda_position > 0, "lambda_position must be > 0")
        require(self.lambda_angle_rad > 0, "lambda_angle_rad must be > 0")
        require(self.sigma_prior_weight > 0, "sigma_prior_weight must be > 0")
        require(0 <= self.activation < 1, "activation must be in [0, 1)")
        for name in ("dc_threshold", "act_cluster_threshold", "act_feature_threshold"):
            require(0 <= getattr(self, name) < 1, f"{name} must be in [0, 1)")
        require(self.max_distance > 0, "max_distance must be > 0")
        require(self.max_novelty_score > 0, "max_novelty_score must be > 0")
        require(
            self.novelty_calibration in CALIBRATIONS,
            f"novelty_calibration must be one of {CALIBRATIONS}",
        )
        require(0 < self.novelty_false_reject < 1, "novelty_false_reject must be in (0, 1)")
        require(self.calibration_after_samples >= 1, "calibration_after_samples must be >= 1")
        require(self.rival_cap_distance > 0, "rival_cap_distance must be > 0")
        require(self.merge_distance > 0, "merge_distance must be > 0")
        require(self.max_templates_per_label >= 1, "max_templates_per_label must be >= 1")


@dataclass(frozen=True)
class LibraryConfig:
    """Everything the movement library needs."""

    # Cutting the continuous target stream into movements.
    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    # Spline smoothing, resampling, normalisation, feature extraction.
    features: FeatureConfig = field(default_factory=FeatureConfig)
    # DTW matching.
    match: MatchConfig = field(default_factory=MatchConfig)
    # Templates and novelty.
    templates: TemplateConfig = field(default_factory=TemplateConfig)
    # SQLite file for the templates; None keeps them in memory only.
    db_path: str | None = None
    # Labels given to novel movements learnt without a label: prefix + running number.
    novel_label_prefix: str = "movement_"

    def __post_init__(self) -> None:
        require(bool(self.novel_label_prefix), "novel_label_prefix must not be empty")
