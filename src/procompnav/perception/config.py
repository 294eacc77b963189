"""Configuration of pool construction: back-projection, cross-view assignment, views (paper Sec. 4.2, App. B)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from procompnav.cfg import check_positive, positive, ranged, validate, variant
from procompnav.errors import ConfigError

__all__ = ["PaperVerification", "PoolConfig", "VerificationConfig"]


@dataclass(frozen=True)
class PaperVerification:
    """``pool.verification = "paper"``: every candidate counts at once (the paper, Sec. 4.2)."""

    name: ClassVar[str] = "paper"
    MOVED: ClassVar[dict[str, str]] = {"enabled": "set pool.verification=verified (true) or paper (false)"}


@dataclass(frozen=True)
class VerificationConfig:
    """``pool.verification = "verified"``: a candidate counts only with enough evidence (not in the paper)."""

    name: ClassVar[str] = "verified"
    MOVED: ClassVar[dict[str, str]] = PaperVerification.MOVED

    # views a candidate needs before it counts (one-frame detections are the typical false positive)
    min_views: int = 2
    # points (5 cm voxels, pool.voxel_size) its cloud P_i needs: about 0.025 m² of surface
    min_points: int = 10
    # metres: at least one view from within this distance of its centroid; None = no requirement
    max_view_distance_m: float | None = 3.0
    # ask models.category_verifier "is this a {category}?" once the evidence suffices
    category_check: bool = True
    # views in the collage shown to the category check (the largest masks; paper App. B: K = 6)
    check_views: int = 6

    def __post_init__(self) -> None:
        if not isinstance(self.category_check, bool):
            raise ConfigError(
                f"pool.verification.category_check must be true or false, got {self.category_check!r}"
            )
        for name, lo in (("min_views", 1), ("min_points", 1), ("check_views", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                raise ConfigError(f"pool.verification.{name}={value!r} must be an integer >= {lo}")
        if self.max_view_distance_m is not None:
            check_positive("pool.verification.max_view_distance_m", self.max_view_distance_m)


@dataclass(frozen=True)
class PoolConfig:
    """Pool construction settings (owner: ``procompnav.perception``).

    Defaults follow the paper; behaviour of the authors' code that the paper does not describe is
    available as an option, off by default, citing the authors' code section (docs/authors-code.md).
    """

    # ---- cross-view instance assignment (paper App. B) --------------------------------------
    # paper App. B: neighbour radius eps = 0.03 m of the symmetric overlap ratio
    epsilon: float = positive(0.03)
    # paper App. B: assign to the best candidate when its overlap is >= 0.3, else start a new one
    overlap_threshold: float = ranged(0.3, 0.0, 1.0)
    # snap points to their voxel centre before the overlap test (a shared-voxel count); off = App. B
    snap_to_voxel: bool = False
    # metres: a detection cut by the image border may join a candidate this close (not in the paper;
    # docs/agents-and-users.md "Pool construction"); None = App. B alone (preset paper_strict)
    truncation_gap_m: float | None = 0.1
    # authors' code §2.4 fallback (not in the paper): with no overlap >= threshold, assign to the
    # nearest candidate whose 2-D centroid is within this many metres; None = off (paper)
    centroid_fallback_m: float | None = None
    # merge candidates that grow to overlap by >= overlap_threshold (not in the paper; authors' code
    # de-duplicates by captions, §2.14); False = App. B alone (preset paper_strict)
    merge_overlapping: bool = True
    # authors' code §2.7 (not in the paper): a candidate counts towards N_min only `maturity_steps`
    # steps after it was first seen; 0 = every candidate counts at once (paper). Reference: 20.
    maturity_steps: int = ranged(0, 0)

    # ---- back-projection of a detection (authors' code §2.3, §2.5) ------------------------------
    # authors' code §2.3: the mask is eroded 5 iterations before back-projection (edge pixels bleed)
    erosion_iterations: int = ranged(5, 0)
    # pixels: erosion stops before leaving fewer mask pixels (small objects survive); 0 = erode fully
    erosion_keep_pixels: int = ranged(30, 0)
    # back-project at most about this many mask pixels (a regular grid; authors' code §2.3: 5000
    # random points); 0 = every pixel
    max_pixels: int = ranged(5000, 0)
    # valid depth range (m); 0 depth is "no return" and always dropped. authors' code §2.3: [0, 5] m
    min_depth: float = ranged(0.0, 0.0)
    max_depth: float = positive(5.0)
    # authors' code §2.3, §2.5: 0.05 m voxel down-sampling of detection clouds and merged clouds
    voxel_size: float = positive(0.05)
    # authors' code §2.3 (not in the paper): keep only the largest spatial cluster of a detection cloud
    # (the code uses DBSCAN; here 26-connected cells of `cluster_gap` metres, see backproject.py)
    largest_cluster: bool = False
    cluster_gap: float = positive(0.2)  # authors' code §2.3: DBSCAN eps 0.2 m
    # authors' code §2.3 (not in the paper): drop detections whose closest point is nearer than this
    # to the camera (m); 0 = off (paper). Reference: 0.5.
    min_distance: float = ranged(0.0, 0.0)
    # bound on the accumulated cloud P_i (points); authors' code §2.3 subsamples detections to 5000
    max_points: int = ranged(5000, 1)

    # ---- views V_i (paper Sec. 4.2; authors' code §2.6) ------------------------------------------
    # stored views per candidate; beyond it the most redundant view (by pose) is replaced
    max_views: int = ranged(16, 1)
    # stored frames are downscaled (integer factor, nearest for masks/ids) until the longer side
    # is <= this many pixels; authors' code §2.6 keeps full 512x512 frames
    view_max_side: int = ranged(256, 16)
    # crop around the mask box, as a fraction of the box size on each side, for embeddings and
    # collage panels (authors' code §8.7: whole frames show other instances)
    crop_margin: float = ranged(0.25, 0.0, 4.0)
    # True: embed/caption crops around the candidate; False: whole frames (authors' code §2.6, §2.9)
    crop_views: bool = True

    # ---- diverse view selection and collage (paper App. B; authors' code §2.9-2.10) ---------------
    # paper App. B: K = 6 K-means clusters, the view nearest each centroid is kept
    n_views: int = ranged(6, 1)
    kmeans_seed: int = 42  # authors' code §2.9: random_state 42
    # restarts of the seeded k-means++ (authors' code §2.9: sklearn "auto", one run; not in the paper)
    kmeans_n_init: int = ranged(4, 1)
    # collage panel side in pixels (authors' code §2.10 draws 3-inch panels)
    panel_size: int = ranged(224, 32)
    # paper Table 3 "w/o multi-view aggregation" / authors' code §2.18: False keeps one view per
    # candidate (its detection nearest the candidate centroid) and captions that view alone
    multi_view: bool = True
    seed: int = 0  # seed of the point-cap subsampling

    # ---- optional candidate verification (not in the paper; perception/verification.py) -------
    # "paper": every candidate counts at once (Sec. 4.2); "verified": evidence and a category check
    # before a candidate counts (--preset verified_pool); its settings exist only then
    verification: PaperVerification | VerificationConfig = variant(
        "paper", {"paper": PaperVerification, "verified": VerificationConfig}
    )

    def __post_init__(self) -> None:
        validate(self, "pool")
        if self.truncation_gap_m is not None:
            check_positive("pool.truncation_gap_m", self.truncation_gap_m)
        if self.centroid_fallback_m is not None:
            check_positive("pool.centroid_fallback_m", self.centroid_fallback_m)
        if self.max_depth <= self.min_depth:
            raise ConfigError(
                f"pool.max_depth={self.max_depth!r} must be greater than pool.min_depth={self.min_depth!r}"
            )
        if self.n_views > self.max_views:
            raise ConfigError(
                f"pool.n_views={self.n_views} exceeds pool.max_views={self.max_views}; "
                "raise max_views or lower n_views"
            )
