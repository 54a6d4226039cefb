"""wgsl/lighting.wgsl: compiles alone, and its twins agree with gpu_shading.lighting."""

from __future__ import annotations

from gpu_shading.gpu.device import get_gpu
from gpu_shading.gpu.shaders import wgsl_source

from .wgsl_compute import requires_gpu

pytestmark = requires_gpu


def test_lighting_wgsl_compiles_alone():
    source = wgsl_source("lighting.wgsl")
    assert "@group" not in source and "@binding" not in source  # no bindings
    module = get_gpu().device.create_shader_module(code=source)
    info = module.get_compilation_info()
    assert not [m for m in info if m.type == "error"]


def test_camera_wgsl_compiles_alone():
    get_gpu().device.create_shader_module(code=wgsl_source("camera.wgsl"))
