"""What a measurement ran on: every table the studies print or write records the CPU
model, its vector ISA (AVX2, AVX-512, NEON), llvmpipe's vector width and the adapter,
because lavapipe's frame times are CPU times and differ between CPU vendors
(approximate reciprocals included; the compute passes took two to four times as long
on a 2-core AMD EPYC as on a 2-core Intel Xeon before issue 30: docs/performance.md)."""

from __future__ import annotations

import compileall
import importlib.metadata
import importlib.util
import os
import platform
import re
from pathlib import Path

import gpu_shading
from gpu_shading.imagetest import cpu_model  # noqa: F401 (the tables' CPU)

from . import peers

_ADAPTER_KEYS = ("device", "adapter_type", "backend_type", "description", "vendor")


def vector_isa() -> str:
    """The widest SIMD instruction set llvmpipe can use on this CPU: ``AVX-512``,
    ``AVX2``, ``AVX``, ``SSE4.1``, ``NEON`` (ARM64), else ``none`` (from the
    ``/proc/cpuinfo`` flags; ``platform.machine()`` elsewhere)."""
    flags: set[str] = set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key = line.split(":", 1)[0].strip().lower()
            if key in ("flags", "features"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    for flag, name in (
        ("avx512f", "AVX-512"),
        ("avx2", "AVX2"),
        ("avx", "AVX"),
        ("sse4_1", "SSE4.1"),
        ("asimd", "NEON"),
    ):
        if flag in flags:
            return name
    if platform.machine().lower() in ("arm64", "aarch64"):
        return "NEON"
    return "none"


def vector_bits(gpu=None) -> int | None:
    """llvmpipe's vector width in bits, as its adapter describes itself
    (``llvmpipe (LLVM 15.0.6, 256 bits)``; llvmpipe's LP_NATIVE_VECTOR_WIDTH sets
    it); None for another adapter."""
    text = "" if gpu is None else str(gpu.info.get("device") or "")
    m = re.search(r"llvmpipe \(.*?(\d+) bits\)", text)
    return int(m.group(1)) if m else None


def cpu_label(gpu=None) -> str:
    """The CPU a table was measured on, with its vector ISA and llvmpipe's width:
    ``AMD EPYC, AVX2, llvmpipe 256 bits`` (the key of docs/targets.json)."""
    bits = vector_bits(gpu)
    width = f", llvmpipe {bits} bits" if bits else ""
    return f"{cpu_model()}, {vector_isa()}{width}"


def cores() -> int | None:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count()


def adapter(gpu) -> dict:
    """The adapter's identity from ``gpu.info``: device, adapter and backend type,
    driver description, vendor."""
    return {k: gpu.info.get(k) for k in _ADAPTER_KEYS}


def describe(gpu=None) -> str:
    """One line for the head of a table: CPU model, its vector ISA, cores, llvmpipe's
    vector width and the adapter."""
    line = f"CPU: {cpu_model()} ({vector_isa()}), {cores()} cores"
    bits = vector_bits(gpu)
    if bits:
        line += f"; llvmpipe vectors: {bits} bits"
    if gpu is None:
        return line + "; adapter: none"
    a = adapter(gpu)
    return (
        f"{line}; adapter: {a['device'] or '?'} ({a['adapter_type'] or '?'}, "
        f"{a['backend_type'] or '?'}, {a['description'] or '-'})"
    )


def describe_here() -> str:
    """:func:`describe` of this machine's adapter, or of none where no wgpu adapter
    can be made (the table then says so)."""
    try:
        from gpu_shading.gpu.device import get_gpu

        gpu = get_gpu()
    except Exception:  # noqa: BLE001 (the table says: no adapter)
        gpu = None
    return describe(gpu)


def compile_bytecode() -> str:
    """Compile the package's modules to bytecode (``__pycache__``), as installing a
    wheel does (pip compiles every module it installs), so that the fresh processes
    a benchmark times start as an installed package's do. A source tree that was
    never imported, or one run with ``PYTHONDONTWRITEBYTECODE`` (set on these
    machines), otherwise compiles every module of the package in every process:
    0.09-0.12 s of each cold start here (docs/performance.md, "Large meshes"). The
    peers' modules were compiled when pip installed them. Returns a line for the
    table's header."""
    dirs = [Path(gpu_shading.__file__).parent]
    spec = importlib.util.find_spec("wgsl")  # the source tree's shader package
    if spec is not None and spec.origin:
        dirs.append(Path(spec.origin).parent)
    ok = all(compileall.compile_dir(d, quiet=2) for d in dirs)
    return "bytecode: compiled before timing, as pip install does" + (
        "" if ok else " (some modules failed to compile)"
    )


def _memory_bytes() -> int | None:
    try:
        import psutil

        return int(psutil.virtual_memory().total)
    except ImportError:
        try:
            return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError):
            return None


def machine(gpu=None, absent: dict | None = None) -> dict:
    """What the study ran on: OS, CPU, memory, Python and package versions, load,
    adapter (features and limits) and the backends that could not run (``absent``:
    backend -> why)."""
    versions = {}
    for pkg in ("numpy", "wgpu", "trimesh", "matplotlib", "tqdm", "psutil"):
        try:
            versions[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            versions[pkg] = None
    for p in peers.PEERS:
        versions[p] = peers.version(p)
    out = {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu": cpu_model(),
        "vector_isa": vector_isa(),
        "vector_bits": vector_bits(gpu),
        "cores": cores(),
        "memory_bytes": _memory_bytes(),
        "versions": versions,
        "adapter_choice": os.environ.get("GPU_SHADING_ADAPTER", "auto"),
        # Other work on the machine competes for the same cores: recorded, not hidden.
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "backends_absent": absent or {},
    }
    if gpu is not None:
        out["adapter"] = adapter(gpu)
        out["features"] = sorted(gpu.features)
        out["limits"] = {
            k: gpu.limits[k]
            for k in (
                "max-texture-dimension-2d",
                "max-storage-buffer-binding-size",
                "max-buffer-size",
            )
            if k in gpu.limits
        }
    return out
