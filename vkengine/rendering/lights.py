"""The scene's lights as the shaders' light block: sorted by kind, in eye space."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import EngineError
from ..gpu.context import Context
from ..gpu.vk import vk
from ..scene.world import MAX_LIGHTS
from . import layouts as L
from .pipelines import LightCounts

if TYPE_CHECKING:
    from ..scene import Light

KINDS = ("directional", "point", "spot")
# The lights' uniform block (shaders/layouts.glsl): MAX_LIGHTS (512) coloured lights take
# 40 KB, within the 64 KB lavapipe and desktop GPUs offer; a device offering less gets fewer.


class LightTable:
    """The scene's lights in the order the shaders read them (by kind, counts as
    specialization constants); ``eye_space(view)`` packs them for one frame."""

    def __init__(self, ctx: Context, lights: Sequence[Light], scene_path: Path) -> None:
        limits = vk.vkGetPhysicalDeviceProperties(ctx.physical_device).limits
        most = min(MAX_LIGHTS, limits.maxUniformBufferRange // L.LIGHT.itemsize)
        if len(lights) > most:
            raise EngineError(f"{scene_path}: {len(lights)} lights; the engine draws at "
                              f"most {most}")
        self.lights = sorted(lights, key=lambda lt: KINDS.index(lt.kind))
        directional, point, spot = (sum(lt.kind == k for lt in lights) for k in KINDS)
        # Attenuation and spot exponents are compiled in only where a light has them, so
        # that the other scenes run the shaders they ran before (lighting.glsl).
        attenuated = any(lt.attenuated for lt in lights)
        self.counts = LightCounts(directional, point, spot, max(len(lights), 1), attenuated)
        # What no camera changes, filled once: colours, attenuation and spot cut-offs.
        self._fixed = np.zeros(len(self.lights), dtype=L.LIGHT)
        for rec, light in zip(self._fixed, self.lights, strict=True):
            rec["diffuse"][:3] = light.diffuse
            rec["specular"][:3] = light.specular
            rec["ambient"][:3] = light.ambient
            rec["attenuation"][:3] = light.attenuation
            if light.kind == "spot":
                rec["direction"][3] = np.cos(np.radians(light.cutoff))
                # OpenGL: a cutoff of 180 is no spot, whatever the exponent.
                rec["attenuation"][3] = light.exponent if light.cutoff < 180.0 else 0.0

    def eye_space(self, view: np.ndarray) -> np.ndarray:
        """(L,) ``layouts.LIGHT`` records for the (4, 4) ``view`` matrix."""
        out = self._fixed.copy()
        rot = view[:3, :3]
        for i, light in enumerate(self.lights):
            if light.kind == "directional":
                d = rot @ light.direction
                d = d / np.linalg.norm(d)
                out[i]["position"] = (*d, 0.0)
                # The half vector with the infinite viewer's (0, 0, 1): the same for every
                # fragment, so the shaders read it (lighting.glsl); none where L is -z.
                h = d + np.array([0.0, 0.0, 1.0])
                size = np.linalg.norm(h)
                out[i]["direction"][:3] = h / size if size > 1e-12 else 0.0
            else:
                out[i]["position"] = (*(view @ np.append(light.position, 1.0))[:3], 1.0)
            if light.kind == "spot":
                d = rot @ light.direction
                out[i]["direction"][:3] = d / np.linalg.norm(d)
        return out


__all__ = ["KINDS", "MAX_LIGHTS", "LightTable"]
