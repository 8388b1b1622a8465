#!/usr/bin/env python3
"""Writes the scene test files in this folder (run from it; needs only the standard library):

- latin1/: an OBJ and MTL written in Latin-1 (the material "Terraindæk"), a one-number Kd and Ke, a
  Windows path to a 4 × 4 PNG texture used as map_Kd and map_Ke;
- gltf_box/box.gltf + box.bin + checker.png: a textured, emissive cube (KHR_materials_emissive_strength)
  under a translated parent node, a triangle strip floor, a line primitive, a spot light
  (KHR_lights_punctual) and a perspective camera;
- gltf_box/box.glb: the cube alone as binary glTF, its PNG in a buffer view.
"""
import json, os, struct, zlib

def png(path_or_none, w, h, rows):
    raw = b"".join(b"\x00" + bytes(sum(r, ())) for r in rows)
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    data = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    if path_or_none:
        open(path_or_none, "wb").write(data)
    return data

# 4 × 4 texels, quadrants of one sRGB colour each: top left red, top right green, bottom left blue,
# bottom right grey.
TL, TR, BL, BR = (200, 40, 40), (40, 200, 40), (40, 40, 200), (128, 128, 128)
ROWS = [[TL, TL, TR, TR]] * 2 + [[BL, BL, BR, BR]] * 2

os.makedirs("latin1/textures", exist_ok=True)
png("latin1/textures/checker.png", 4, 4, ROWS)
obj = """# Latin-1: Terraindæk
mtllib quad.mtl
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl Terraindæk
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
"""
open("latin1/quad.obj", "wb").write(obj.encode("latin-1"))
mtl = """newmtl Terraindæk
Kd 1
Ke 2
map_Kd -s 1 1 1 textures\\checker.png
map_Ke textures\\checker.png
"""
open("latin1/quad.mtl", "wb").write(mtl.encode("latin-1"))

# The cube: 24 vertices (4 per face, own normals and coordinates), 36 indices.
faces = [((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
         ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
         ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0))]
pos, nrm, uv, idx = [], [], [], []
for n, u, v in faces:
    base = len(pos)
    for su, sv in [(-1, -1), (1, -1), (1, 1), (-1, 1)]:
        pos.append(tuple(0.5 * (n[k] + su * u[k] + sv * v[k]) for k in range(3)))
        nrm.append(n)
        uv.append(((su + 1) / 2, (1 - sv) / 2))  # glTF: v down
    idx += [base, base + 1, base + 2, base, base + 2, base + 3]
# A floor strip (4 vertices) and a line (2 vertices).
floor = [(-2, -0.5, -2), (-2, -0.5, 2), (2, -0.5, -2), (2, -0.5, 2)]
line = [(0, 1, 0), (0, 2, 0)]

def f32s(vs):
    return b"".join(struct.pack("<%df" % len(v), *v) for v in vs)

bin_ = bytearray()
views, accessors = [], []
def add(data, target=None):
    while len(bin_) % 4:
        bin_.append(0)
    views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(data), **({"target": target} if target else {})})
    bin_.extend(data)
    return len(views) - 1
def accessor(view, count, ctype, typ, vs=None):
    a = {"bufferView": view, "componentType": ctype, "count": count, "type": typ}
    if vs:
        a["min"] = [min(v[k] for v in vs) for k in range(len(vs[0]))]
        a["max"] = [max(v[k] for v in vs) for k in range(len(vs[0]))]
    accessors.append(a)
    return len(accessors) - 1
P = accessor(add(f32s(pos), 34962), 24, 5126, "VEC3", pos)
N = accessor(add(f32s(nrm), 34962), 24, 5126, "VEC3")
T = accessor(add(f32s(uv), 34962), 24, 5126, "VEC2")
I = accessor(add(struct.pack("<36H", *idx), 34963), 36, 5123, "SCALAR")
cube_bin = bytes(bin_)
FP = accessor(add(f32s(floor), 34962), 4, 5126, "VEC3", floor)
LP = accessor(add(f32s(line), 34962), 2, 5126, "VEC3", line)

material = {"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "baseColorTexture": {"index": 0}},
            "emissiveFactor": [1.0, 0.5, 0.25],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 40.0}}}
grey = {"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1]}}
gltf = {
    "asset": {"version": "2.0", "generator": "eyeglare tests/data/scenes/make.py"},
    "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],
    "extensions": {"KHR_lights_punctual": {"lights": [
        {"type": "spot", "intensity": 1500.0, "color": [1.0, 0.9, 0.8],
         "spot": {"innerConeAngle": 0.3, "outerConeAngle": 0.6}}]}},
    "scene": 0,
    "scenes": [{"nodes": [0, 3, 4]}],
    "nodes": [
        {"name": "parent", "translation": [0, 0, -3], "children": [1, 2]},
        {"name": "cube", "mesh": 0, "rotation": [0, 0.3826834, 0, 0.9238795]},
        {"name": "floor", "mesh": 1},
        {"name": "lamp", "translation": [0, 3, -3], "rotation": [-0.7071068, 0, 0, 0.7071068],
         "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"name": "camera", "translation": [0, 0.5, 2], "camera": 0},
    ],
    "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "aspectRatio": 1.5}}],
    "meshes": [
        {"primitives": [{"attributes": {"POSITION": P, "NORMAL": N, "TEXCOORD_0": T}, "indices": I, "material": 0}]},
        {"primitives": [{"attributes": {"POSITION": FP}, "mode": 5, "material": 1},
                        {"attributes": {"POSITION": LP}, "mode": 1}]},
    ],
    "materials": [material, grey],
    "textures": [{"source": 0, "sampler": 0}],
    "samplers": [{"wrapS": 10497, "wrapT": 10497}],
    "images": [{"uri": "checker.png"}],
    "buffers": [{"uri": "box.bin", "byteLength": len(bin_)}],
    "bufferViews": views,
    "accessors": accessors,
}
os.makedirs("gltf_box", exist_ok=True)
png("gltf_box/checker.png", 4, 4, ROWS)
open("gltf_box/box.bin", "wb").write(bytes(bin_))
open("gltf_box/box.gltf", "w").write(json.dumps(gltf, indent=1) + "\n")

# box.glb: the cube alone, its PNG in a buffer view.
image = png(None, 4, 4, ROWS)
glb_bin = bytearray(cube_bin)
while len(glb_bin) % 4:
    glb_bin.append(0)
image_view = {"buffer": 0, "byteOffset": len(glb_bin), "byteLength": len(image)}
glb_bin.extend(image)
while len(glb_bin) % 4:
    glb_bin.append(0)
glb = {
    "asset": {"version": "2.0", "generator": "eyeglare tests/data/scenes/make.py"},
    "extensionsUsed": ["KHR_materials_emissive_strength"],
    "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "cube", "mesh": 0}],
    "meshes": [gltf["meshes"][0]],
    "materials": [material],
    "textures": [{"source": 0}],
    "images": [{"bufferView": 4, "mimeType": "image/png"}],
    "buffers": [{"byteLength": len(glb_bin)}],
    "bufferViews": views[:4] + [image_view],
    "accessors": accessors[:4],
}
js = json.dumps(glb).encode()
js += b" " * (-len(js) % 4)
body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(glb_bin), 0x004E4942) + bytes(glb_bin)
open("gltf_box/box.glb", "wb").write(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
