"""The learned scorer: P(ball) of a candidate's patch, from a small CNN run through OpenCV's dnn.

The network (`app.eval.ballness_train`, trained on the real RoboCup images and the hand-held
video of ``../shared/data``) reads a `patches.candidate_patch` and returns one logit; the
confidence is its sigmoid. ``threshold`` was calibrated on training days only: below it a
candidate is not a ball, and a frame none of whose candidates reaches it says "no ball".
``reacquire_threshold``, calibrated the same way on the blobs of each day's ball colour alone,
is the confidence a lost track needs to restart on its colour; ``small_threshold``, calibrated
on the choices of the full-scale small-ball pass (`app.eval.ballness_small`), the confidence a
far ball needs there (None: no pass; a network trained before it was calibrated has none).
The weights and their metadata ship beside this module (``ballness.onnx``, ``ballness.json``,
the data's licences in ``ballness.LICENCE``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.patches import candidate_patch

MODEL_DIR = Path(__file__).resolve().parent
DEFAULT_MODEL = MODEL_DIR / "ballness.onnx"


@dataclass(frozen=True)
class BallnessMeta:
    """What the network was trained with, and its calibrated threshold."""

    patch_size: int
    context: float  # patch half-side / enclosing radius
    threshold: float  # confidence at and above which a candidate is a ball
    background: tuple[str, ...]  # the named colours of the patch's background channel
    # the confidence a lost track needs to restart on its colour (calibrated on the blobs of
    # the ball's colour only: `app.eval.ballness_reacquire`)
    reacquire_threshold: float
    # the confidence the small-ball pass needs (`app.eval.ballness_small`; None: no pass)
    small_threshold: float | None = None


class PatchScorer(Protocol):
    """What the sweep needs of a scorer: its metadata and P(ball) of candidate patches (the
    shipped `BallnessScorer`, or a network being trained)."""

    meta: BallnessMeta

    def confidences(self, patches: np.ndarray) -> np.ndarray: ...


class BallnessScorer:
    """P(ball) of candidate patches. Not thread-safe (one cv2.dnn net): one scorer a thread."""

    def __init__(self, onnx: bytes, meta: BallnessMeta) -> None:
        self.meta = meta
        self._net = cv2.dnn.readNetFromONNX(np.frombuffer(onnx, np.uint8))

    @classmethod
    def load(cls, path: Path) -> BallnessScorer:
        """The network at `path` (.onnx) with its metadata beside it (same name, .json)."""
        meta_path = path.with_suffix(".json")
        try:
            onnx = path.read_bytes()
            raw = json.loads(meta_path.read_text())
            meta = BallnessMeta(
                int(raw["patch_size"]),
                float(raw["context"]),
                float(raw["threshold"]),
                tuple(str(name) for name in raw["background"]),
                # a network trained before reacquisition was calibrated has only the one
                float(raw.get("reacquire_threshold", raw["threshold"])),
                None if raw.get("small_threshold") is None else float(raw["small_threshold"]),
            )
            return cls(onnx, meta)
        except (OSError, ValueError, KeyError, TypeError, cv2.error) as exc:
            raise ValueError(f"ball scorer {path}: {exc}") from exc

    def confidences(self, patches: np.ndarray) -> np.ndarray:
        """(N,) float: sigmoid of the network's logit for each (5, S, S) `candidate_patch`."""
        if len(patches) == 0:
            return np.zeros(0)
        self._net.setInput(np.ascontiguousarray(patches, np.float32))
        logits = self._net.forward().reshape(-1).astype(np.float64)
        return 1.0 / (1.0 + np.exp(-logits))


@cache
def _read(path: Path) -> tuple[bytes, BallnessMeta]:
    scorer = BallnessScorer.load(path)
    return path.read_bytes(), scorer.meta


def scorer_for(model: str) -> BallnessScorer:
    """A scorer on the network at `model` (an .onnx, its .json beside it), or on the shipped
    one where `model` is empty (`AcdConfig.model`); each file is read once per process. A
    cv2.dnn net is not thread-safe: each pipeline (or thread) makes its own."""
    onnx, meta = _read(Path(model) if model else DEFAULT_MODEL)
    return BallnessScorer(onnx, meta)


def default_scorer() -> BallnessScorer:
    """A scorer on the shipped network."""
    return scorer_for("")


def blob_confidence(
    scorer: BallnessScorer, image_bgr: np.ndarray, contour: np.ndarray
) -> tuple[float, tuple[float, float], float]:
    """(P(ball), enclosing centre, enclosing radius) of one blob outline (full-res pixels), as
    the network saw the sweep's candidates: centred on the blob's minimum enclosing circle."""
    (u, v), r = cv2.minEnclosingCircle(contour.reshape(-1, 1, 2).astype(np.float32))
    radius = r + 0.5  # to the outer edge of the pixels, as the sweep's candidates
    meta = scorer.meta
    patch = candidate_patch(
        image_bgr, (u, v), radius, meta.patch_size, meta.context, meta.background
    )
    return float(scorer.confidences(patch[None])[0]), (u, v), radius
