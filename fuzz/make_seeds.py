#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into fuzz/seeds/<target>/.

Small closed meshes (tetrahedron, octahedron, cube with quads) in every encoding the readers
handle, plus a few variants (OBJ slashes and negative indices, OFF counts on the header line,
PLY extra properties, a multi-solid ASCII STL). Run from the repository root:
    python3 fuzz/make_seeds.py
"""
import os
import struct

TET = ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)],
       [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)])
OCT = ([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)],
       [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)])
CUBE = ([(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)],
        [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)])
MESHES = {"tet": TET, "oct": OCT, "cube": CUBE}


def tris(faces):
    for f in faces:
        for j in range(1, len(f) - 1):
            yield (f[0], f[j], f[j + 1])


def obj(v, f, style=0):
    out = ["# seed\n", "o seed\n"]
    out += [f"v {x} {y} {z}\n" for x, y, z in v]
    if style == 1:
        out += ["vt 0 0\n", "vn 0 0 1\n"]
    n = len(v)
    for face in f:
        if style == 0:
            out.append("f " + " ".join(str(i + 1) for i in face) + "\n")
        elif style == 1:
            out.append("f " + " ".join(f"{i + 1}/1/1" for i in face) + "\n")
        else:
            out.append("f " + " ".join(str(i - n) for i in face) + "\n")
    return "".join(out).encode()


def off(v, f, style=0):
    head = f"OFF {len(v)} {len(f)} 0\n" if style else f"OFF\n# comment\n{len(v)} {len(f)} 0\n"
    body = "".join(f"{x} {y} {z}\n" for x, y, z in v)
    body += "".join(f"{len(face)} " + " ".join(map(str, face)) + "\n" for face in f)
    return (head + body).encode()


def stl_ascii(v, f, solids=1):
    out = []
    t = list(tris(f))
    per = (len(t) + solids - 1) // solids
    for s in range(solids):
        out.append(f"solid seed{s}\n")
        for a, b, c in t[s * per:(s + 1) * per]:
            out.append("  facet normal 0 0 0\n    outer loop\n")
            for i in (a, b, c):
                out.append("      vertex {} {} {}\n".format(*v[i]))
            out.append("    endloop\n  endfacet\n")
        out.append(f"endsolid seed{s}\n")
    return "".join(out).encode()


def stl_binary(v, f):
    t = list(tris(f))
    out = bytearray(b"binary seed".ljust(80, b" "))
    out += struct.pack("<I", len(t))
    for a, b, c in t:
        out += struct.pack("<3f", 0, 0, 0)
        for i in (a, b, c):
            out += struct.pack("<3f", *v[i])
        out += b"\0\0"
    return bytes(out)


def ply(v, f, encoding, extra=False):
    fmt = {"ascii": "ascii", "le": "binary_little_endian", "be": "binary_big_endian"}[encoding]
    head = [f"ply\nformat {fmt} 1.0\ncomment seed\n", f"element vertex {len(v)}\n",
            "property float x\nproperty float y\nproperty float z\n"]
    if extra:
        head.append("property uchar red\n")
        head[2] = "property double x\nproperty double y\nproperty double z\n"
    head.append(f"element face {len(f)}\n")
    head.append("property list uchar int vertex_indices\n" if not extra
                else "property list int uint vertex_index\nproperty float quality\n")
    head.append("end_header\n")
    h = "".join(head).encode()
    if encoding == "ascii":
        body = ""
        for p in v:
            body += " ".join(map(str, p)) + (" 7" if extra else "") + "\n"
        for face in f:
            body += f"{len(face)} " + " ".join(map(str, face)) + (" 0.5" if extra else "") + "\n"
        return h + body.encode()
    e = "<" if encoding == "le" else ">"
    body = bytearray()
    for p in v:
        body += struct.pack(e + ("3d" if extra else "3f"), *p)
        if extra:
            body += b"\x07"
    for face in f:
        if extra:
            body += struct.pack(e + "i", len(face)) + struct.pack(e + f"{len(face)}I", *face)
            body += struct.pack(e + "f", 0.5)
        else:
            body += struct.pack(e + "B", len(face)) + struct.pack(e + f"{len(face)}i", *face)
    return h + bytes(body)


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "seeds")
    seeds = {"obj": {}, "off": {}, "stl": {}, "ply": {}}
    for name, (v, f) in MESHES.items():
        for style in range(3):
            seeds["obj"][f"{name}_{style}.obj"] = obj(v, f, style)
        for style in range(2):
            seeds["off"][f"{name}_{style}.off"] = off(v, f, style)
        seeds["stl"][f"{name}_ascii.stl"] = stl_ascii(v, f)
        seeds["stl"][f"{name}_binary.stl"] = stl_binary(v, f)
        for enc in ("ascii", "le", "be"):
            seeds["ply"][f"{name}_{enc}.ply"] = ply(v, f, enc)
            seeds["ply"][f"{name}_{enc}_extra.ply"] = ply(v, f, enc, extra=True)
    seeds["stl"]["oct_two_solids.stl"] = stl_ascii(*OCT, solids=2)
    # The sniff target's first byte picks the file name (see fuzz_targets/sniff.rs): 0 is a
    # name without extension, 6 is `.txt`.
    seeds["sniff"] = {}
    for target in ("obj", "off", "stl", "ply"):
        for i, (fname, data) in enumerate(sorted(seeds[target].items())):
            if "oct" in fname or "cube" in fname:
                seeds["sniff"][fname + ".sniff"] = bytes([0 if i % 2 else 6]) + data
    for target, files in seeds.items():
        d = os.path.join(root, target)
        os.makedirs(d, exist_ok=True)
        for fname, data in files.items():
            with open(os.path.join(d, fname), "wb") as out:
                out.write(data)


if __name__ == "__main__":
    main()
