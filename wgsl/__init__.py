"""WGSL sources of gpu-shading, installed as the data package gpu_shading.wgsl."""
