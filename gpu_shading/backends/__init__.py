"""The three backends behind :class:`gpu_shading.Renderer`: ``reference`` (the float64
oracle), ``pipeline`` (a wgpu render pipeline) and ``compute`` (compute-pass
rasterization). Each module exposes a ``Backend`` class fulfilling
:class:`gpu_shading.api.Backend`."""
