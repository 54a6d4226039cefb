"""gpu-shading: local illumination on wgpu, checked against a float64 oracle.

>>> import gpu_shading
>>> scene = gpu_shading.load_scene("demos/scenes/spheres.toml")   # doctest: +SKIP
>>> result = gpu_shading.render(scene, backend="reference")       # doctest: +SKIP
>>> result.image.shape, result.image.dtype                         # doctest: +SKIP
((512, 512, 3), dtype('uint8'))
>>> renderer = gpu_shading.Renderer(backend="compute")            # doctest: +SKIP
>>> renderer.render(scene, outputs=("image", "gbuffer"))          # doctest: +SKIP
RenderResult(compute, 512x512)
"""

from .api import Renderer, available_backends, render
from .errors import DeviceError, MeshError, SceneError
from .frame import OUTPUTS, GBuffer, RenderResult
from .scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    PointLight,
    Scene,
    Shading,
    SpotLight,
    make_transform,
)
from .scene.toml import load_scene, scene_from_dict
from .scene.validate import validate
from .shading import ShadingMode

__version__ = "0.1.0"

__all__ = [
    "AmbientLight",
    "Camera",
    "DeviceError",
    "DirectionalLight",
    "GBuffer",
    "OUTPUTS",
    "Material",
    "MeshError",
    "MeshSpec",
    "Object",
    "Output",
    "PointLight",
    "RenderResult",
    "Renderer",
    "Scene",
    "SceneError",
    "Shading",
    "ShadingMode",
    "SpotLight",
    "available_backends",
    "load_scene",
    "make_transform",
    "render",
    "scene_from_dict",
    "validate",
    "__version__",
]
