# Does Blender load a facexfer GLB as it is? Run inside Blender (check_blender_load.sh does):
#   blender -b --factory-startup --python-exit-code 1 --python bench/peer/blender_load.py -- OUT.glb
# Imports OUT.glb with Blender's own glTF importer (File > Import > glTF 2.0, default options)
# and checks what a user would rely on, against the GLB read here independently of facexfer:
#  - one mesh object with the GLB's vertices, in the GLB's order (glTF Y-up becomes Blender's
#    Z-up: (x, y, z) -> (x, -z, y)). With one primitive per material, Blender's importer takes
#    each primitive's vertices (those its triangles use, in index order) one primitive after the
#    other, so a vertex on a border between materials comes in once per primitive: that order;
#  - one material slot per primitive, named as the GLB's material, and each texture's image
#    packed in the .blend with the GLB's bytes;
#  - a shape key per morph target, named by the mesh's extras.targetNames in their order, each
#    key at the neutral plus that target's displacement (every vertex, to 1e-6 of the mesh size);
#  - with an animation of morph weights (transfer --frames), a shape-key action with one curve
#    per morph, a key per frame, at the GLB's weights, spaced as the GLB's times.
# Prints one line per check and raises (exit code 1 with --python-exit-code 1) on the first
# failure.
import json
import struct
import sys

import numpy

# Debian 12's Blender 3.4.1 ships a glTF importer that calls numpy.bool, which numpy 1.24 (also
# Debian 12's) removed: every glTF import fails with "module 'numpy' has no attribute 'bool'"
# (KhronosGroup/glTF-Blender-IO#1844, fixed in Blender 3.5). The alias meant the builtin.
if "bool" not in vars(numpy):
    numpy.bool = bool

import bpy  # noqa: E402 (Blender's module, after the shim)

COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
INDEX_TYPES = {5121: numpy.uint8, 5123: numpy.uint16, 5125: numpy.uint32}


def read_glb(path):
    data = open(path, "rb").read()
    magic, version, _ = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67 or version != 2:
        raise SystemExit(f"{path}: not a glTF 2.0 binary (.glb)")
    offset, doc, blob = 12, None, b""
    while offset < len(data):
        length, kind = struct.unpack_from("<II", data, offset)
        chunk = data[offset + 8:offset + 8 + length]
        if kind == 0x4E4F534A:
            doc = json.loads(chunk)
        elif kind == 0x004E4942:
            blob = chunk
        offset += 8 + length
    return doc, blob


def accessor(doc, blob, index):
    """Float accessor as an (n, k) array, sparse values applied."""
    a = doc["accessors"][index]
    n, k = a["count"], COMPONENTS[a["type"]]
    if a["componentType"] != 5126:
        raise SystemExit(f"accessor {index}: expected floats")
    x = numpy.zeros((n, k), numpy.float32)
    if "bufferView" in a:
        view = doc["bufferViews"][a["bufferView"]]
        x = numpy.frombuffer(blob, numpy.float32, n * k, view.get("byteOffset", 0) + a.get("byteOffset", 0)).reshape(n, k).copy()
    if "sparse" in a:
        s = a["sparse"]
        iv, vv = doc["bufferViews"][s["indices"]["bufferView"]], doc["bufferViews"][s["values"]["bufferView"]]
        idx = numpy.frombuffer(blob, INDEX_TYPES[s["indices"]["componentType"]], s["count"],
                               iv.get("byteOffset", 0) + s["indices"].get("byteOffset", 0))
        x[idx] = numpy.frombuffer(blob, numpy.float32, s["count"] * k,
                                  vv.get("byteOffset", 0) + s["values"].get("byteOffset", 0)).reshape(-1, k)
    return x


def indices(doc, blob, index):
    """An index accessor (uint8/16/32) as a flat array."""
    a = doc["accessors"][index]
    view = doc["bufferViews"][a["bufferView"]]
    return numpy.frombuffer(blob, INDEX_TYPES[a["componentType"]], a["count"],
                            view.get("byteOffset", 0) + a.get("byteOffset", 0))


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what, flush=True)
    if not ok:
        raise RuntimeError(what)


def to_blender(x):
    return numpy.stack([x[:, 0], -x[:, 2], x[:, 1]], 1)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 1:
        raise SystemExit("usage: blender -b --python blender_load.py -- OUT.glb")
    path = argv[0]
    doc, blob = read_glb(path)
    mesh = doc["meshes"][0]
    prims = mesh["primitives"]
    names = mesh.get("extras", {}).get("targetNames", [])
    positions = {p["attributes"]["POSITION"] for p in prims}
    check(len(positions) == 1, f"{path}: its {len(prims)} primitive(s) share one vertex array")
    V = accessor(doc, blob, prims[0]["attributes"]["POSITION"])
    T = [accessor(doc, blob, t["POSITION"]) for t in prims[0].get("targets", [])]
    # The vertices as Blender's importer lays them out (see the top).
    order = numpy.concatenate([numpy.unique(indices(doc, blob, p["indices"])) for p in prims])
    V = V[order]
    T = [t[order] for t in T]
    check(len(names) == len(T), f"{len(T)} morph targets, {len(names)} names in extras.targetNames")

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    objects = [o for o in bpy.data.objects if o.type == "MESH"]
    check(len(objects) == 1, f"Blender {bpy.app.version_string} made {len(objects)} mesh object(s) (1 expected)")
    me = objects[0].data
    n = len(me.vertices)
    check(n == len(V), f"{n} vertices in Blender, {len(V)} in the GLB (primitive by primitive)")
    materials = doc.get("materials", [])
    want = [materials[p["material"]].get("name", "") for p in prims if "material" in p]
    slots = [m.name for m in me.materials if m is not None]
    check(slots == want, f"material slots {slots} (the GLB's {want})")
    for m in materials:
        tex = m.get("pbrMetallicRoughness", {}).get("baseColorTexture")
        if tex is None:
            continue
        view = doc["bufferViews"][doc["images"][doc["textures"][tex["index"]]["source"]]["bufferView"]]
        mat = bpy.data.materials[m["name"]]
        images = [nd.image for nd in mat.node_tree.nodes if nd.type == "TEX_IMAGE" and nd.image]
        sizes = [im.packed_file.size if im.packed_file else 0 for im in images]
        check(view["byteLength"] in sizes, f"material {m['name']}: its base colour image is packed in Blender "
                                           f"({sizes} bytes, the GLB's {view['byteLength']})")

    def coords(key):  # a shape key's points, or the mesh's vertices
        c = numpy.zeros(3 * n, numpy.float32)
        (key if isinstance(key, bpy.types.bpy_prop_collection) else key.data).foreach_get("co", c)
        return c.reshape(-1, 3)

    size = float(numpy.ptp(V, axis=0).max())
    tol = 1e-6 * size
    keys = me.shape_keys.key_blocks if me.shape_keys else []
    if not T:  # a mesh without morph targets: no shape keys, its vertices are the neutral
        check(len(keys) == 0, f"{len(keys)} shape keys (none expected: no morph targets)")
        err = float(numpy.abs(coords(me.vertices) - to_blender(V)).max())
        check(err <= tol, f"the vertices are the GLB's, in its order (max error {err:.3g})")
        return
    check(len(keys) == len(T) + 1, f"{len(keys)} shape keys (the basis and {len(T)} morphs expected)")
    check([k.name for k in keys][1:] == names, "shape keys named by extras.targetNames, in order")
    err = float(numpy.abs(coords(keys[0]) - to_blender(V)).max())
    check(err <= tol, f"the basis is the GLB's neutral, in its vertex order (max error {err:.3g})")
    worst, largest = 0.0, 0.0
    for i, t in enumerate(T):
        worst = max(worst, float(numpy.abs(coords(keys[i + 1]) - to_blender(V + t)).max()))
        largest = max(largest, float(numpy.abs(t).max()))
    check(worst <= tol, f"every shape key is the neutral plus its morph target (max error {worst:.3g}; "
                        f"largest displacement {largest:.3g})")

    anims = doc.get("animations", [])
    if not anims:
        print("ok    no animation in the GLB, none expected")
        return
    channel = next(c for c in anims[0]["channels"] if c["target"]["path"] == "weights")
    sampler = anims[0]["samplers"][channel["sampler"]]
    times = accessor(doc, blob, sampler["input"])[:, 0]
    weights = accessor(doc, blob, sampler["output"])[:, 0].reshape(len(times), len(T))
    action = me.shape_keys.animation_data.action if me.shape_keys.animation_data else None
    check(action is not None, f"the animation '{anims[0].get('name', '')}' is a shape-key action in Blender")
    curves = {fc.data_path: fc for fc in action.fcurves}
    frames = None
    for j, name in enumerate(names):
        fc = curves.get(f'key_blocks["{name}"].value')
        if fc is None:
            check(False, f"a curve for the shape key {name}")
        co = numpy.array([p.co[:] for p in fc.keyframe_points])
        if len(co) != len(times) or numpy.abs(co[:, 1] - weights[:, j]).max() > 1e-6:
            check(False, f"{name}: {len(co)} keys at the GLB's {len(times)} weights")
        frames = co[:, 0]
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    spacing = float(numpy.abs((frames - frames[0]) / fps - (times - times[0])).max()) if len(times) > 1 else 0.0
    check(spacing <= 1e-3, f"{len(names)} curves of {len(times)} keys at the GLB's weights, frames spaced as its "
                           f"times at {fps:g} fps (max {spacing:.2g} s off)")


main()
