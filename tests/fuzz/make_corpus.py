#!/usr/bin/env python3
"""Writes the fuzz targets' seed inputs into tests/fuzz/corpus/TARGET/ (docs/fuzzing.md):
small valid files of every format each target reads, in the framing its fuzz_TARGET.cpp
describes (a first byte choosing the extension, for meshes and volumes). Standard library only.
Run from anywhere: python3 tests/fuzz/make_corpus.py"""
import gzip
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "corpus")


def put(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


# ---- meshes: the closed octahedron |x| + |y| + |z| <= 20, faces counter-clockwise from outside,
# and the same with each face split in four (32 faces) ----
def octahedron(split):
    v = [(20, 0, 0), (-20, 0, 0), (0, 20, 0), (0, -20, 0), (0, 0, 20), (0, 0, -20)]
    f = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    if split:
        mid = {}

        def m(a, b):
            k = (min(a, b), max(a, b))
            if k not in mid:
                mid[k] = len(v)
                v.append(tuple((p + q) / 2 for p, q in zip(v[a], v[b])))
            return mid[k]

        g = []
        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            g += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        f = g
    return v, f


def ply_ascii(v, f):
    s = "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n" % len(v)
    s += "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % len(f)
    s += "".join("%g %g %g\n" % p for p in v) + "".join("3 %d %d %d\n" % t for t in f)
    return s.encode()


def ply_binary(v, f, fmt="binary_little_endian", e="<"):
    s = ("ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n" % (fmt, len(v)))
    s += "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % len(f)
    b = s.encode() + b"".join(struct.pack(e + "3f", *p) for p in v)
    return b + b"".join(struct.pack(e + "B3i", 3, *t) for t in f)


def normal(v, t):
    a, b, c = (v[i] for i in t)
    u = [b[i] - a[i] for i in range(3)]
    w = [c[i] - a[i] for i in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    l = sum(x * x for x in n) ** 0.5
    return tuple(x / l for x in n)


def stl_ascii(v, f):
    s = "solid octahedron\n"
    for t in f:
        s += " facet normal %g %g %g\n  outer loop\n" % normal(v, t)
        s += "".join("   vertex %g %g %g\n" % v[i] for i in t) + "  endloop\n endfacet\n"
    return (s + "endsolid octahedron\n").encode()


def stl_binary(v, f):
    b = b"usvs fuzz seed".ljust(80, b" ") + struct.pack("<I", len(f))
    for t in f:
        b += struct.pack("<3f", *normal(v, t)) + b"".join(struct.pack("<3f", *v[i]) for i in t) + b"\0\0"
    return b


def obj(v, f):
    return ("".join("v %g %g %g\n" % p for p in v) + "".join("f %d %d %d\n" % tuple(i + 1 for i in t) for t in f)).encode()


def off(v, f):
    return ("OFF\n%d %d 0\n" % (len(v), len(f)) + "".join("%g %g %g\n" % p for p in v) +
            "".join("3 %d %d %d\n" % t for t in f)).encode()


PLY, STL, OBJ, OFF = 0, 1, 2, 3  # fuzz_mesh.cpp: first byte % 4
for split in (False, True):
    v, f = octahedron(split)
    n = "32" if split else "8"
    put("mesh", "ply_ascii_" + n, bytes([PLY]) + ply_ascii(v, f))
    put("mesh", "ply_binary_le_" + n, bytes([PLY]) + ply_binary(v, f))
    put("mesh", "stl_ascii_" + n, bytes([STL]) + stl_ascii(v, f))
    put("mesh", "stl_binary_" + n, bytes([STL]) + stl_binary(v, f))
    put("mesh", "obj_" + n, bytes([OBJ]) + obj(v, f))
    put("mesh", "off_" + n, bytes([OFF]) + off(v, f))
v, f = octahedron(False)
put("mesh", "ply_binary_be_8", bytes([PLY]) + ply_binary(v, f, "binary_big_endian", ">"))

# ---- volumes: a 6 x 5 x 4 grid, a bright ball in the middle, as uint8, int16 and float32 ----
NX, NY, NZ = 6, 5, 4
vox = [int(200 if (x - 2.5) ** 2 + (y - 2) ** 2 + (z - 1.5) ** 2 < 4 else 10)
       for z in range(NZ) for y in range(NY) for x in range(NX)]
u8 = bytes(vox)
i16 = struct.pack("<%dh" % len(vox), *[x * 3 - 100 for x in vox])
f32 = struct.pack("<%df" % len(vox), *[x * 0.5 for x in vox])
MARK = b"\n#usvs-fuzz-data\n"  # fuzz_volume.cpp: what follows is data.raw
MHA, MHD, NRRD, NHDR, NII, NIIGZ, INR, INRGZ = range(8)  # fuzz_volume.cpp: first byte % 8


def meta(etype, data, compressed=False, detached=False, extra=""):
    h = "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
    if compressed:
        data = zlib.compress(data)
        h += "CompressedData = True\nCompressedDataSize = %d\n" % len(data)
    h += extra + "Offset = -1.5 2 0.5\nElementSpacing = 0.5 0.6 0.8\nDimSize = %d %d %d\n" % (NX, NY, NZ)
    h += "ElementType = %s\nElementDataFile = %s\n" % (etype, "data.raw" if detached else "LOCAL")
    return h.encode() + (MARK[1:] if detached else b"") + data  # header, "\n" closing it, then the mark


put("volume", "mha_uchar", bytes([MHA]) + meta("MET_UCHAR", u8))
put("volume", "mha_short_compressed", bytes([MHA]) + meta("MET_SHORT", i16, compressed=True))
put("volume", "mha_float_rotated", bytes([MHA]) + meta("MET_FLOAT", f32, extra="TransformMatrix = 0 1 0 -1 0 0 0 0 1\n"))
put("volume", "mhd_uchar", bytes([MHD]) + meta("MET_UCHAR", u8, detached=True))


def nrrd(ntype, data, encoding="raw", detached=False):
    if encoding == "gzip":
        data = gzip.compress(data, mtime=0)
    h = "NRRD0004\ntype: %s\ndimension: 3\nsizes: %d %d %d\nencoding: %s\nendian: little\n" % (ntype, NX, NY, NZ, encoding)
    h += "space: left-posterior-superior\nspace directions: (0.5,0,0) (0,0.6,0) (0,0,0.8)\nspace origin: (-1.5,2,0.5)\n"
    if detached:
        return (h + "data file: data.raw\n").encode() + MARK[1:] + data
    return (h + "\n").encode() + data


put("volume", "nrrd_uchar_raw", bytes([NRRD]) + nrrd("uchar", u8))
put("volume", "nrrd_short_gzip", bytes([NRRD]) + nrrd("short", i16, "gzip"))
put("volume", "nrrd_float_raw", bytes([NRRD]) + nrrd("float", f32))
put("volume", "nhdr_uchar", bytes([NHDR]) + nrrd("uchar", u8, detached=True))


def nifti(dtype, bitpix, data):
    h = struct.pack("<i", 348) + b"\0" * 36  # sizeof_hdr, then unused fields up to dim at byte 40
    h += struct.pack("<8h", 3, NX, NY, NZ, 1, 1, 1, 1)  # dim
    h += struct.pack("<3f", 0, 0, 0)  # intent_p1..3
    h += struct.pack("<hhhh", 0, dtype, bitpix, 0)  # intent_code, datatype, bitpix, slice_start
    h += struct.pack("<8f", 1, 0.5, 0.6, 0.8, 1, 0, 0, 0)  # pixdim (qfac 1)
    h += struct.pack("<f", 352)  # vox_offset
    h += struct.pack("<ff", 1, 0)  # scl_slope, scl_inter
    h += struct.pack("<hbb", 0, 0, 0) + struct.pack("<ff", 0, 0) + struct.pack("<ff", 0, 0) + struct.pack("<ii", 0, 0)
    h += b"\0" * 80 + b"\0" * 24  # descrip, aux_file
    h += struct.pack("<hh", 1, 1)  # qform_code, sform_code
    h += struct.pack("<6f", 0, 0, 0, 1.5, -2, 0.5)  # quatern b c d, qoffset x y z
    h += struct.pack("<4f", 0.5, 0, 0, 1.5) + struct.pack("<4f", 0, 0.6, 0, -2) + struct.pack("<4f", 0, 0, 0.8, 0.5)
    h += b"\0" * 16 + b"n+1\0"
    assert len(h) == 348, len(h)
    return h + b"\0\0\0\0" + data


put("volume", "nii_uchar", bytes([NII]) + nifti(2, 8, u8))
put("volume", "nii_short", bytes([NII]) + nifti(4, 16, i16))
put("volume", "niigz_float", bytes([NIIGZ]) + gzip.compress(nifti(16, 32, f32), mtime=0))


def inr(data, kind, bits):
    h = "#INRIMAGE-4#{\nXDIM=%d\nYDIM=%d\nZDIM=%d\nVDIM=1\nTYPE=%s\nPIXSIZE=%d bits\nCPU=decm\n" % (NX, NY, NZ, kind, bits)
    h += "VX=0.5\nVY=0.6\nVZ=0.8\n"
    h = h.ljust(252, "\n") + "##}\n"
    return h.encode() + data


put("volume", "inr_uchar", bytes([INR]) + inr(u8, "unsigned fixed", 8))
put("volume", "inrgz_float", bytes([INRGZ]) + gzip.compress(inr(f32, "float", 32), mtime=0))


# ---- images: 8-bit and 16-bit grey PNGs, 24 x 20, a bright disk ----
def png(w, h, bits, px):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    rows = b""
    for y in range(h):
        rows += b"\0" + b"".join(struct.pack(">B" if bits == 8 else ">H", px(x, y)) for x in range(w))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, bits, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


disk = lambda x, y: (x - 11) ** 2 + (y - 9) ** 2 < 36
put("image", "disk_8bit.png", png(24, 20, 8, lambda x, y: 220 if disk(x, y) else 20))
put("image", "disk_16bit.png", png(24, 20, 16, lambda x, y: 50000 if disk(x, y) else 1000))

# ---- segmentation: width, height, flags, pixel size, then pixels (fuzz_segment.cpp) ----
def image(w, h, flags, pixel, px):
    return bytes([w - 1, h - 1, flags, pixel]) + bytes(px(x, y) for y in range(h) for x in range(w))


ring = lambda x, y: 30 < (x - 8) ** 2 + (y - 8) ** 2 < 49
put("segment", "disk_given_threshold", image(16, 16, 0b0100, 25, lambda x, y: 220 if (x - 7) ** 2 + (y - 8) ** 2 < 20 else 20))
put("segment", "ring_otsu_below", image(17, 17, 0b010111, 5, lambda x, y: 20 if ring(x, y) else 220))
put("segment", "two_blobs_touching_border", image(20, 12, 0b1001, 30,
                                                  lambda x, y: 250 if (x < 4 or (x - 12) ** 2 + (y - 6) ** 2 < 9) else 0))

# ---- case files: the examples' forms (poses as 6 numbers, a 4x4 matrix, a string) ----
put("case", "mesh_case.json", b'{"preop": {"mesh": "egg.ply"}, "intraop": {"mesh": "egg.ply", "probe_pose": '
    b'[-0.23, 5.72, -9.39, -121.2, -35.5, -76.26]}, "init_error": [-13.25, -1.5, 14.2, -11.5, -6.3, 9.7], '
    b'"truth": [-0.23, 5.72, -9.39, -121.2, -35.5, -76.26]}\n')
put("case", "volume_case.json", b'{"preop": {"volume": "ct.mha", "iso": 70, "facet_size": 1.0}, "intraop": {"volume": '
    b'"us.mha", "iso": 100, "probe_pose": "2.5,4.3,-7.5,-107.6,-46.0,-76.3", "pixel_mm": 0.3}, '
    b'"init": [[1,0,0,1],[0,1,0,2],[0,0,1,3],[0,0,0,1]], "truth": "0 0 0 0 0 0"}\n')
put("case", "images_case.json", b'{"preop": {"mesh": "egg.ply"}, "intraop": {"images": ["p0.png", "p1.png", "p2.png"], '
    b'"pixel_mm": 0.3, "origin": [117, 117], "iso": 100, "below": false}, "init": [0, 0, 0, 0, 0, 0]}\n')
