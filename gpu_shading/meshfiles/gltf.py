"""glTF 2.0: a ``.gltf`` (JSON, its buffers as data URIs or files beside it) or a
``.glb`` (the JSON and one binary chunk).

Read: every triangle primitive (``mode`` 4, 5 or 6) of every mesh that a node of the
default scene (``scene``, else the first) places, under the node's world transform --
``matrix``, or ``translation`` / ``rotation`` / ``scale``, composed down the node tree;
a mesh placed by several nodes is drawn once per node (instancing), and a node whose
transform mirrors (a negative determinant) has its faces' winding reversed so they
still face out. ``POSITION``, ``NORMAL`` (transformed by the inverse transpose),
``COLOR_0`` (RGB of a VEC3 or VEC4, floats or normalised integers) and the indices;
sparse accessors are applied. Each primitive's ``material`` becomes that face group's
(:func:`gpu_shading.materials.from_gltf`: ``pbrMetallicRoughness`` to Cook-Torrance,
``KHR_materials_unlit`` to unlit), and ``KHR_lights_punctual`` lights become the
lecture's (:func:`light`).

Named as not simulated, once per file (:class:`~gpu_shading.errors.FileFeatureWarning`):
textures, emission, alpha modes (``BLEND``, ``MASK``) and base-colour alpha, skins,
morph targets, animations, points and lines, other material extensions, a light's
``range``. A required extension this reader cannot decode
(Draco or meshopt compression, ...) is an error.
Every error names the file and the JSON path of the bad value
(``box.gltf: accessors[2].count = -1: ...``).
"""

from __future__ import annotations

import base64
import json
import math
import struct
import urllib.parse
from pathlib import Path

import numpy as np

from ..errors import MeshError, short_repr
from ..materials import from_gltf
from ..scene import DirectionalLight, PointLight, SpotLight
from . import FileMaterial, FileMesh, Ignored, unit_colors

_COMPONENT = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
_WIDTH = {
    "SCALAR": 1,
    "VEC2": 2,
    "VEC3": 3,
    "VEC4": 4,
    "MAT2": 4,
    "MAT3": 9,
    "MAT4": 16,
}
#: Extensions whose content is read (or whose absence changes nothing drawn).
UNDERSTOOD = {"KHR_lights_punctual", "KHR_materials_unlit"}
#: The attenuation a KHR_lights_punctual point or spot light gets: inverse square
#: (glTF's physical falloff), 1 / (1 + d^2) so it stays finite at the light.
LIGHT_ATTENUATION = (1.0, 0.0, 1.0)


class _Doc:
    """The JSON with the file name, for errors that name a JSON path."""

    def __init__(self, data: dict, where: str):
        self.data, self.where = data, where

    def fail(self, path: str, value, why: str) -> MeshError:
        return MeshError(f"{self.where}: {path} = {short_repr(value, 80)}: {why}")

    def list(self, key: str) -> list:
        v = self.data.get(key, [])
        if not isinstance(v, list):
            raise self.fail(key, v, "must be an array")
        return v

    def item(self, key: str, i, path: str) -> dict:
        items = self.list(key)
        if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < len(items):
            raise self.fail(path, i, f"must index {key} (0 to {len(items) - 1})")
        if not isinstance(items[i], dict):
            raise self.fail(f"{key}[{i}]", items[i], "must be an object")
        return items[i]


def _container(data: bytes, where: str, folder: Path | None):
    """(the JSON, the GLB's binary chunk or None)."""
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise MeshError(f"{where}: a GLB file of {len(data)} bytes is truncated")
        _, version, length = struct.unpack_from("<4sII", data)
        if version != 2:
            raise MeshError(f"{where}: GLB version {version}; glTF 2.0 is read")
        if length > len(data):
            raise MeshError(
                f"{where}: the GLB header declares {length} bytes; the file has "
                f"{len(data)}"
            )
        chunks, pos = [], 12
        while pos + 8 <= length:
            size, kind = struct.unpack_from("<II", data, pos)
            if pos + 8 + size > length:
                raise MeshError(
                    f"{where}: GLB chunk {len(chunks)} declares {size} bytes, "
                    f"{length - pos - 8} are left"
                )
            chunks.append((kind, data[pos + 8 : pos + 8 + size]))
            pos += 8 + size + (-size % 4)
        if not chunks or chunks[0][0] != 0x4E4F534A:  # "JSON"
            raise MeshError(f"{where}: a GLB file without its JSON chunk")
        text = chunks[0][1]
        binary = next((c for k, c in chunks[1:] if k == 0x004E4942), None)  # "BIN"
    else:
        text, binary = data, None
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise MeshError(f"{where}: not glTF JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise MeshError(f"{where}: not glTF JSON (the top level is not an object)")
    return doc, binary


def _buffers(d: _Doc, binary, folder: Path | None) -> list[bytes]:
    out = []
    for i, b in enumerate(d.list("buffers")):
        path = f"buffers[{i}]"
        if not isinstance(b, dict):
            raise d.fail(path, b, "must be an object")
        length = b.get("byteLength")
        if isinstance(length, bool) or not isinstance(length, int) or length < 0:
            raise d.fail(f"{path}.byteLength", length, "must be an integer >= 0")
        uri = b.get("uri")
        if uri is None:
            if binary is None:
                raise d.fail(f"{path}.uri", uri, "missing (and no GLB binary chunk)")
            raw = binary
        elif not isinstance(uri, str):
            raise d.fail(f"{path}.uri", uri, "must be a string")
        elif uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            if not head.endswith(";base64"):
                raise d.fail(f"{path}.uri", uri, "a data URI must be base64")
            try:
                raw = base64.b64decode(payload, validate=True)
            except ValueError:
                raise d.fail(f"{path}.uri", uri, "not valid base64") from None
        else:
            if folder is None:
                raise d.fail(f"{path}.uri", uri, "a file beside the glTF, unread")
            try:  # a relative URI, percent-encoded ("Box%20With%20Spaces.bin")
                raw = (folder / urllib.parse.unquote(uri)).read_bytes()
            except (OSError, ValueError) as exc:
                why = getattr(exc, "strerror", None) or exc
                raise d.fail(f"{path}.uri", uri, f"cannot read it ({why})") from None
        if len(raw) < length:
            raise d.fail(
                f"{path}.byteLength", length, f"more than the {len(raw)} bytes found"
            )
        out.append(raw)
    return out


def _int(d: _Doc, obj: dict, key: str, path: str, default=None, lo=0) -> int:
    v = obj.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise d.fail(f"{path}.{key}", v, f"must be an integer >= {lo}")
    return v


def _view(d: _Doc, buffers, i: int, path: str) -> tuple[bytes, int, int, int | None]:
    """(buffer bytes, byte offset, byte length, stride) of bufferViews[i]."""
    bv = d.item("bufferViews", i, path)
    vp = f"bufferViews[{i}]"
    b = _int(d, bv, "buffer", vp)
    if b >= len(buffers):
        raise d.fail(f"{vp}.buffer", b, f"must index buffers (0 to {len(buffers) - 1})")
    offset = _int(d, bv, "byteOffset", vp, 0)
    length = _int(d, bv, "byteLength", vp, None, 1)
    if offset + length > len(buffers[b]):
        raise d.fail(
            f"{vp}.byteLength", length,
            f"bytes {offset}..{offset + length} beyond buffers[{b}] "
            f"({len(buffers[b])} bytes)",
        )  # fmt: skip
    stride = bv.get("byteStride")
    if stride is not None:
        stride = _int(d, bv, "byteStride", vp, None, 4)
    return buffers[b], offset, length, stride


def accessor(d: _Doc, buffers, i: int, path: str) -> np.ndarray:
    """accessors[i] as float64 (or int64) [count, width] (normalised integers in
    [0, 1] or [-1, 1])."""
    a = d.item("accessors", i, path)
    ap = f"accessors[{i}]"
    ct = a.get("componentType")
    if ct not in _COMPONENT:
        raise d.fail(f"{ap}.componentType", ct, f"must be one of {sorted(_COMPONENT)}")
    kind = a.get("type")
    if kind not in _WIDTH:
        raise d.fail(f"{ap}.type", kind, f"must be one of {', '.join(_WIDTH)}")
    count = _int(d, a, "count", ap, None, 0)
    width, dt = _WIDTH[kind], np.dtype(_COMPONENT[ct]).newbyteorder("<")
    if "bufferView" in a:
        buf, view_offset, length, stride = _view(d, buffers, a["bufferView"],
                                                 f"{ap}.bufferView")  # fmt: skip
        within = _int(d, a, "byteOffset", ap, 0)
        elem = width * dt.itemsize
        stride = stride or elem
        need = (count - 1) * stride + elem if count else 0
        if within + need > length:
            raise d.fail(
                f"{ap}.count", count,
                f"{count} elements of {elem} bytes (stride {stride}) from byte "
                f"{within} run past the end of bufferViews[{a['bufferView']}] "
                f"({length} bytes)",
            )  # fmt: skip
        offset = view_offset + within
        view = np.ndarray((count, width), dt, buf, offset, (stride, dt.itemsize))
        arr = np.array(view)
    else:
        arr = np.zeros((count, width), dt)  # all zeros, unless sparse says otherwise
    sparse = a.get("sparse")
    if sparse is not None:
        sp = f"{ap}.sparse"
        if not isinstance(sparse, dict):
            raise d.fail(sp, sparse, "must be an object")
        n = _int(d, sparse, "count", sp, None, 1)
        idx, vals = sparse.get("indices", {}), sparse.get("values", {})
        ict = idx.get("componentType")
        if ict not in (5121, 5123, 5125):
            raise d.fail(f"{sp}.indices.componentType", ict, "must be 5121, 5123, 5125")
        ib, io, _, _ = _view(d, buffers, idx.get("bufferView"),
                             f"{sp}.indices.bufferView")  # fmt: skip
        vb, vo, _, _ = _view(d, buffers, vals.get("bufferView"),
                             f"{sp}.values.bufferView")  # fmt: skip
        it = np.dtype(_COMPONENT[ict]).newbyteorder("<")
        io += _int(d, idx, "byteOffset", f"{sp}.indices", 0)
        vo += _int(d, vals, "byteOffset", f"{sp}.values", 0)
        try:
            where_ = np.frombuffer(ib, it, n, io).astype(np.int64)
            new = np.frombuffer(vb, dt, n * width, vo).reshape(n, width)
        except ValueError:
            raise d.fail(sp, n, "its indices or values run past their buffer") from None
        if (where_ >= count).any():
            raise d.fail(f"{sp}.indices", int(where_.max()), f"beyond count {count}")
        arr = arr.copy()
        arr[where_] = new
    if a.get("normalized") and dt.kind in "iu":
        top = float(np.iinfo(dt).max)
        return np.maximum(arr.astype(np.float64) / top, -1.0)
    if dt.kind == "f":
        return arr.astype(np.float64)
    return arr.astype(np.int64)


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _numbers(d: _Doc, obj: dict, key: str, n: int, path: str, default):
    v = obj.get(key, default)
    if (
        not isinstance(v, list)
        or len(v) != n
        or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        or not all(math.isfinite(x) for x in v)
    ):
        raise d.fail(f"{path}.{key}", v, f"must be {n} finite numbers")
    return [float(x) for x in v]


def local_matrix(d: _Doc, node: dict, path: str) -> np.ndarray:
    """A node's parent_from_node (float64 [4, 4])."""
    if "matrix" in node:
        m = np.array(_numbers(d, node, "matrix", 16, path, None)).reshape(4, 4).T
        return m  # column-major in the file
    t = _numbers(d, node, "translation", 3, path, [0.0, 0.0, 0.0])
    q = _numbers(d, node, "rotation", 4, path, [0.0, 0.0, 0.0, 1.0])
    s = _numbers(d, node, "scale", 3, path, [1.0, 1.0, 1.0])
    norm = math.sqrt(sum(c * c for c in q))
    if norm == 0:
        raise d.fail(f"{path}.rotation", q, "must be a unit quaternion (x, y, z, w)")
    m = np.eye(4)
    m[:3, :3] = _quat_matrix([c / norm for c in q]) @ np.diag(s)
    m[:3, 3] = t
    return m


def light(d: _Doc, spec: dict, path: str, world: np.ndarray, ignored: Ignored):
    """A KHR_lights_punctual light placed by a node (``world``: world_from_node) as
    the lecture's: intensity = ``color * intensity`` (candela for point and spot, lux
    for directional, as given); point and spot lights fall off as
    :data:`LIGHT_ATTENUATION`; a spot's cone is its ``outerConeAngle``, and its
    exponent puts half intensity half-way between the inner and outer angles. A light
    shines down its node's -Z axis."""
    kind = spec.get("type")
    if kind not in ("directional", "point", "spot"):
        raise d.fail(f"{path}.type", kind, "must be directional, point or spot")
    color = _numbers(d, spec, "color", 3, path, [1.0, 1.0, 1.0])
    inten = spec.get("intensity", 1.0)
    if isinstance(inten, bool) or not isinstance(inten, (int, float)) or inten < 0:
        raise d.fail(f"{path}.intensity", inten, "must be a number >= 0")
    if "range" in spec:
        ignored.add("light range (glTF's cut-off distance)", path)
    intensity = tuple(max(c, 0.0) * float(inten) for c in color)
    z = world[:3, 2] / max(np.linalg.norm(world[:3, 2]), 1e-300)
    origin = tuple(float(x) for x in world[:3, 3])
    if kind == "directional":
        return DirectionalLight(direction=tuple(z), intensity=intensity)
    if kind == "point":
        return PointLight(origin, intensity, LIGHT_ATTENUATION)
    cone = spec.get("spot", {})
    outer = cone.get("outerConeAngle", math.pi / 4)
    inner = cone.get("innerConeAngle", 0.0)
    if not (isinstance(outer, (int, float)) and 0 < outer <= math.pi / 2):
        raise d.fail(f"{path}.spot.outerConeAngle", outer, "must be in (0, pi/2]")
    if not (isinstance(inner, (int, float)) and 0 <= inner < outer):
        raise d.fail(f"{path}.spot.innerConeAngle", inner, "must be in [0, outer)")
    mid = math.cos(0.5 * (inner + outer))
    exponent = math.log(0.5) / math.log(mid) if mid < 1.0 else 0.0
    return SpotLight(
        position=origin,
        direction=tuple(-z),
        cutoff_deg=math.degrees(outer),
        exponent=exponent,
        intensity=intensity,
        attenuation=LIGHT_ATTENUATION,
    )


def _materials(d: _Doc, ignored: Ignored) -> tuple[FileMaterial, ...]:
    out = []
    for i, m in enumerate(d.list("materials")):
        path = f"materials[{i}]"
        if not isinstance(m, dict):
            raise d.fail(path, m, "must be an object")
        pbr = m.get("pbrMetallicRoughness", {})
        if not isinstance(pbr, dict):
            raise d.fail(f"{path}.pbrMetallicRoughness", pbr, "must be an object")
        pp = f"{path}.pbrMetallicRoughness"
        base = _numbers(d, pbr, "baseColorFactor", 4, pp, [1.0, 1.0, 1.0, 1.0])
        if not all(0 <= c <= 1 for c in base):
            raise d.fail(f"{pp}.baseColorFactor", base, "must be in [0, 1]")
        factors = []
        for key in ("metallicFactor", "roughnessFactor"):
            v = pbr.get(key, 1.0)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not (0 <= v <= 1)
            ):
                raise d.fail(f"{pp}.{key}", v, "must be a number in [0, 1]")
            factors.append(float(v))
        for key in ("baseColorTexture", "metallicRoughnessTexture"):
            if key in pbr:
                ignored.add(key, pp, kind="textures")
        for key in ("normalTexture", "occlusionTexture", "emissiveTexture"):
            if key in m:
                ignored.add(key, path, kind="textures")
        emissive = m.get("emissiveFactor", [0, 0, 0])
        if isinstance(emissive, list) and any(emissive):
            ignored.add("emission (emissiveFactor)", path)
        mode = m.get("alphaMode", "OPAQUE")
        if mode in ("BLEND", "MASK"):
            ignored.add(f"alpha mode {mode}", path)
        elif mode != "OPAQUE":
            raise d.fail(f"{path}.alphaMode", mode, "must be OPAQUE, MASK or BLEND")
        if base[3] < 1.0 and mode != "OPAQUE":
            ignored.add("base colour alpha (opacity)", pp)
        ext = m.get("extensions", {}) if isinstance(m.get("extensions"), dict) else {}
        for name in ext:
            if name != "KHR_materials_unlit":
                ignored.add(name, path, kind="material extensions")
        unlit = "KHR_materials_unlit" in ext
        material, became = from_gltf(base, factors[0], factors[1], unlit)
        name = (
            m.get("name") if isinstance(m.get("name"), str) and m.get("name") else path
        )
        given = (
            f"baseColorFactor {' '.join(f'{c:.4g}' for c in base[:3])}, metallic "
            f"{factors[0]:g}, roughness "
            f"{factors[1]:g}" + (", KHR_materials_unlit" if unlit else "")
        )
        out.append(FileMaterial(name, material, path, f"{given} -> {became}"))
    return tuple(out)


def _triangles(d, mode: int, idx: np.ndarray, path: str) -> np.ndarray:
    if mode == 4:
        if len(idx) % 3:
            raise d.fail(f"{path}.indices", len(idx), "not a multiple of 3 (triangles)")
        return idx.reshape(-1, 3)
    if len(idx) < 3:
        return np.zeros((0, 3), np.int64)
    k = np.arange(len(idx) - 2)
    if mode == 5:  # strip: every other triangle flipped to keep its orientation
        a, b, c = idx[k], idx[k + 1], idx[k + 2]
        odd = (k % 2) == 1
        return np.stack([np.where(odd, b, a), np.where(odd, a, b), c], axis=1)
    return np.stack([np.full(len(k), idx[0]), idx[k + 1], idx[k + 2]], axis=1)  # fan


def read_gltf(data: bytes, where: str, folder: Path | None) -> FileMesh:
    """Read a glTF or GLB file (bytes); ``folder``: where its buffer files are."""
    doc, binary = _container(data, where, folder)
    d = _Doc(doc, where.split(" = ")[-1])
    asset = doc.get("asset", {})
    version = str(asset.get("version", "")) if isinstance(asset, dict) else ""
    if not version.startswith("2."):
        raise d.fail("asset.version", version or None, "glTF 2.0 is read")
    required = doc.get("extensionsRequired", [])
    for name in required if isinstance(required, list) else []:
        if name not in UNDERSTOOD:
            raise d.fail(
                "extensionsRequired", required,
                f"needs {name}, which this reader cannot decode (gltf-transform or "
                "Blender can write the file without it)",
            )  # fmt: skip
    ignored = Ignored(d.where)
    buffers = _buffers(d, binary, folder)
    materials = _materials(d, ignored)
    for key, what in (("skins", "skins"), ("animations", "animations")):
        if d.list(key):
            ignored.add(what)
    light_specs = []
    ext = doc.get("extensions", {})
    if isinstance(ext, dict) and isinstance(ext.get("KHR_lights_punctual"), dict):
        light_specs = ext["KHR_lights_punctual"].get("lights", [])
        if not isinstance(light_specs, list):
            raise d.fail("extensions.KHR_lights_punctual.lights", light_specs,
                         "must be an array")  # fmt: skip
    scenes = d.list("scenes")
    if scenes:
        si = doc.get("scene", 0)
        roots = d.item("scenes", si, "scene").get("nodes", [])
    else:  # no scene: every node that no node names as a child is a root
        children = {c for n in d.list("nodes") if isinstance(n, dict)
                    for c in n.get("children", [])}  # fmt: skip
        roots = [i for i in range(len(d.list("nodes"))) if i not in children]
    pos_l, nrm_l, col_l, face_l, mat_l, lights = [], [], [], [], [], []
    all_normals, any_colours, offset, primitives = True, False, 0, 0
    meshes_cache: dict[int, list] = {}

    def mesh_parts(mi: int, path: str) -> list:
        if mi in meshes_cache:
            return meshes_cache[mi]
        mesh = d.item("meshes", mi, path)
        parts = []
        prims = mesh.get("primitives", [])
        if not isinstance(prims, list):
            raise d.fail(f"meshes[{mi}].primitives", prims, "must be an array")
        for pi, prim in enumerate(prims):
            pp = f"meshes[{mi}].primitives[{pi}]"
            if not isinstance(prim, dict):
                raise d.fail(pp, prim, "must be an object")
            mode = prim.get("mode", 4)
            if mode not in range(7):
                raise d.fail(f"{pp}.mode", mode, "must be 0 to 6")
            if mode < 4:
                ignored.add(f"points and lines (mode {mode})", pp)
                continue
            if prim.get("targets"):
                ignored.add("morph targets", pp)
            attrs = prim.get("attributes", {})
            if not isinstance(attrs, dict) or "POSITION" not in attrs:
                raise d.fail(f"{pp}.attributes", attrs, "needs POSITION")
            p = accessor(d, buffers, attrs["POSITION"], f"{pp}.attributes.POSITION")
            if p.shape[1] != 3:
                raise d.fail(f"{pp}.attributes.POSITION", attrs["POSITION"], "not VEC3")
            n = None
            if "NORMAL" in attrs:
                n = accessor(d, buffers, attrs["NORMAL"], f"{pp}.attributes.NORMAL")
                if n.shape != p.shape:
                    raise d.fail(f"{pp}.attributes.NORMAL", attrs["NORMAL"],
                                 "must be VEC3, one per position")  # fmt: skip
            c = None
            if "COLOR_0" in attrs:
                c = accessor(d, buffers, attrs["COLOR_0"], f"{pp}.attributes.COLOR_0")
                if c.shape[1] not in (3, 4) or len(c) != len(p):
                    raise d.fail(f"{pp}.attributes.COLOR_0", attrs["COLOR_0"],
                                 "must be VEC3 or VEC4, one per position")  # fmt: skip
                if c.dtype.kind != "f":  # integers without "normalized": as stored
                    c = unit_colors(c, None)
                if c.shape[1] == 4 and (c[:, 3] < 1).any():
                    ignored.add("vertex colour alpha (opacity)", pp)
                c = np.clip(c[:, :3], 0.0, 1.0)
            if "indices" in prim:
                idx = accessor(d, buffers, prim["indices"], f"{pp}.indices").ravel()
                if idx.dtype.kind == "f":
                    raise d.fail(f"{pp}.indices", prim["indices"], "must be integers")
            else:
                idx = np.arange(len(p), dtype=np.int64)
            if len(idx) and (idx.min() < 0 or idx.max() >= len(p)):
                raise d.fail(f"{pp}.indices", int(idx.max()),
                             f"out of range for {len(p)} vertices")  # fmt: skip
            tri = _triangles(d, mode, idx.astype(np.int64), pp)
            mat = prim.get("material", -1)
            if mat != -1:
                d.item("materials", mat, f"{pp}.material")
            parts.append((p, n, c, tri, mat))
        meshes_cache[mi] = parts
        return parts

    def visit(ni: int, parent: np.ndarray, chain: tuple):
        nonlocal all_normals, any_colours, offset, primitives
        path = f"nodes[{ni}]"
        if ni in chain:
            raise d.fail(path, ni, "is its own ancestor (a cycle in the node tree)")
        node = d.item("nodes", ni, path)
        world = parent @ local_matrix(d, node, path)
        if "skin" in node:
            ignored.add("skins", path)
        next_ext = node.get("extensions", {})
        if isinstance(next_ext, dict) and "KHR_lights_punctual" in next_ext:
            li = next_ext["KHR_lights_punctual"].get("light")
            lp = f"extensions.KHR_lights_punctual.lights[{li}]"
            if not (isinstance(li, int) and 0 <= li < len(light_specs)):
                where = f"{path}.extensions.KHR_lights_punctual.light"
                count = len(light_specs)
                raise d.fail(where, li, f"must index the file's {count} lights")
            lights.append(light(d, light_specs[li], lp, world, ignored))
        if "mesh" in node:
            m3 = world[:3, :3]
            flip = np.linalg.det(m3) < 0
            nrm_m = np.linalg.inv(m3).T if abs(np.linalg.det(m3)) > 0 else None
            for p, n, c, tri, mat in mesh_parts(node["mesh"], f"{path}.mesh"):
                pw = p @ m3.T + world[:3, 3]
                pos_l.append(pw)
                if n is not None and nrm_m is not None:
                    nw = n @ nrm_m.T
                    nw /= np.maximum(np.linalg.norm(nw, axis=1, keepdims=True), 1e-300)
                    nrm_l.append(nw)
                else:
                    all_normals = False
                    nrm_l.append(np.zeros_like(pw))
                any_colours |= c is not None
                col_l.append(c if c is not None else np.ones_like(pw))
                t = tri[:, [0, 2, 1]] if flip else tri
                face_l.append(t + offset)
                mat_l.append(np.full(len(t), mat, np.int64))
                offset += len(pw)
                primitives += 1
        for ci in node.get("children", []):
            visit(ci, world, (*chain, ni))

    for r in roots:
        visit(r, np.eye(4), ())
    if not pos_l:
        pos_l, face_l, mat_l = (
            [np.zeros((0, 3))],
            [np.zeros((0, 3), np.int64)],
            [np.zeros(0, np.int64)],
        )
        nrm_l = col_l = [np.zeros((0, 3))]
    faces = np.concatenate(face_l)
    notes = [
        f"glTF: {len(d.list('nodes'))} node(s), {primitives} primitive(s) placed, "
        f"{len(faces):,} triangles",
        f"materials: {len(materials)}",
    ]
    if lights:
        notes.append(f"lights: {len(lights)} (KHR_lights_punctual)")
    return FileMesh(
        np.concatenate(pos_l),
        faces,
        np.concatenate(nrm_l) if all_normals else None,
        np.concatenate(col_l) if any_colours else None,
        f"{len(faces):,} triangles in {primitives} primitive(s)",
        face_material=np.concatenate(mat_l) if materials else None,
        materials=materials,
        lights=tuple(lights),
        ignored=ignored.lines(),
        notes=tuple(notes),
        has_normals=all_normals and primitives > 0,
    )
