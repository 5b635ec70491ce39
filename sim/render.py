"""Pictures of a demonstration on disk: one PNG per state and an animated GIF (Pillow)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image


def save_frames(frames: Sequence[np.ndarray], directory: Path, prefix: str = "step") -> list[Path]:
    """``step_000.png`` (the start), ``step_001.png`` (after the first action), ..."""
    directory.mkdir(parents=True, exist_ok=True)
    width = max(3, len(str(len(frames) - 1)))
    paths = []
    for index, frame in enumerate(frames):
        path = directory / f"{prefix}_{index:0{width}d}.png"
        Image.fromarray(frame).save(path)
        paths.append(path)
    return paths


def save_gif(frames: Sequence[np.ndarray], path: Path, seconds_per_frame: float = 0.6) -> Path:
    """An animated GIF that loops, holding the first and the last frame longer."""
    images = [Image.fromarray(frame) for frame in frames]
    durations = [int(1000 * seconds_per_frame)] * len(images)
    durations[0] = durations[-1] = int(2000 * seconds_per_frame)
    images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0)
    return path
