#!/usr/bin/env python3
"""Mutation run of usvs's loaders (docs/bad-inputs.md). Seeds of every input kind (meshes: PLY
ascii and binary, STL ascii and binary, OBJ, OFF; volumes: MetaImage .mha raw and zlib, .mhd +
.raw, NRRD raw, gzip, ascii and detached, NIfTI .nii and .nii.gz, INRIMAGE .inr and .inr.gz, the
ITK writers' files, a DICOM folder when one is installed; case files with meshes, volumes and PNG
images) are mutated: truncation, bit flips anywhere or in the header, a duplicated or deleted
chunk, header numbers replaced by absurd ones (huge, negative, zero, NaN, 1e400, 1e-300),
binary header fields overwritten, detached data files made too long or too short, case-file
numbers, types and paths replaced (-1e400, 1e-300, wrong types, huge arrays, /dev/zero), images
a case names damaged. Each mutant runs through `usvs features` (meshes), `usvs mesh` (volumes)
or `usvs register` (case files) under a timeout and a 4 GB address-space limit.

Usage: scripts/mutate_inputs.py USVS_BINARY WORK_DIR [MUTANTS_PER_SEED] [SEED] [JOBS]
Prints a count per outcome class, then every mutant that crashed, hung, ended in exit 3, printed
more than one line or an error that does not name the file, and every accepted mutant (exit 0 or
1) with what was changed, so that each can be judged (a flipped coordinate is still a mesh, a
flipped voxel of raw data still a volume). Failing mutants are kept in WORK_DIR.
"""
import concurrent.futures as cf
import gzip
import json
import os
import random
import re
import resource
import shutil
import struct
import subprocess
import sys
import zlib

usvs, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
per_seed = int(sys.argv[3]) if len(sys.argv) > 3 else 40
rng = random.Random(int(sys.argv[4]) if len(sys.argv) > 4 else 1)
jobs = int(sys.argv[5]) if len(sys.argv) > 5 else 2
TIMEOUT = 20
os.makedirs(work, exist_ok=True)
SEEDS = os.path.join(work, "seeds")

# ------------------------------------------------------------------------------------------
# Seeds


def write(name, data):
    p = os.path.join(SEEDS, name)
    os.makedirs(os.path.dirname(p), exist_ok=True)
    with open(p, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())
    return p


def usvs_quiet(*args):
    subprocess.run([usvs] + list(args), capture_output=True, cwd=SEEDS)


def mesh_seeds():
    for ext in ["ply", "stl", "obj", "off"]:
        usvs_quiet("phantom", "--kind", "egg", "--resolution", "4", "--out", "egg." + ext)
    with open(os.path.join(SEEDS, "egg.off")) as f:
        lines = [l for l in f.read().split("\n") if l.strip()]
    nv, nf = map(int, lines[1].split()[:2])
    verts, faces = lines[2:2 + nv], lines[2 + nv:2 + nv + nf]
    write("egg_ascii.ply", "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
          "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (nv, nf) +
          "\n".join(verts) + "\n" + "\n".join(faces) + "\n")
    V = [list(map(float, v.split()[:3])) for v in verts]
    F = [list(map(int, fl.split()[1:4])) for fl in faces]
    s = "solid egg\n"
    for a, b, c in F:
        s += " facet normal 0 0 0\n  outer loop\n" + "".join("   vertex %r %r %r\n" % tuple(V[i]) for i in (a, b, c))
        s += "  endloop\n endfacet\n"
    write("egg_ascii.stl", s + "endsolid egg\n")
    body = b"".join(struct.pack(">3f", *v) for v in V) + b"".join(struct.pack(">B3i", 3, *t) for t in F)
    write("egg_be.ply", ("ply\nformat binary_big_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                         "property float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n" % (nv, nf)).encode() + body)
    return [("mesh", n) for n in ["egg.ply", "egg_be.ply", "egg_ascii.ply", "egg.stl", "egg_ascii.stl", "egg.obj", "egg.off"]]


# A 20 x 18 x 16 grid, a bright ball in the middle, as uint8, int16 and float32.
NX, NY, NZ = 20, 18, 16
VOX = [200 if (x - 9.5) ** 2 + (y - 8.5) ** 2 + (z - 7.5) ** 2 < 36 else 10 for z in range(NZ) for y in range(NY) for x in range(NX)]
U8 = bytes(VOX)
I16 = struct.pack("<%dh" % len(VOX), *[v * 3 - 100 for v in VOX])
F32 = struct.pack("<%df" % len(VOX), *[v * 0.5 for v in VOX])


def meta(etype, data, compressed=False, detached=None):
    h = "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
    if compressed:
        data = zlib.compress(data)
        h += "CompressedData = True\nCompressedDataSize = %d\n" % len(data)
    h += "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = -9.5 -10.2 -11.25\nElementSpacing = 1 1.2 1.5\nDimSize = %d %d %d\n" % (NX, NY, NZ)
    h += "ElementType = %s\nElementDataFile = %s\n" % (etype, detached or "LOCAL")
    return h.encode() + (b"" if detached else data), data


def nrrd(ntype, data, encoding="raw", detached=None):
    if encoding == "gzip":
        data = gzip.compress(data, mtime=0)
    elif encoding == "ascii":
        data = (" ".join(str(v) for v in data) + "\n").encode()
    h = "NRRD0004\ntype: %s\ndimension: 3\nsizes: %d %d %d\nencoding: %s\nendian: little\n" % (ntype, NX, NY, NZ, encoding)
    h += "space: left-posterior-superior\nspace directions: (1,0,0) (0,1.2,0) (0,0,1.5)\nspace origin: (-9.5,-10.2,-11.25)\n"
    if detached:
        return (h + "data file: %s\n" % detached).encode(), data
    return (h + "\n").encode() + data, data


def nifti(dtype, bitpix, data):
    h = struct.pack("<i", 348) + b"\0" * 36
    h += struct.pack("<8h", 3, NX, NY, NZ, 1, 1, 1, 1)
    h += struct.pack("<3f", 0, 0, 0) + struct.pack("<hhhh", 0, dtype, bitpix, 0)
    h += struct.pack("<8f", 1, 1, 1.2, 1.5, 1, 0, 0, 0) + struct.pack("<f", 352) + struct.pack("<ff", 1, 0)
    h += struct.pack("<hbb", 0, 0, 0) + struct.pack("<ff", 0, 0) + struct.pack("<ff", 0, 0) + struct.pack("<ii", 0, 0)
    h += b"\0" * 104 + struct.pack("<hh", 1, 1) + struct.pack("<6f", 0, 0, 0, 1.5, -2, 0.5)
    h += struct.pack("<4f", 1, 0, 0, 1.5) + struct.pack("<4f", 0, 1.2, 0, -2) + struct.pack("<4f", 0, 0, 1.5, 0.5)
    h += b"\0" * 16 + b"n+1\0"
    assert len(h) == 348
    return h + b"\0\0\0\0" + data


def inr(data, kind, bits):
    h = "#INRIMAGE-4#{\nXDIM=%d\nYDIM=%d\nZDIM=%d\nVDIM=1\nTYPE=%s\nPIXSIZE=%d bits\nCPU=decm\nVX=1\nVY=1.2\nVZ=1.5\n" % (
        NX, NY, NZ, kind, bits)
    return h.ljust(252, "\n").encode() + b"##}\n" + data


def volume_seeds():
    out = []
    out.append(("volume", os.path.basename(write("u8.mha", meta("MET_UCHAR", U8)[0]))))
    out.append(("volume", os.path.basename(write("i16_z.mha", meta("MET_SHORT", I16, compressed=True)[0]))))
    h, d = meta("MET_FLOAT", F32, detached="f32.raw")
    write("f32.mhd", h), write("f32.raw", d)
    out.append(("volume", "f32.mhd"))
    h, d = meta("MET_SHORT", I16, compressed=True, detached="i16z.zraw")
    write("i16z.mhd", h), write("i16z.zraw", d)
    out.append(("volume", "i16z.mhd"))
    out.append(("volume", os.path.basename(write("u8.nrrd", nrrd("uchar", U8)[0]))))
    out.append(("volume", os.path.basename(write("i16_gz.nrrd", nrrd("short", I16, "gzip")[0]))))
    out.append(("volume", os.path.basename(write("u8_ascii.nrrd", nrrd("uchar", VOX, "ascii")[0]))))
    h, d = nrrd("short", I16, detached="i16.raw")
    write("i16.nhdr", h), write("i16.raw", d)
    out.append(("volume", "i16.nhdr"))
    h, d = nrrd("float", F32, "gzip", detached="f32.raw.gz")
    write("f32gz.nhdr", h), write("f32.raw.gz", d)
    out.append(("volume", "f32gz.nhdr"))
    out.append(("volume", os.path.basename(write("i16.nii", nifti(4, 16, I16)))))
    out.append(("volume", os.path.basename(write("u8.nii", nifti(2, 8, U8)))))
    out.append(("volume", os.path.basename(write("f32.nii.gz", gzip.compress(nifti(16, 32, F32), mtime=0)))))
    out.append(("volume", os.path.basename(write("u8.inr", inr(U8, "unsigned fixed", 8)))))
    out.append(("volume", os.path.basename(write("i16.inr", inr(I16, "signed fixed", 16)))))
    out.append(("volume", os.path.basename(write("f32.inr.gz", gzip.compress(inr(F32, "float", 32), mtime=0)))))
    # ITK's own writers (usvs phantom): their headers as written in practice.
    for name in ["ct.mha", "ct.nrrd", "ct.nii.gz", "ct.nii", "ct.mhd"]:
        usvs_quiet("phantom", "--volume", "ct", "--out", name)
        if os.path.exists(os.path.join(SEEDS, name)):
            out.append(("volume", name))
    dcm = "/usr/share/doc/libgdcm3.0/examples/00191113.dcm"
    if os.path.exists(dcm):  # one multi-frame file: a DICOM folder of one series
        os.makedirs(os.path.join(SEEDS, "dicom"), exist_ok=True)
        shutil.copy(dcm, os.path.join(SEEDS, "dicom", "slice.dcm"))
        out.append(("dicom", "dicom"))
    return out


def png(w, h, px):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    rows = b"".join(b"\0" + bytes(px(x, y) for x in range(w)) for y in range(h))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def case_seeds():
    usvs_quiet("phantom", "--kind", "egg", "--resolution", "3", "--out", "egg3.off")
    pose = [1, 0.5, -0.5, 30, 40, 20]
    write("mesh_case.json", json.dumps({"preop": {"mesh": "egg3.off"}, "intraop": {"mesh": "egg3.off", "probe_pose": pose},
                                        "init": [2, 0, 0, 33, 38, 22], "truth": pose}))
    write("init_error_case.json", json.dumps({"preop": {"mesh": "egg3.off"}, "intraop": {"mesh": "egg3.off", "probe_pose": "1,0.5,-0.5,30,40,20"},
                                              "init_error": [1, -1, 0.5, 3, -2, 2], "truth": "pose.txt", "fov": {"US0": "rect:-30,30,-5,40"}}))
    write("pose.txt", "1 0.5 -0.5 30 40 20\n")
    write("volume_case.json", json.dumps({"preop": {"volume": "u8.mha", "iso": 70, "facet_size": 2.0},
                                          "intraop": {"volume": "i16_gz.nrrd", "iso": 70, "probe_pose": [0.5, -0.5, 0.2, 5, -5, 10],
                                                      "pixel_mm": 0.5, "half_width_mm": 15, "smoothing_mm": 0.6, "sweep_mm": 0},
                                          "init": [1, 0, 0, 8, -2, 12]}))
    disk = lambda cx, cy, r: (lambda x, y: 220 if (x - cx) ** 2 + (y - cy) ** 2 < r * r else 20)
    write("us0.png", png(64, 48, disk(32, 20, 12)))
    write("us1.png", png(64, 48, disk(30, 22, 10)))
    write("us2.png", png(64, 48, disk(33, 18, 11)))
    imgs = [{"plane": "US%d" % i, "file": "us%d.png" % i, "spacing": [0.3, 0.3], "origin": [32, 0]} for i in range(3)]
    write("images_case.json", json.dumps({"preop": {"mesh": "egg3.off"}, "intraop": {"images": imgs, "iso": 100, "pieces": "largest"},
                                          "init": [0, 0, 0, 0, 0, 0]}))
    return [("case", n) for n in ["mesh_case.json", "init_error_case.json", "volume_case.json", "images_case.json"]]


# ------------------------------------------------------------------------------------------
# Mutations: each returns (description, bytes)

ABSURD_INTS = [b"10000000", b"4294967295", b"4294967296", b"2147483648", b"-1", b"-22", b"0", b"1000000000", b"32767",
               b"9223372036854775808", b"18446744073709551617", b"65536"]
ABSURD_REALS = [b"nan", b"-nan", b"inf", b"-inf", b"1e400", b"-1e400", b"1e-300", b"-1e-320", b"1e308", b"0", b"-0", b"-1",
                b"1e-30", b"1e30", b"0x1p3", b"abc", b""]


def header_end(data):
    """The length of the text header of a file (where its payload starts), roughly."""
    for mark in (b"end_header\n", b"ElementDataFile = LOCAL\n", b"\n\n", b"##}\n"):
        i = data.find(mark)
        if 0 <= i < 4096:
            return i + len(mark)
    if data[:4] in (struct.pack("<i", 348), struct.pack(">i", 348)):
        return 352
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return 33
    if data[:2] != b"\x1f\x8b" and len(data) >= 84 and not data.lstrip().startswith(b"solid"):
        return 84  # binary STL
    return min(len(data), 600)


def mutate_bytes(data):
    """A mutation that changes the bytes."""
    while True:
        desc, m = mutate_bytes_once(data)
        if m != data:
            return desc, m


def mutate_bytes_once(data):
    n = len(data)
    hdr = max(1, header_end(data))
    kind = rng.choice(["truncate", "flip", "header_flip", "header_flip", "duplicate", "delete", "number", "number", "field", "field", "binary_field"])
    if kind == "truncate":
        at = rng.choice([rng.randrange(0, n), rng.randrange(0, min(n, hdr + 8)), n - rng.randrange(1, min(n, 16) + 1)])
        return "truncate at %d of %d" % (at, n), data[:at]
    if kind in ("flip", "header_flip"):
        b = bytearray(data)
        top = min(n, hdr) if kind == "header_flip" else n
        where = []
        for _ in range(rng.choice([1, 1, 2, 4, 16])):
            i = rng.randrange(top)
            b[i] ^= 1 << rng.randrange(8)
            where.append(i)
        return "%s at %s (header %d bytes)" % (kind, sorted(where)[:6], hdr), bytes(b)
    if kind in ("duplicate", "delete"):
        a = rng.randrange(n)
        m = rng.randrange(1, max(2, rng.choice([8, 64, n // 8])))
        if kind == "duplicate":
            return "duplicate %d bytes at %d" % (m, a), data[:a + m] + data[a:]
        return "delete %d bytes at %d" % (m, a), data[:a] + data[a + m:]
    if kind == "number":  # a number of the (text) header replaced by an absurd one
        nums = list(re.finditer(rb"[-+]?\d+(\.\d*)?([eE][-+]?\d+)?", data[:hdr]))
        if not nums:
            return mutate_bytes_once(data)
        m = rng.choice(nums)
        new = rng.choice(ABSURD_INTS + ABSURD_REALS)
        return "number %r at %d -> %r" % (m.group(0)[:20], m.start(), new), data[:m.start()] + new + data[m.end():]
    if kind == "field":  # a whole "key = value" / "key: value" / "KEY=value" line of a text header
        lines = list(re.finditer(rb"(?m)^([A-Za-z][A-Za-z _]*?)\s*(=|:)\s*(.*)$", data[:hdr]))
        if not lines:
            return mutate_bytes_once(data)
        m = rng.choice(lines)
        choice = rng.randrange(4)
        if choice == 0:  # the line removed
            return "field %r removed" % m.group(1), data[:m.start()] + data[m.end() + 1:]
        if choice == 1:  # the line repeated
            return "field %r repeated" % m.group(1), data[:m.end() + 1] + data[m.start():m.end() + 1] + data[m.end() + 1:]
        vals = ABSURD_INTS + ABSURD_REALS + [b"LIST", b"/dev/zero", b"MET_STRING", b"MET_OTHER", b"bzip2", b"-1 -1 -1",
                                             b"1 2 3 4 5 6 7 8 9 10 11 12", b"0 0 0", b"1e9 1e9 1e9", b"(0,0,0) (0,0,0) (0,0,0)",
                                             b"(nan,0,0) (0,1,0) (0,0,1)", b"12", b"3", b"2", b"%d %d" % (NX, NY)]
        new = rng.choice(vals)
        return "field %r = %r" % (m.group(1), new), data[:m.start(3)] + new + data[m.end(3):]
    # binary_field: a 2-, 4- or 8-byte word of the first 352 bytes overwritten (NIfTI, STL, PNG headers)
    top = min(n, hdr if hdr > 16 else 352)
    at = rng.randrange(0, max(1, top - 8))
    fmt = rng.choice(["<h", "<i", "<f", "<d", ">I", "<I"])
    val = rng.choice({"<h": [0, -1, 32767, -32768, 1], "<i": [0, -1, 2 ** 31 - 1, 348, 540], "<f": [0.0, -1.0, float("nan"), float("inf"), 1e38, 1e-40],
                      "<d": [float("nan"), 1e300, -1.0], ">I": [0, 2 ** 31, 2 ** 32 - 1, 100000], "<I": [0, 2 ** 31, 10 ** 7, 2 ** 32 - 1]}[fmt])
    w = struct.pack(fmt, val)
    return "word %s %r at %d" % (fmt, val, at), data[:at] + w + data[at + len(w):]


JSON_VALUES = [-1e400, 1e400, 1e-300, -1e-300, 1e308, -1, 0, 1e6, 1e9, "nan", "abc", None, True, [], {}, [[]], "/dev/zero", "/dev/null",
               "/", "", ".", "nowhere.off", [1] * 100000, "1e400,0,0,0,0,0", "0,0,0,0,0,nan", [1, 2, 3, 4, 5, 6, 7], [[1, 0, 0, 0]] * 4]


def mutate_json(text):
    """A value of the case replaced, a key removed, a path pointed at a special file, or the
    literal text damaged."""
    doc = json.loads(text)
    paths = []

    def walk(x, path):
        paths.append(path)
        if isinstance(x, dict):
            for k, v in x.items():
                walk(v, path + [k])
        elif isinstance(x, list):
            for i, v in enumerate(x):
                walk(v, path + [i])
    walk(doc, [])
    paths = paths[1:]
    kind = rng.choice(["value", "value", "value", "remove", "literal", "literal", "deep"])
    path = rng.choice(paths)
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    if kind == "remove":
        if isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent.pop(path[-1])
        return "remove %s" % path, json.dumps(doc).encode()
    if kind in ("deep", "literal"):  # text json.dumps cannot write: deep nesting, out-of-range literals
        depth = rng.choice([1000, 100000])
        new = rng.choice(["[" * depth + "]" * depth, "-1e400", "1e-400", "333333e333333", "-0e999999", "1e309", "NaN", "-Infinity",
                          "18446744073709551616", "-9223372036854775809", "1.5e-320"])
        parent[path[-1]] = "__MUTANT__"
        return "%s %s = %s" % (kind, path, new[:24]), json.dumps(doc).replace('"__MUTANT__"', new, 1).encode()
    new = rng.choice(JSON_VALUES)
    parent[path[-1]] = new
    s = json.dumps(doc).replace("Infinity", "1e400").replace("NaN", "nan")
    return "%s %s = %s" % (kind, path, json.dumps(new)[:40]), s.encode()


# ------------------------------------------------------------------------------------------
# Runs


def limits():
    resource.setrlimit(resource.RLIMIT_AS, (4_000_000_000, 4_000_000_000))
    os.nice(10)


def run(args, cwd):
    try:
        p = subprocess.run([usvs] + args, cwd=cwd, capture_output=True, timeout=TIMEOUT, preexec_fn=limits)
        return p.returncode, p.stderr.decode(errors="replace")
    except subprocess.TimeoutExpired:
        return "hang", ""


def prepare(job):
    """Writes one mutant folder: the mutated file and the files it needs beside it."""
    kind, seed, i = job
    d = os.path.join(work, "m_%s_%03d" % (seed.replace(".", "_"), i))
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    target = seed
    if kind == "case":
        # The case text, or a file the case names.
        needs = ["egg3.off", "pose.txt", "u8.mha", "i16_gz.nrrd", "us0.png", "us1.png", "us2.png"]
        for f in needs:
            shutil.copy(os.path.join(SEEDS, f), d)
        shutil.copy(os.path.join(SEEDS, seed), d)
        named = {"mesh_case.json": ["egg3.off"], "init_error_case.json": ["pose.txt", "egg3.off"],
                 "volume_case.json": ["u8.mha", "i16_gz.nrrd"], "images_case.json": ["us0.png", "us1.png", "us2.png"]}[seed]
        if rng.random() < 0.6:
            desc, data = mutate_json(open(os.path.join(SEEDS, seed)).read())
        else:
            target = rng.choice(named)
            desc, data = mutate_bytes(open(os.path.join(SEEDS, target), "rb").read())
        open(os.path.join(d, target), "wb").write(data)
        return d, target, "%s: %s" % (target, desc), ["register", seed, "--json"]
    if kind == "dicom":
        os.makedirs(os.path.join(d, "dicom"))
        desc, data = mutate_bytes(open(os.path.join(SEEDS, "dicom", "slice.dcm"), "rb").read())
        open(os.path.join(d, "dicom", "slice.dcm"), "wb").write(data)
        # an iso above every value: a volume that loads ends at once ("no voxel inside")
        return d, "dicom", "slice.dcm: " + desc, ["mesh", "--volume", "dicom", "--iso", "1e9", "--out", "out.ply"]
    # Detached headers: the header or the data file is mutated.
    companions = {"f32.mhd": "f32.raw", "i16z.mhd": "i16z.zraw", "i16.nhdr": "i16.raw", "f32gz.nhdr": "f32.raw.gz", "ct.mhd": "ct.raw"}
    comp = companions.get(seed)
    if comp:
        shutil.copy(os.path.join(SEEDS, comp), d)
        if rng.random() < 0.4:
            target = comp
    desc, data = mutate_bytes(open(os.path.join(SEEDS, target), "rb").read())
    open(os.path.join(d, target), "wb").write(data)
    if target != seed:
        shutil.copy(os.path.join(SEEDS, seed), d)
    desc = "%s: %s" % (target, desc)
    if kind == "mesh":
        return d, seed, desc, ["features", "--mesh", seed, "--pose=1,0.5,-0.5,30,40,20", "--json"]
    return d, seed, desc, ["mesh", "--volume", seed, "--iso", "70", "--out", "out.ply", "--facet-size", "2"]


def classify(job_and_prep):
    (kind, seed, i), (d, target, desc, args) = job_and_prep
    rc, err = run(args, d)
    lines = [l for l in err.split("\n") if l.strip()]
    errors = [l for l in lines if l.startswith("usvs:")]
    last = lines[-1] if lines else ""
    if rc == "hang":
        c = "HANG"
    elif isinstance(rc, int) and rc < 0:
        c = "CRASH signal %d" % -rc
    elif rc == 3 or "internal error" in err:
        c = "EXIT 3"
    elif rc == 2:
        name = os.path.basename(seed)
        if len(errors) != 1 or not last.startswith("usvs: error:"):
            c = "EXIT 2, not one error line"
        elif kind == "dicom" and "no voxel" in last:
            c = "accepted (exit 2 after loading: no voxel above the iso)"
        elif name not in last and target not in last:
            c = "EXIT 2, file not named"
        else:
            c = "exit 2"
    elif rc in (0, 1):
        c = "accepted (exit %d)" % rc
    else:
        c = "EXIT %s" % rc
    return c, kind, d, desc, " ".join(args), (last if lines else "")[-220:]


def main():
    shutil.rmtree(SEEDS, ignore_errors=True)
    os.makedirs(SEEDS)
    seeds = mesh_seeds() + volume_seeds() + case_seeds()
    # The seeds themselves must be accepted, or the run proves nothing.
    for kind, s in seeds:
        if kind == "mesh":
            rc, err = run(["features", "--mesh", s, "--pose=1,0.5,-0.5,30,40,20", "--json"], SEEDS)
        elif kind == "case":
            rc, err = run(["register", s, "--json"], SEEDS)
        elif kind == "dicom":
            rc, err = run(["mesh", "--volume", s, "--iso", "1e9", "--out", "seed_out.ply"], SEEDS)
            rc = 0 if "no voxel" in err else rc
        else:
            rc, err = run(["mesh", "--volume", s, "--iso", "70", "--out", "seed_out.ply", "--facet-size", "2"], SEEDS)
        if rc not in (0, 1):
            print("seed %s refused (%s): %s" % (s, rc, err.strip()[-300:]))
            return 2
    jobs_list = [(kind, s, i) for kind, s in seeds for i in range(per_seed)]
    prepared = [(j, prepare(j)) for j in jobs_list]  # sequential: the mutations follow the seed
    classes, keep = {}, []
    with cf.ThreadPoolExecutor(max_workers=jobs) as pool:
        for c, kind, d, desc, cmd, last in pool.map(classify, prepared):
            classes[c] = classes.get(c, 0) + 1
            if c == "exit 2":
                shutil.rmtree(d, ignore_errors=True)
            else:
                keep.append((c, kind, d, desc, cmd, last))
    print("%d mutants of %d seeds (%s)" % (len(prepared), len(seeds), ", ".join(sorted({k for k, _ in seeds}))))
    for c, k in sorted(classes.items()):
        print("%-58s %d" % (c, k))
    for c, kind, d, desc, cmd, last in sorted(keep):
        print("%s | %s | %s | %s | %s" % (c, os.path.basename(d), desc, cmd, last))
    return 1 if any(c.startswith(("HANG", "CRASH", "EXIT")) for c, *_ in keep) else 0


sys.exit(main())
