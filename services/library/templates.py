"""Templates as sequences of clusters, their scores (eq. 22-26) and their incremental update.

The paper as docs/architecture.md §7 reads it: a template has T clusters, a movement M features.
Given the DTW alignment path between the two:

- DistCluster_j(f_i) (eq. 23) = exp(-|p_i - mu_j|^2 / (2 sigma_p,j^2) - dtheta^2 / (2 sigma_a,j^2)),
  a Gaussian with each cluster's own position and angle sigma, angles wrapped around 2 pi;
- DC_k (eq. 22) = mean over the M features of DistCluster to the cluster(s) each is aligned to
  (the best one where a feature is aligned to several);
- ActPerCluster_k (eq. 24) = share of the T clusters activated by an aligned feature;
- ActPerFeature_k (eq. 25) = share of the M features that activate their aligned cluster;
- a cluster is activated when DistCluster exceeds the activation threshold.

Update: the features aligned to each cluster are averaged (angles on the unit circle) into one
observation per cluster; means move by Welford's rule, angle means through running sums of
(cos, sin), and sigma^2 = (w lambda^2 + M2) / (w + n - 1), so a new cluster starts at lambda and
a few samples cannot shrink it to zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from services.library import _fast
from services.library.config import TemplateConfig
from services.library.features import wrap_angle_rad
from services.library.smoothing import SplinePath

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True)
class ClusterScores:
    """How well a movement fits one template (eq. 22-25).

    Attributes:
        dc: DC_k in [0, 1].
        act_cluster: ActPerCluster_k in [0, 1].
        act_feature: ActPerFeature_k in [0, 1].
    """

    dc: float
    act_cluster: float
    act_feature: float

    def accepted(self, cfg: TemplateConfig) -> bool:
        """Eq. 26: all three scores strictly above their thresholds."""
        return (
            self.dc > cfg.dc_threshold
            and self.act_cluster > cfg.act_cluster_threshold
            and self.act_feature > cfg.act_feature_threshold
        )


@dataclass
class Template:
    """One template: T clusters of feature vectors ``[x, y, theta]``.

    Attributes:
        label: class of movement this template stands for.
        samples: movements merged into it.
        position_mean: (T, 2) cluster position means, normalised units.
        angle_sum: (T, 2) running sums of (cos, sin) of the cluster angles.
        position_m2: (T,) summed squared position deviations (Welford), per axis averaged.
        angle_m2: (T,) summed squared angle deviations, radians^2.
        template_id: storage id, None until stored.
    """

    label: str
    samples: int
    position_mean: FloatArray
    angle_sum: FloatArray
    position_m2: FloatArray
    angle_m2: FloatArray
    template_id: int | None = None

    @classmethod
    def create(cls, features: FloatArray, label: str) -> Template:
        """A template with one cluster per feature, sigma = lambda (eq. 26 text).

        Args:
            features: (M, 3) feature vectors.
            label: its class.
        """
        feats = np.asarray(features, dtype=np.float64)
        angles = np.column_stack([np.cos(feats[:, 2]), np.sin(feats[:, 2])])
        zeros = np.zeros(len(feats))
        return cls(label, 1, feats[:, :2].copy(), angles, zeros, zeros.copy())

    @property
    def size(self) -> int:
        """Number of clusters T."""
        return len(self.position_mean)

    def means(self) -> FloatArray:
        """(T, 3) cluster means ``[x, y, theta_rad]``."""
        theta = np.arctan2(self.angle_sum[:, 1], self.angle_sum[:, 0])
        return np.column_stack([self.position_mean, theta])

    def sigmas(self, cfg: TemplateConfig) -> tuple[FloatArray, FloatArray]:
        """Cluster sigmas ``(position (T,), angle_rad (T,))``."""
        w, n = cfg.sigma_prior_weight, self.samples
        pos = np.sqrt((w * cfg.lambda_position**2 + self.position_m2) / (w + n - 1))
        ang = np.sqrt((w * cfg.lambda_angle_rad**2 + self.angle_m2) / (w + n - 1))
        return pos, ang

    def scores(self, features: FloatArray, path: IntArray, cfg: TemplateConfig) -> ClusterScores:
        """DC, ActPerCluster and ActPerFeature of a movement along its alignment path.

        Args:
            features: (M, 3) movement features.
            path: (L, 2) alignment pairs (feature index, cluster index) covering both sequences.
            cfg: sigmas' prior and the activation threshold.
        """
        pairs = np.asarray(path, dtype=np.intp)
        if _fast.AVAILABLE:
            w = cfg.sigma_prior_weight
            prior = np.array(
                [
                    w * cfg.lambda_position**2,
                    w * cfg.lambda_angle_rad**2,
                    w + self.samples - 1,
                    cfg.activation,
                ]
            )
            dc, act_c, act_f = _fast.cluster_scores(
                np.ascontiguousarray(features, dtype=np.float64),
                pairs,
                self.position_mean,
                self.angle_sum,
                self.position_m2,
                self.angle_m2,
                prior,
            )
            return ClusterScores(float(dc), float(act_c), float(act_f))
        i, j = pairs[:, 0], pairs[:, 1]
        sig_p, sig_a = self.sigmas(cfg)
        mu = self.means()
        dp2 = np.sum((features[i, :2] - mu[j, :2]) ** 2, axis=1)
        da = wrap_angle_rad(features[i, 2] - mu[j, 2])
        dist = np.exp(-dp2 / (2 * sig_p[j] ** 2) - da**2 / (2 * sig_a[j] ** 2))  # eq. 23
        # Both indices are non-decreasing along the path and every value occurs: the best
        # pairing of each feature (cluster) is a max over one contiguous run.
        per_feature = np.maximum.reduceat(dist, _run_starts(i))
        per_cluster = np.maximum.reduceat(dist, _run_starts(j))
        return ClusterScores(
            dc=float(per_feature.sum() / len(per_feature)),
            act_cluster=float(np.count_nonzero(per_cluster > cfg.activation) / len(per_cluster)),
            act_feature=float(np.count_nonzero(per_feature > cfg.activation) / len(per_feature)),
        )

    def update(self, features: FloatArray, path: IntArray) -> None:
        """Merge one movement into the clusters it is aligned to.

        Args:
            features: (M, 3) movement features.
            path: (L, 2) alignment pairs (feature index, cluster index) covering both sequences.
        """
        pairs = np.asarray(path, dtype=np.intp)
        obs_p, obs_a = _observations(features, pairs, self.size)
        old_theta = self.means()[:, 2]
        self.samples += 1
        delta = obs_p - self.position_mean
        self.position_mean += delta / self.samples
        self.position_m2 += 0.5 * np.sum(delta * (obs_p - self.position_mean), axis=1)
        self.angle_sum += np.column_stack([np.cos(obs_a), np.sin(obs_a)])
        new_theta = self.means()[:, 2]
        self.angle_m2 += wrap_angle_rad(obs_a - old_theta) * wrap_angle_rad(obs_a - new_theta)

    def unique_path(self, n_points: int = 64) -> FloatArray:
        """The template's unique representation: a spline through the cluster means.

        Args:
            n_points: points returned, evenly spaced along the arc.

        Returns:
            (n_points, 2) positions in normalised units.
        """
        return SplinePath.fit(self.position_mean).resample(n_points)


def _run_starts(index: IntArray) -> IntArray:
    """Positions where a non-decreasing index array takes a new value."""
    return np.concatenate([[0], np.flatnonzero(index[1:] != index[:-1]) + 1])


def _observations(
    features: FloatArray, pairs: IntArray, size: int
) -> tuple[FloatArray, FloatArray]:
    """Per cluster, the mean position (size, 2) and circular-mean angle (size,) aligned to it."""
    i, j = pairs[:, 0], pairs[:, 1]
    count = np.bincount(j, minlength=size).astype(np.float64)
    pos = (
        np.column_stack([np.bincount(j, features[i, k], minlength=size) for k in range(2)])
        / count[:, None]
    )
    sin = np.bincount(j, np.sin(features[i, 2]), minlength=size)
    cos = np.bincount(j, np.cos(features[i, 2]), minlength=size)
    return pos, np.arctan2(sin, cos)
