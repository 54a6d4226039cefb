"""Exceptions raised on bad input or a missing device. All are ValueError/RuntimeError
subclasses so callers can catch them generically."""


class SceneError(ValueError):
    """A scene file or Scene is invalid; the message names file, key path and value."""


class MeshError(ValueError):
    """Mesh data is invalid (NaN/Inf, index out of range); names the first bad index."""


class DeviceError(RuntimeError):
    """No usable wgpu adapter, or the request exceeds what the device allows."""
