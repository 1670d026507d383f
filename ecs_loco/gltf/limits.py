"""The glTF tables the checks and the reader share, and the most a file may ask ecs-loco to allocate.

:mod:`ecs_loco.gltf.validate` refuses files past these limits before decoding;
:mod:`ecs_loco.gltf.values` holds decoded arrays to them.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "COMPONENTS",
    "MAX_ANIMATION_SECONDS",
    "MAX_MAGNITUDE",
    "MAX_SAMPLED_MATRICES",
    "MAX_TEXTURE_PIXELS",
    "MAX_ZERO_FILLED_BYTES",
    "RESAMPLE_RATE",
    "WIDTHS",
]

#: glTF component types: numpy dtype of each code (little-endian in the file).
COMPONENTS: dict[int, type] = {
    5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32,
}
#: Components per element of each accessor type.
WIDTHS: dict[str, int] = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

#: An accessor without a buffer view is all zeros; its decoded size may not exceed this many bytes
#: (so a few bytes of JSON cannot ask for gigabytes).
MAX_ZERO_FILLED_BYTES = 64 << 20
#: Coordinates, matrix entries and key values larger than this (in the file's units) are refused:
#: no creature is that big in any unit, and products of such numbers overflow to inf.
MAX_MAGNITUDE = 1e7
#: Animations are resampled into clips at a fixed rate, so their length sets the memory a clip takes;
#: longer ones are refused rather than allocated.
MAX_ANIMATION_SECONDS = 600.0
#: The rate (keys per second) set-up resamples sparse animations at by default
#: (:class:`ecs_loco.gltf.tuning.SetupTuning` ``clip_rate``); the reader's guard assumes it, set-up checks its own.
RESAMPLE_RATE = 60.0
#: Resampling an animation makes one matrix per node per sample; a file whose animation would make more
#: than this many (256 MB of them) is refused, since a few keys far apart over many nodes cost that much.
MAX_SAMPLED_MATRICES = 2_000_000
#: Textures with more pixels than this (a 4096 x 4096 image) are refused before decoding.
MAX_TEXTURE_PIXELS = 4096 * 4096
