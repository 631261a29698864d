#!/usr/bin/env python3
"""Mutation run of usvs's loaders (docs/bad-inputs.md): seeds of every mesh and volume format are
truncated, byte-flipped, chunk-duplicated, chunk-deleted and given huge counts, and each mutant goes
through `usvs features` (meshes) or `usvs mesh` (volumes) under a timeout and a memory cap.

Usage: scripts/mutate_inputs.py USVS_BINARY WORK_DIR [MUTANTS_PER_SEED] [SEED]
Prints one line per outcome class and the mutants that crashed, hung, ended in exit 3 or printed
more than one line; exit 0 (accepted) is counted apart: a flipped coordinate is still a mesh.
"""
import os, random, re, resource, subprocess, sys

usvs, work = os.path.abspath(sys.argv[1]), sys.argv[2]
per_seed = int(sys.argv[3]) if len(sys.argv) > 3 else 40
rng = random.Random(int(sys.argv[4]) if len(sys.argv) > 4 else 1)
os.makedirs(work, exist_ok=True)


def run(args, cwd):
    def limits():
        resource.setrlimit(resource.RLIMIT_AS, (4_000_000_000, 4_000_000_000))
    try:
        p = subprocess.run([usvs] + args, cwd=cwd, capture_output=True, timeout=10, preexec_fn=limits)
        return p.returncode, p.stderr.decode(errors="replace")
    except subprocess.TimeoutExpired:
        return "hang", ""


def seeds():
    """Seed files, written by usvs itself (phantom) and converted by its writers."""
    d = os.path.join(work, "seeds")
    os.makedirs(d, exist_ok=True)
    out = []
    for ext in ["ply", "stl", "obj", "off"]:
        f = os.path.join(d, "egg." + ext)
        subprocess.run([usvs, "phantom", "--kind", "egg", "--resolution", "4", "--out", f], capture_output=True)
        out.append(f)
    # ASCII twins of the binary PLY and STL.
    with open(os.path.join(d, "egg.off")) as f:
        lines = [l for l in f.read().split("\n") if l.strip()]
    nv, nf = map(int, lines[1].split()[:2])
    verts, faces = lines[2:2 + nv], lines[2 + nv:2 + nv + nf]
    with open(os.path.join(d, "egg_ascii.ply"), "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
                "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (nv, nf))
        f.write("\n".join(verts) + "\n" + "\n".join(faces) + "\n")
    with open(os.path.join(d, "egg_ascii.stl"), "w") as f:
        V = [list(map(float, v.split()[:3])) for v in verts]
        f.write("solid egg\n")
        for fl in faces:
            a, b, c = map(int, fl.split()[1:4])
            f.write(" facet normal 0 0 0\n  outer loop\n")
            for i in (a, b, c):
                f.write("   vertex %r %r %r\n" % tuple(V[i]))
            f.write("  endloop\n endfacet\n")
        f.write("endsolid egg\n")
    out += [os.path.join(d, "egg_ascii.ply"), os.path.join(d, "egg_ascii.stl")]
    vol = os.path.join(d, "ct.mha")
    subprocess.run([usvs, "phantom", "--volume", "ct", "--out", vol], capture_output=True)
    out.append(vol)
    return out


def mutate(data):
    kind = rng.choice(["truncate", "flip", "duplicate", "delete", "count", "header_flip"])
    n = len(data)
    if kind == "truncate":
        return kind, data[:rng.randrange(0, n)]
    if kind in ("flip", "header_flip"):
        b = bytearray(data)
        top = min(n, 400) if kind == "header_flip" else n
        for _ in range(rng.choice([1, 2, 4, 16])):
            b[rng.randrange(top)] ^= 1 << rng.randrange(8)
        return kind, bytes(b)
    a = rng.randrange(n)
    m = rng.randrange(1, max(2, n // 8))
    if kind == "duplicate":
        return kind, data[:a + m] + data[a:]
    if kind == "delete":
        return kind, data[:a] + data[a + m:]
    # A number of the header replaced by a huge, negative or zero one.
    head = data[:min(n, 600)]
    nums = [m for m in re.finditer(rb"-?\d+", head)]
    if not nums:
        return kind, data
    m = rng.choice(nums)
    new = rng.choice([b"10000000", b"4294967295", b"2147483648", b"-1", b"0", b"1000000000", b"32767"])
    return kind, data[:m.start()] + new + data[m.end():]


def main():
    classes, bad = {}, []
    for seed in seeds():
        data = open(seed, "rb").read()
        base = os.path.basename(seed)
        ext = base[base.index("."):] if base.endswith(".nii.gz") else os.path.splitext(base)[1]
        for i in range(per_seed):
            kind, m = mutate(data)
            d = os.path.join(work, "m_%s_%03d" % (base.replace(".", "_"), i))
            os.makedirs(d, exist_ok=True)
            f = "in" + ext
            open(os.path.join(d, f), "wb").write(m)
            if ext in (".mha", ".nrrd", ".nii", ".nii.gz"):
                args = ["mesh", "--volume", f, "--iso", "70", "--out", "out.ply"]
            else:
                args = ["features", "--mesh", f, "--pose=1,0.5,-0.5,30,40,20", "--json"]
            rc, err = run(args, d)
            lines = [l for l in err.split("\n") if l.startswith("usvs:")]
            if rc == 2 and len(lines) == 1 and "internal error" not in err:
                c = "exit 2"
            elif rc == 0:
                c = "exit 0 (accepted) %s %s" % (ext, kind)
            elif rc == "hang":
                c = "HANG"
            elif isinstance(rc, int) and rc < 0:
                c = "CRASH signal %d" % -rc
            else:
                c = "BAD exit %s" % rc
            classes[c] = classes.get(c, 0) + 1
            if not c.startswith("exit"):
                bad.append((c, kind, d, err.strip()[-200:]))
            else:
                for junk in os.listdir(d):
                    os.remove(os.path.join(d, junk))
                os.rmdir(d)
    for c, k in sorted(classes.items()):
        print("%-22s %d" % (c, k))
    for b in bad:
        print("%s [%s] %s: %s" % b)
    return 1 if bad else 0


sys.exit(main())
