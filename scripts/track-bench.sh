#!/usr/bin/env bash
# The tracking tables of docs/benchmarks.md ("Tracking"): the three controllers of usvs track
# on the four spheres, the egg and a liver-sized mesh (the blob of `usvs phantom --kind blob
# --resolution 71` scaled 4x: about 216 x 160 x 128 mm, 100 820 faces), against amplitude,
# period, rate and latency; the largest breathing motion each still tracks. Prints Markdown.
# Assumes build/bin/usvs is built (bash scripts/build.sh --target usvs); USVS=path measures another binary.
set -euo pipefail
usvs=${USVS:-build/bin/usvs}  # the binary to measure
cd "$(dirname "$0")/.."
mkdir -p build/track-bench
liver=build/track-bench/liver.ply
if [ ! -f "$liver" ]; then
  "$usvs" phantom --kind blob --resolution 71 --out build/track-bench/blob71.ply >/dev/null
  # Scale the binary PLY's float vertices by 4 (header and faces unchanged).
  python3 - build/track-bench/blob71.ply "$liver" <<'PY'
import array, sys
data = open(sys.argv[1], 'rb').read()
end = data.index(b'end_header\n') + len(b'end_header\n')
header = data[:end].decode()
assert 'binary_little_endian' in header and 'property float x' in header
n = int(header.split('element vertex ')[1].split()[0])
v = array.array('f', data[end:end + 12 * n])  # little-endian floats, as on this machine
assert sys.byteorder == 'little'
v = array.array('f', (4 * x for x in v))
open(sys.argv[2], 'wb').write(data[:end] + v.tobytes() + data[end + 12 * n:])
PY
fi
exec nice -n 10 python3 - "$liver" "$usvs" <<'PY'
import json, subprocess, sys
liver, usvs = sys.argv[1], sys.argv[2]
meshes = [("four spheres", "meshes/four_spheres.ply", "2,3,1,10,20,30"),
          ("egg", "meshes/egg.ply", "3,1,-1,10,15,20"),
          ("liver-sized", liver, "8,12,4,10,20,30")]
names = ["proportional", "kalman", "repetitive"]

def run(mesh, view, motion, rate=25, latency=1, duration=20):
    p = subprocess.run([usvs, "track", "--mesh", mesh, "--view=" + view, "--motion", motion,
                        "--rate", str(rate), "--latency", str(latency), "--duration", str(duration), "--json"],
                       capture_output=True, text=True)
    if p.returncode not in (0, 1):
        return None
    return {r["controller"]: r for r in json.loads(p.stdout)["runs"]}

def cell(r):
    if r is None: return "refused"
    s = "%.3g" % r["rms_t_mm"]
    return s + (" (%d lost)" % r["lost_frames"] if r["lost_frames"] else "")

def table(title, cases):
    print("\n" + title + "\n")
    print("| mesh | motion | rate Hz | latency | " + " | ".join(names) + " | best / eq. 1 |")
    print("|---|---|---|---|" + "---|" * (len(names) + 1))
    for label, mesh, view in meshes:
        for motion, rate, latency, duration in cases:
            r = run(mesh, view, motion, rate, latency, duration)
            if r is None:
                print("| %s | `%s` | %g | %d | refused |||" % (label, motion, rate, latency)); continue
            best = min(r[n]["rms_t_mm"] for n in names[1:])
            ratio = r["proportional"]["rms_t_mm"] / max(best, 1e-12)
            print("| %s | `%s` | %g | %d | %s | %.0fx |" % (label, motion, rate, latency,
                  " | ".join(cell(r[n]) for n in names), ratio), flush=True)

table("Amplitude (breathing, 4 s, N = 2; rms_t_mm after the first period)",
      [("breathing:%d,4,2" % a, 25, 1, 20) for a in (5, 15, 25)])
table("Period: breathing (15 mm, N = 2) and heartbeat-like (5 mm, N = 3)",
      [("breathing:15,%g,2" % T, 30, 1, 20) for T in (3, 6)] + [("breathing:5,%g,3" % T, 30, 1, 10) for T in (0.8, 1.2)])
table("Rate and latency (breathing 15 mm, 4 s, N = 2)",
      [("breathing:15,4,2", f, d, 20) for f in (10, 30, 60) for d in (1, 2)])
table("With rotation (breathing with an in-phase turn about a tilted axis)",
      [("breathing:15,4,2,1,0,1,8", 20, 1, 20), ("breathing:12,3.5,2,0,1,1,5", 30, 1, 20)])

print("\nLargest amplitude tracked (rms_t_mm < 0.5 and no lost image), amplitudes 5..50 mm by 5\n")
print("| mesh | motion | " + " | ".join(names) + " | ms_per_step (kalman) |")
print("|---|---|" + "---|" * (len(names) + 1))
for label, mesh, view in meshes:
    for form, rate, duration in (("breathing:%d,4,2", 25, 20), ("breathing:%d,1,3", 30, 10)):
        best = {n: None for n in names}; ms = None
        for a in range(5, 55, 5):
            r = run(mesh, view, form % a, rate, 1, duration)
            if r is None: break
            ms = r["kalman"]["ms_per_step"] if ms is None else ms
            ok = [n for n in names if r[n]["rms_t_mm"] < 0.5 and r[n]["lost_frames"] == 0]
            for n in ok: best[n] = a
            if not ok: break
        print("| %s | `%s` at %d Hz | %s | %.3f |" % (label, form.replace("%d", "A"), rate,
              " | ".join("%s mm" % best[n] if best[n] else "none" for n in names), ms or 0), flush=True)
PY
