"""The ball scorer's network and its training augmentation (torch: the ``train`` extra only).

Three 3x3 convolutions (16, 32, 64 channels), each halving the 20x20 patch, then the mean over
the 2x2 map and one linear logit: about 1.4 M multiply-adds a patch. Three of them, trained from
different seeds, are shipped as one graph (`MeanLogit`). Tried on a fold of RoboCup days and
not kept: width 32 and 30 epochs, a 32x32 patch of 2.5 radii (both ranked the ball first less
often), flipped copies at test time (no gain).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import torch
from torch import nn
from tracklens.pipelines.ball.acd.patches import PATCH_CHANNELS


class BallnessNet(nn.Module):
    def __init__(self, width: int = 16) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        channels = [PATCH_CHANNELS, width, 2 * width, 4 * width]
        for c_in, c_out in itertools.pairwise(channels):
            layers += [
                nn.Conv2d(c_in, c_out, 3, padding=1),
                nn.BatchNorm2d(c_out),
                nn.ReLU(),
                nn.MaxPool2d(2),
            ]
        self.features = nn.Sequential(*layers)
        self.logit = nn.Linear(channels[-1], 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.logit(self.features(x).mean(dim=(2, 3)))


class MeanLogit(nn.Module):
    """Networks averaged: the mean of their logits (one ONNX graph, one `cv2.dnn` call)."""

    def __init__(self, members: list[nn.Module]) -> None:
        super().__init__()
        self.members = nn.ModuleList(members)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.stack([m(x) for m in self.members]).mean(dim=0)


def hue_rotation(angle: float) -> np.ndarray:
    """The 3x3 matrix that turns RGB's hue by `angle` radians about the grey axis (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 / 3.0
    root = math.sqrt(k)
    return np.array(
        [
            [c + (1 - c) * k, k * (1 - c) - root * s, k * (1 - c) + root * s],
            [k * (1 - c) + root * s, c + (1 - c) * k, k * (1 - c) - root * s],
            [k * (1 - c) - root * s, k * (1 - c) + root * s, c + (1 - c) * k],
        ],
        np.float32,
    )


# The share of patches whose background channel is blanked (as in a room whose walls are none of
# the named colours), so that the network does not lean on it alone.
BACKGROUND_DROPOUT = 0.5


def augment(x: torch.Tensor, rng: np.random.Generator) -> torch.Tensor:
    """A random hue turn, gain and offset per patch, mirror images (shading stays on top), and
    a blanked background channel on a share of the patches."""
    n = x.shape[0]
    mats = torch.from_numpy(np.stack([hue_rotation(a) for a in rng.uniform(0, 2 * math.pi, n)]))
    colour = x[:, :3] + 0.5  # 0..1, BGR; the grey axis is the same in any channel order
    colour = torch.einsum("nij,njhw->nihw", mats, colour)
    gain = torch.from_numpy(rng.uniform(0.6, 1.4, (n, 1, 1, 1)).astype(np.float32))
    offset = torch.from_numpy(rng.uniform(-0.1, 0.1, (n, 1, 1, 1)).astype(np.float32))
    colour = (colour * gain + offset).clamp(0.0, 1.0) - 0.5
    out = torch.cat([colour, x[:, 3:]], dim=1)  # the size and background channels unchanged
    flip = torch.from_numpy(rng.random(n) < 0.5)
    out[flip] = out[flip].flip(3)
    blank = torch.from_numpy(rng.random(n) < BACKGROUND_DROPOUT)
    out[blank, 4] = -0.5
    return out
