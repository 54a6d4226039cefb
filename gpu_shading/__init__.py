"""gpu-shading: the local illumination chapter on wgpu, checked against a float64 oracle."""

from .errors import DeviceError, MeshError, SceneError

__version__ = "0.1.0"

__all__ = ["DeviceError", "MeshError", "SceneError", "__version__"]
