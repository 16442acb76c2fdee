"""The target's colour and where it is in each camera: paper 2, sections 2.2 and 2.2.2.

A known colour is given (`FollowConfig.known_hue_deg`, `known_intensity`); an unknown one is
learned from the first moving object while the robot and both heads are still, and again while
the target is lost. Each frame, each camera's seed pixel is searched (near the last centroid)
and its region grown. When no camera finds a seed, a learned colour is recomputed over the
last region's box for `relearn_frames` frames, accepting a colour within
`relearn_max_hue_shift_deg` of the old one (section 2.2.2: light changes the target's colour).
"""

from __future__ import annotations

import numpy as np
from tracklens.pipelines.follow.config import FollowConfig
from tracklens.pipelines.follow.hsi import HsiImage
from tracklens.pipelines.follow.motion import (
    MotionDetector,
    MotionResult,
    hue_shift_deg,
    learn_colour,
)
from tracklens.pipelines.follow.region_growing import (
    ColourModel,
    Region,
    find_seed_pixel,
    grow_region,
)


class TargetColour:
    """The colour model, the motion detectors that learn it, and each camera's last region."""

    def __init__(self, config: FollowConfig, camera_ids: tuple[str, str]) -> None:
        self.config = config
        self.camera_ids = camera_ids
        self.model: ColourModel | None = None
        if config.known_hue_deg is not None and config.known_intensity is not None:
            self.model = ColourModel.from_ranges(config.known_hue_deg, config.known_intensity)
        self._motion = [MotionDetector(config.motion) for _ in camera_ids]
        self._centroids: list[tuple[float, float] | None] = [None, None]  # last frame's
        self._boxes: list[tuple[int, int, int, int] | None] = [None, None]  # kept through a loss
        self._frames_since_seen: int | None = None  # None: never seen

    @property
    def learned(self) -> bool:
        """The colour is learned from motion (not given)."""
        return self.config.known_hue_deg is None

    def regions(
        self,
        stamp_ns: int,
        hsis: list[HsiImage | None],
        still: bool,
        lost: bool,
        events: list[str],
    ) -> tuple[list[Region | None], np.ndarray | None]:
        """Each camera's target region this frame (None: not seen), and the motion mask on
        frames that looked for motion. `still`: the robot and both heads are still; `lost`:
        the follower has lost the target (a learned colour is then looked for again)."""
        seeds, motion_mask = self._learn_from_motion(stamp_ns, hsis, still, lost, events)
        regions = self._grow(hsis, seeds)
        if self.model is not None and self.learned and not any(regions):
            regions = self._relearn(hsis, regions, events)
        for i, region in enumerate(regions):
            if region is not None:
                self._centroids[i], self._boxes[i] = region.centroid, region.bbox
            else:
                self._centroids[i] = None
        if any(r is not None for r in regions):
            self._frames_since_seen = 0
        elif self._frames_since_seen is not None:
            self._frames_since_seen += 1
        return regions, motion_mask

    def _learn_from_motion(
        self,
        stamp_ns: int,
        hsis: list[HsiImage | None],
        still: bool,
        lost: bool,
        events: list[str],
    ) -> tuple[list[tuple[int, int] | None], np.ndarray | None]:
        """Unknown colour: learn it from the first moving object (and again while lost); the
        seed pixel it gives, per camera, and the motion mask."""
        seeds: list[tuple[int, int] | None] = [None, None]
        if not self.learned or (self.model is not None and not lost):
            return seeds, None
        if not still:
            for detector in self._motion:
                detector.reset()
            return seeds, None
        mask = None
        learned_here = False
        grow = self.config.grow
        for i, (detector, hsi) in enumerate(zip(self._motion, hsis, strict=True)):
            if hsi is None:
                continue
            res: MotionResult | None = detector.step(stamp_ns, hsi.intensity)
            if res is None:
                continue
            if mask is None or res.moving:
                mask = res.mask if mask is None or not learned_here else mask
            if learned_here or not res.moving or res.roi is None:
                continue
            learned = learn_colour(hsi, res.roi, self.config.motion, grow)
            if learned is None:
                continue
            old = self.model
            self.model = ColourModel.around(
                learned.seed, grow.hue_tolerance_deg, grow.intensity_tolerance
            )
            seeds[i] = learned.seed_px
            mask = res.mask
            learned_here = True
            events.append(
                f"colour {'learned' if old is None else 'relearned'}: "
                f"H {learned.seed.hue_deg:.0f} I {learned.seed.intensity:.0f} "
                f"(motion {100 * res.fraction:.1f} % in camera {self.camera_ids[i]})"
            )
            for other in self._motion:
                other.reset()
        return seeds, mask

    def _grow(
        self, hsis: list[HsiImage | None], seeds: list[tuple[int, int] | None]
    ) -> list[Region | None]:
        """Section 2.2.1: each camera's seed pixel (near its last centroid), grown."""
        out: list[Region | None] = []
        model = self.model
        grow = self.config.grow
        for hsi, seed_px, near in zip(hsis, seeds, self._centroids, strict=True):
            if hsi is None or model is None:
                out.append(None)
                continue
            if seed_px is None:
                seed_px = find_seed_pixel(hsi, model, grow.min_saturation, near=near)
            out.append(None if seed_px is None else grow_region(hsi, seed_px, model, grow))
        return out

    def _relearn(
        self, hsis: list[HsiImage | None], regions: list[Region | None], events: list[str]
    ) -> list[Region | None]:
        """Section 2.2.2: the seed cannot be found: recompute the colour over the region of
        interest (the last region's box), within `relearn_max_hue_shift_deg` of the old one."""
        cfg = self.config
        since = self._frames_since_seen
        if self.model is None or since is None or since >= cfg.relearn_frames:
            return regions
        grow = cfg.grow
        for i, (hsi, box) in enumerate(zip(hsis, self._boxes, strict=True)):
            if hsi is None or box is None:
                continue
            learned = learn_colour(hsi, box, cfg.motion, grow)
            if learned is None:
                continue
            if hue_shift_deg(learned.seed, self.model.seed) > cfg.relearn_max_hue_shift_deg:
                continue
            model = ColourModel.around(
                learned.seed, grow.hue_tolerance_deg, grow.intensity_tolerance
            )
            region = grow_region(hsi, learned.seed_px, model, grow)
            if region is None:
                continue
            self.model = model
            events.append(
                f"colour relearned: H {learned.seed.hue_deg:.0f} I {learned.seed.intensity:.0f}"
                f" (seed lost; region of interest of camera {self.camera_ids[i]})"
            )
            regions = list(regions)
            regions[i] = region
            return regions
        return regions
