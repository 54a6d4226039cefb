"""One place that picks the wgpu adapter and creates the device.

``GPU_SHADING_ADAPTER`` selects the adapter:

* ``cpu``  -- a CPU (software) Vulkan adapter, i.e. Mesa's lavapipe. Tests use this so
  that results do not depend on the machine.
* ``gpu``  -- a hardware adapter (discrete preferred, then integrated).
* ``auto`` -- (default) a hardware adapter when there is one, otherwise lavapipe.

The device is created once per process and per adapter choice and then reused, so that
pipelines and buffers cached against it stay valid.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import pickle
import re
import sys
import tempfile
import zlib
from dataclasses import dataclass

import wgpu

from ..errors import DeviceError

#: The features this project uses when the adapter offers them.
WANTED_FEATURES = (
    "shader-int64",
    "shader-int64-atomic-min-max",
    "shader-f64",
    "timestamp-query",
    "timestamp-query-inside-passes",
    "timestamp-query-inside-encoders",
    "primitive-index",
    "float32-blendable",
)

#: The features ``gpu-shading info`` reports.
REPORTED_FEATURES = (
    "shader-int64",
    "shader-int64-atomic-min-max",
    "shader-f64",
    "timestamp-query",
)

REPORTED_LIMITS = (
    "max-texture-dimension-2d",
    "max-storage-buffer-binding-size",
    "max-buffer-size",
    "max-compute-workgroup-size-x",
    "max-compute-invocations-per-workgroup",
    "max-compute-workgroups-per-dimension",
    "max-inter-stage-shader-variables",
)

INSTALL_HINT = (
    "no usable wgpu adapter was found. On Debian/Ubuntu install the Vulkan loader and "
    "Mesa's software driver (lavapipe): `sudo apt-get install libvulkan1 "
    "mesa-vulkan-drivers` (or run `make test`, which does it as root)."
)


@dataclass(frozen=True)
class Gpu:
    """The chosen adapter and its device, with what it offers."""

    adapter: wgpu.GPUAdapter
    device: wgpu.GPUDevice
    features: frozenset[str]
    limits: dict
    info: dict

    def has(self, feature: str) -> bool:
        return feature in self.features

    @property
    def is_software(self) -> bool:
        return self.info.get("adapter_type") == "CPU"

    def with_limits(self, limits: dict) -> Gpu:
        """Test hook: the same adapter and device, reporting ``limits`` (each at most
        the device's own, e.g. ``{"max-storage-buffer-binding-size": 65536}``) in
        place of its own. The backends plan their buffers against :attr:`limits`, so
        a small binding limit makes the compute backend split a small mesh into
        chunks as it splits a huge one on any device."""
        for name, value in limits.items():
            if name not in self.limits:
                raise ValueError(f"with_limits: {name!r} is not a limit of this device")
            if not 0 < int(value) <= int(self.limits[name]):
                raise ValueError(
                    f"with_limits: {name} = {value!r}: must be in "
                    f"(0, {self.limits[name]}] (the device's own)"
                )
        return dataclasses.replace(self, limits={**self.limits, **limits})


def adapter_choice() -> str:
    choice = os.environ.get("GPU_SHADING_ADAPTER", "auto").strip().lower() or "auto"
    if choice not in ("cpu", "gpu", "auto"):
        raise DeviceError(
            f"GPU_SHADING_ADAPTER={choice!r}: must be one of 'cpu', 'gpu', 'auto'"
        )
    return choice


def _quiet_wsi_probe() -> None:
    """Mesa's Wayland probe prints "XDG_RUNTIME_DIR is invalid" on headless machines
    where the variable is unset. Point it at a private directory (mode 0700, as the XDG
    spec asks) so that offscreen rendering stays silent; an existing value is kept."""
    if os.environ.get("XDG_RUNTIME_DIR"):
        return
    path = os.path.join(tempfile.gettempdir(), f"gpu-shading-runtime-{os.getuid()}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        os.chmod(path, 0o700)
    except OSError:
        return
    os.environ["XDG_RUNTIME_DIR"] = path


def cache_home() -> str:
    """The user's cache folder: ``$XDG_CACHE_HOME``, else ``~/.cache`` (where Mesa's
    shader cache and this package's own folder live)."""
    return os.environ.get("XDG_CACHE_HOME") or os.path.join(
        os.path.expanduser("~"), ".cache"
    )


#: The sub-folder of the Mesa shader cache that holds one forced vector width's code.
_WIDTH_DIR = re.compile(r"lp-vector-width-[\w.-]+")


def _shader_cache_per_vector_width() -> None:
    """Give llvmpipe a shader cache of its own for a forced ``LP_NATIVE_VECTOR_WIDTH``.

    Why: Mesa's llvmpipe (22.3.6 with LLVM 15 here, under lavapipe) keeps the machine
    code it JIT-compiles in an on-disk cache whose keys hold neither the vector width
    nor anything that changes with it (Mesa's lp_disk_cache_create hashes the driver
    build, the gallivm perf flags and the CPU caps; a shader's key is its variant key
    and NIR). A process run with ``LP_NATIVE_VECTOR_WIDTH=128`` on a machine whose
    cache was filled at the default 256 bits loads the 8-wide code into a driver that
    sizes its buffers for 4-wide vectors, and the JIT code writes past them: heap
    corruption, exit 134 (``malloc(): invalid next size``) or 139, depending on the
    run (seen first on the pipeline backend's Gouraud/Phong draws, issue 30;
    ``scripts/repro_llvmpipe_128.py`` shows it without this package). Nothing in this
    project's buffers, bind groups or readbacks is involved: with a cache of the
    right width the same renders never crash, and their images are the same.

    So when the width is forced, ``MESA_SHADER_CACHE_DIR`` points at a sub-folder
    named after it, below the user's cache folder when one is set, else below Mesa's
    default (``$XDG_CACHE_HOME`` or ``~/.cache``, then ``mesa_shader_cache``). No
    image changes (the same shaders, compiled for the width in use); the cost is one
    cold compile per shader the first time a width is used. A child process that
    inherits the folder but not the width goes back to the parent folder. Must run
    before the first adapter enumeration: llvmpipe opens its cache when lavapipe
    creates its screen. A cache turned off (``MESA_SHADER_CACHE_DISABLE``) is left
    off. It lives here rather than in the pipeline backend, where the crash showed,
    because the cache serves every llvmpipe shader (the compute backend's too) and
    has to be chosen before the adapter exists (docs/backends.md, "128-bit
    vectors"; no upstream report of the bug was found)."""
    env = os.environ
    if env.get("MESA_SHADER_CACHE_DISABLE", "").strip().lower() in ("1", "true", "yes"):
        return
    width = re.sub(r"[^\w.-]", "", env.get("LP_NATIVE_VECTOR_WIDTH", ""))
    default = os.path.join(cache_home(), "mesa_shader_cache")
    base = env.get("MESA_SHADER_CACHE_DIR") or default
    inherited = _WIDTH_DIR.fullmatch(os.path.basename(os.path.normpath(base)))
    if inherited:
        base = os.path.dirname(os.path.normpath(base))
    if width:
        path = os.path.join(base, f"lp-vector-width-{width}")
        try:  # Mesa makes only the last level; without the folder it caches nothing
            os.makedirs(path, exist_ok=True)
        except OSError:
            pass
        env["MESA_SHADER_CACHE_DIR"] = path
    elif inherited:
        if base == default:
            env.pop("MESA_SHADER_CACHE_DIR", None)
        else:
            env["MESA_SHADER_CACHE_DIR"] = base


def user_cache_dir() -> str:
    """This package's folder below the user's cache folder (:func:`cache_home`, then
    ``gpu-shading``); made by whoever writes there."""
    return os.path.join(cache_home(), "gpu-shading")


_IDENTIFIER = re.compile(r"[A-Za-z_]\w*")


def _parse_with_cut_preamble(parser, parse, csource):
    """``parse(csource)`` (cffi's ``Parser._parse``) with the parser's typedefs cut to
    those that ``csource`` names.

    Why: cffi (ABI mode) parses every new type string wgpu-py passes to ``ffi.new``
    (``"WGPUDeviceDescriptor *"``, about 200 distinct ones in a first frame) with
    pycparser, after a preamble of ``typedef int NAME;`` for *every* typedef of wgpu.h
    (432 in wgpu-py 0.32's), so each first use costs milliseconds: most of the device
    creation and of a first frame's pipeline creation on lavapipe
    (docs/performance.md, "Figures behind the code"). pycparser only needs to know
    which identifiers *in the parsed text* are type names, so the preamble is cut to
    those: the parse, and so the type, is the same (``tests/gpu/test_device.py``).
    Cached per type string by cffi as before."""
    names = set(_IDENTIFIER.findall(csource))
    full = parser._declarations
    parser._declarations = {
        k: v for k, v in full.items() if not k.startswith("typedef ") or k[8:] in names
    }
    try:
        return parse(csource)
    finally:
        parser._declarations = full


#: The module of wgpu-py that parses wgpu.h when it is imported.
_FFI_MODULE = "wgpu.backends.wgpu_native._ffi"


def _header_parse_path(csource: str) -> str:
    """Where the parse of ``csource`` is kept: named by its length and CRC-32 (the
    file holds the text and the versions it was parsed with, compared on reading;
    zlib, not hashlib, whose OpenSSL adds 3.7 MB to every process)."""
    text = csource.encode()
    name = f"wgpu-h-{len(text)}-{zlib.crc32(text):08x}.pickle"
    return os.path.join(user_cache_dir(), name)


def _kept_header_parse(parse, versions: str, csource: str):
    """``parse(csource)`` for the first ``cdef`` of a fresh cffi ``FFI`` (no typedef
    known yet, so its result is a function of the text alone), kept on disk: read
    back when a process has parsed the same text with the same versions before.
    What is kept is what ``parse`` returned (the syntax tree, the macros and the
    preprocessed text cffi quotes in its errors)."""
    path = _header_parse_path(csource)
    try:
        with open(path, "rb") as f:
            kept_versions, kept_source, parsed = pickle.load(f)
        if kept_versions == versions and kept_source == csource:
            return parsed
    except Exception:  # absent, unreadable, or not what a write leaves: parse it
        pass
    parsed = parse(csource)
    folder = os.path.dirname(path)
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                kept = (versions, csource, parsed)
                pickle.dump(kept, f, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)  # whole or not at all, for concurrent processes
        except BaseException:
            os.unlink(tmp)
            raise
    except Exception:  # a read-only or full disk: parsed again next time
        pass
    return parsed


def import_wgpu_native() -> None:
    """Import wgpu-py's wgpu-native backend with its C parsing cut short (what device
    creation does first; the benchmarks time it apart).

    Importing it hands the whole of wgpu.h (108 KB of C) to ``ffi.cdef``, which parses
    it with pycparser, then parses a few type strings with the full preamble of
    :func:`_parse_with_cut_preamble`: about 0.4 s of pure Python in every process,
    holding the interpreter, so a thread that reads a mesh meanwhile waits
    (docs/performance.md, "wgpu.h parsed once"). For the import only, cffi's parser
    keeps the header's syntax tree on disk below :func:`user_cache_dir` (a pickle
    with the text and the versions of cffi, pycparser and Python it was parsed with,
    used only where both match; read back in about 20 ms) and cuts the preamble of
    the later parses. cffi builds its
    declarations from the same tree as before, so every type is the same
    (``tests/gpu/test_device.py``). A file that cannot be read or written is parsed
    as before."""
    if _FFI_MODULE in sys.modules:
        return
    try:
        import cffi
        import pycparser
        from cffi import cparser
    except Exception:  # no cffi: wgpu-py's own import says what is missing
        return
    original = cparser.Parser._parse
    versions = (
        f"cffi {cffi.__version__} pycparser {pycparser.__version__} {sys.version}"
    )

    def _parse(self, csource):
        parse = functools.partial(original, self)
        if self._declarations:
            return _parse_with_cut_preamble(self, parse, csource)
        return _kept_header_parse(parse, versions, csource)

    cparser.Parser._parse = _parse
    try:
        import wgpu.backends.wgpu_native._ffi  # noqa: F401
    except Exception:  # not the wgpu-native backend: wgpu-py reports it later
        pass
    finally:
        cparser.Parser._parse = original


def _fast_ffi_types() -> None:
    """Cut the preamble of every later type string wgpu-py's cffi parses
    (:func:`_parse_with_cut_preamble`)."""
    try:
        from wgpu.backends.wgpu_native._ffi import ffi
    except Exception:  # not the wgpu-native backend
        return
    parser = getattr(ffi, "_parser", None)
    if parser is None or getattr(parser, "_gpu_shading_fast", False):
        return
    parse = parser._parse
    parser._parse = functools.partial(_parse_with_cut_preamble, parser, parse)
    parser._gpu_shading_fast = True
    parser._gpu_shading_full_parse = parse  # tests compare the two


def _enumerate() -> list:
    _quiet_wsi_probe()
    _shader_cache_per_vector_width()
    import_wgpu_native()
    _fast_ffi_types()
    try:
        # Only Vulkan: lavapipe and every hardware driver we target speak it, and the
        # GL backend's probing prints EGL noise on headless machines.
        from wgpu.backends.wgpu_native.extras import set_instance_extras

        set_instance_extras(backends=["Vulkan"])
    except Exception:  # instance already created, or not the wgpu-native backend
        pass
    try:
        return list(wgpu.gpu.enumerate_adapters_sync())
    except Exception as exc:  # the loader itself is missing
        raise DeviceError(f"{INSTALL_HINT} ({exc})") from None


def _pick(adapters: list, choice: str):
    def kind(a) -> str:
        return a.info.get("adapter_type", "")

    software = [a for a in adapters if kind(a) == "CPU"]
    rank = {"DiscreteGPU": 0, "IntegratedGPU": 1, "VirtualGPU": 2}
    hardware = sorted(
        (a for a in adapters if kind(a) in rank), key=lambda a: rank[kind(a)]
    )
    if choice == "cpu":
        pool = software
    elif choice == "gpu":
        pool = hardware
    else:
        pool = hardware + software
    if not pool:
        found = ", ".join(f"{a.info['device']} ({kind(a)})" for a in adapters) or "none"
        want = {"cpu": "a CPU (lavapipe)", "gpu": "a hardware", "auto": "any"}[choice]
        raise DeviceError(
            f"GPU_SHADING_ADAPTER={choice}: {want} adapter is needed, found: {found}. "
            + (INSTALL_HINT if choice != "gpu" else "Use GPU_SHADING_ADAPTER=cpu.")
        )
    return pool[0]


@functools.cache
def _gpu_for(choice: str) -> Gpu:
    adapter = _pick(_enumerate(), choice)
    features = [f for f in WANTED_FEATURES if f in adapter.features]
    limits = dict(adapter.limits)
    # Ask for the adapter's own limits where we need big buffers and textures.
    required = {
        k: limits[k]
        for k in (
            "max-storage-buffer-binding-size",
            "max-buffer-size",
            "max-texture-dimension-2d",
            "max-compute-workgroup-size-x",
            "max-compute-invocations-per-workgroup",
            "max-storage-buffers-per-shader-stage",
            "max-inter-stage-shader-variables",
        )
        if k in limits
    }
    device = adapter.request_device_sync(
        required_features=features, required_limits=required
    )
    return Gpu(
        adapter=adapter,
        device=device,
        features=frozenset(features),
        limits=limits,
        info=dict(adapter.info),
    )


def get_gpu() -> Gpu:
    """The process-wide adapter and device for ``GPU_SHADING_ADAPTER``."""
    return _gpu_for(adapter_choice())


def describe(gpu: Gpu | None = None) -> str:
    """Human-readable adapter report (what ``gpu-shading info`` prints)."""
    gpu = gpu or get_gpu()
    info = gpu.info
    lines = [
        f"adapter:  {info.get('device', '?')}",
        f"type:     {info.get('adapter_type', '?')}",
        f"backend:  {info.get('backend_type', '?')}",
        f"driver:   {info.get('description', '?')}",
        f"vendor:   {info.get('vendor', '?')} (id {info.get('vendor_id', '?')})",
        "features:",
    ]
    for f in REPORTED_FEATURES:
        lines.append(f"  {f:32s} {'yes' if f in gpu.adapter.features else 'no'}")
    lines.append("limits:")
    for k in REPORTED_LIMITS:
        if k in gpu.limits:
            lines.append(f"  {k:40s} {gpu.limits[k]}")
    return "\n".join(lines)
