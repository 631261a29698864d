"""`usvs features --json` through fields of view, as a user sees it: the clipped moments against
an independent clip of the exact sections (Sutherland-Hodgman against the rectangle's sides and
against the fan's edges and polygons inscribed in and circumscribed about its arcs), and
`L_full` against central differences of `s` from the same command. Random poses and fields of
view on several meshes (a body of revolution, a union of spheres, a torus, an organ-sized
ellipsoid), with the awkward cases: the apex inside the object, R_MIN = 0, half-angles up to
90 deg, rectangles partly or wholly outside the section, the whole image inside the object,
holes and loops crossing the border (docs/field-of-view.md)."""
import json

import numpy as np
import pytest

import usvs

CHORDS = 2000  # chords per fan arc of the reference polygons


# ---- the reference clipper ----

def clip_half_plane(P, n, c):
    """Sutherland-Hodgman: the part of the closed polygon P (k, 2) where n . p <= c. Applied
    loop by loop to the section's loops it keeps their signed moments exactly (the edges it
    adds along the line cancel between loops or bound the kept part)."""
    if len(P) == 0:
        return P
    d = P @ n - c
    if np.all(d <= 0):
        return P
    if np.all(d > 0):
        return P[:0]
    Q, dq = np.roll(P, -1, axis=0), np.roll(d, -1)
    inside, crosses = d <= 0, (d <= 0) != (dq <= 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(crosses, d / (d - dq), 0.0)
    X = P + t[:, None] * (Q - P)
    pts = np.stack([P, X], axis=1).reshape(-1, 2)
    keep = np.stack([inside, crosses], axis=1).reshape(-1)
    return pts[keep]


def clip_convex(loops, half_planes):
    out = []
    for P in loops:
        for n, c in half_planes:
            P = clip_half_plane(P, n, c)
            if len(P) == 0:
                break
        if len(P) >= 3:
            out.append(P)
    return out


def moments(loops):
    """m_ij (i + j <= 3) of closed polygons, signed, by the triangle fan from the first point
    (the projected integrals of x^i y^j over each triangle, exact for polynomials of degree 3
    by the 7-point Strang-Fix rule on the triangle)."""
    # Degree-3-exact rule on the reference triangle: the vertices, edge midpoints and centroid.
    bary = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [.5, .5, 0], [0, .5, .5], [.5, 0, .5], [1 / 3, 1 / 3, 1 / 3]])
    wts = np.array([3, 3, 3, 8, 8, 8, 27]) / 60.0
    m = np.zeros((4, 4))
    for P in loops:
        if len(P) < 3:
            continue
        o = P[0]
        A, B = P[1:-1], P[2:]
        area = 0.5 * ((A[:, 0] - o[0]) * (B[:, 1] - o[1]) - (A[:, 1] - o[1]) * (B[:, 0] - o[0]))
        pts = bary[:, 0, None, None] * o + bary[:, 1, None, None] * A[None] + bary[:, 2, None, None] * B[None]
        for i in range(4):
            for j in range(4 - i):
                m[i, j] += np.sum(wts[:, None] * pts[..., 0] ** i * pts[..., 1] ** j * area[None])
    return m


def fan_half_planes(apex, half, r, chords, circumscribed):
    """The wedge of the fan intersected with a polygon inscribed in (or circumscribed about) the
    circle of radius r about the apex, across the wedge: half-planes n . p <= c."""
    ax, ay = apex
    c, s = np.cos(half), np.sin(half)
    hp = [(-np.array([-c, s]), -np.array([-c, s]) @ apex), (-np.array([c, s]), -np.array([c, s]) @ apex)]
    t = np.linspace(np.pi / 2 - half, np.pi / 2 + half, chords + 1)
    mid = 0.5 * (t[:-1] + t[1:])
    reach = r if circumscribed else r * np.cos(0.5 * (t[1] - t[0]))
    for a in mid:
        n = np.array([np.cos(a), np.sin(a)])
        hp.append((n, n @ apex + reach))
    return hp


def reference_moments(loops, fov):
    """(estimate, lower and upper bounds of the area) of the section clipped by fov."""
    kind, v = fov
    if kind == "rect":
        x0, x1, y0, y1 = v
        hp = [(np.array([-1.0, 0]), -x0), (np.array([1.0, 0]), x1), (np.array([0, -1.0]), -y0), (np.array([0, 1.0]), y1)]
        m = moments(clip_convex(loops, hp))
        return m, m[0, 0], m[0, 0]
    ax, ay, half_deg, r_min, r_max = v
    apex, half = np.array([ax, ay]), np.radians(half_deg)

    def sector(r, out):
        return moments(clip_convex(loops, fan_half_planes(apex, half, r, CHORDS, out)))

    m_in, m_out = sector(r_max, False), sector(r_max, True)
    # The arcs' exact moments lie 2/3 of the way from the inscribed to the circumscribed
    # polygon's (the gaps are r^2 d^3/12 and r^2 d^3/24 per chord of angle d).
    est = (m_in + 2 * m_out) / 3
    lo, hi = m_in[0, 0], m_out[0, 0]
    if r_min > 0:
        n_in, n_out = sector(r_min, False), sector(r_min, True)
        est -= (n_in + 2 * n_out) / 3
        lo, hi = lo - n_out[0, 0], hi - n_in[0, 0]
    return est, lo, hi


# ---- the meshes and the command ----

@pytest.fixture(scope="module")
def meshes(root, tmp_path_factory):
    d = tmp_path_factory.mktemp("fov_meshes")
    torus = d / "torus.ply"
    usvs.save_mesh(str(torus), usvs.torus(30, 11, 96, 48))
    organ = d / "organ.ply"  # larger than the fields of view below: cut by the border in every plane
    usvs.save_mesh(str(organ), usvs.ellipsoid(110, 75, 60, 40))
    return {"egg": root / "meshes" / "egg.ply", "spheres": root / "meshes" / "four_spheres.ply", "torus": torus, "organ": organ}


def pose_text(T):
    return ",".join(repr(float(x)) for x in np.asarray(T).reshape(-1))


def spec(fov):
    kind, v = fov
    return kind + ":" + ",".join(repr(float(x)) for x in v)


def features(cli, mesh, T, fovs):
    args = ["features", "--mesh", mesh, "--pose", pose_text(T), "--json"]
    for i, f in enumerate(fovs):
        args += [f"--fov-us{i}", spec(f)]
    return cli(*args)


def sections(mesh_path, T):
    slicer = usvs.PlaneSlicer(usvs.load_mesh(str(mesh_path)))
    return [[np.asarray(l) for l in slicer.slice(T @ usvs.probe_T_plane(i)).loops] for i in range(3)]


def random_fov(rng, loops):
    """A field of view about the section's bounding box: rectangles from well inside to
    partly or wholly outside; fans with the apex inside or outside the object, R_MIN = 0 or
    not, half-angles from 5 to 90 deg."""
    pts = np.concatenate(loops)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, e = 0.5 * (lo + hi), hi - lo
    size = e.max()
    if rng.uniform() < 0.4:
        centre = c + e * rng.uniform(-0.8, 0.8, 2)
        w, h = e * rng.uniform(0.1, 1.2, 2)
        return ("rect", [centre[0] - w / 2, centre[0] + w / 2, centre[1] - h / 2, centre[1] + h / 2])
    apex = c + e * rng.uniform(-0.7, 0.7, 2) - [0, size * rng.choice([0.0, 0.5, 1.0])]
    half = rng.choice([90.0, rng.uniform(5, 89.9)])
    r_min = 0.0 if rng.uniform() < 0.35 else size * rng.uniform(0.02, 0.6)
    r_max = r_min + size * rng.uniform(0.2, 1.8)
    return ("fan", [apex[0], apex[1], half, r_min, r_max])


def random_pose(rng, mesh):
    m = usvs.load_mesh(str(mesh))
    lo, hi = m.bbox_min(), m.bbox_max()
    t = 0.5 * (lo + hi) + 0.25 * (hi - lo) * rng.uniform(-1, 1, 3)
    return usvs.pose_from_vector(np.concatenate([t, rng.uniform(-180, 180, 3) / np.sqrt(3)]))


def scaled_error(m, ref, L):
    return max(abs(m[i, j] - ref[i, j]) / L ** (2 + i + j) for i in range(4) for j in range(4 - i))


PLANE_MOMENTS = [(i, j) for i in range(4) for j in range(4 - i)]


@pytest.mark.parametrize("name", ["egg", "spheres", "torus", "organ"])
def test_clipped_moments_match_an_independent_clip(cli, meshes, name):
    rng = np.random.default_rng({"egg": 1, "spheres": 2, "torus": 3, "organ": 4}[name])
    checked = unseen = 0
    for trial in range(40):
        if checked == 6:
            break
        T = random_pose(rng, meshes[name])
        secs = sections(meshes[name], T)
        if any(len(s) == 0 for s in secs):
            continue
        fovs = [random_fov(rng, s) for s in secs]
        proc = features(cli, meshes[name], T, fovs)
        refs = [reference_moments(s, f) for s, f in zip(secs, fovs)]
        if proc.returncode == 2:
            # A plane that sees nothing of the object through its field of view: an error naming it.
            assert "does not see the object in its field of view" in proc.stderr, proc.stderr
            plane = int(proc.stderr.split("plane US")[1][0])
            est, lo, hi = refs[plane]
            assert hi < 1e-6 * np.ptp(np.concatenate(secs[plane]), axis=0).max() ** 2, (name, trial, fovs[plane])
            unseen += 1
            continue
        assert proc.returncode in (0, 1), proc.stderr
        doc = json.loads(proc.stdout)
        for k, (p, s, f, (est, lo, hi)) in enumerate(zip(doc["planes"], secs, fovs, refs)):
            m = np.zeros((4, 4))
            for i, j in PLANE_MOMENTS:
                m[i, j] = p[f"m{i}{j}"]
            L = np.ptp(np.concatenate(s), axis=0).max()
            what = (name, trial, k, spec(f))
            assert lo - 1e-9 * L * L <= m[0, 0] <= hi + 1e-9 * L * L, what
            assert scaled_error(m, est, L) < (1e-12 if f[0] == "rect" else 2e-9), what
            if not p["clipped"]:  # W cut nothing off: R = S
                assert scaled_error(m, moments(s), L) < 1e-12, what
            if p["whole_image"]:
                assert p["contour_in_fov_mm"] == 0 and doc["status"] == "unobservable", what
        checked += 1
    assert checked == 6, (checked, unseen)


def test_whole_image_inside_the_object_is_unobservable(cli, meshes):
    # The organ covers the whole of a small fan in US1 and a small rectangle in US2.
    T = usvs.pose_from_vector([5, -3, 2, 10, -20, 15])
    fovs = [("fan", [0, -80, 30, 20, 160]), ("fan", [2, -1, 90, 0, 6]), ("rect", [-4, 5, -3, 2])]
    proc = features(cli, meshes["organ"], T, fovs)
    assert proc.returncode in (0, 1), proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["status"] == "unobservable" and "US1" in doc["warning"] and "US2" in doc["warning"]
    assert [p["whole_image"] for p in doc["planes"]] == [False, True, True]
    assert doc["planes"][1]["area"] == pytest.approx(np.pi * 36 / 2, rel=1e-13)
    assert doc["planes"][2]["area"] == pytest.approx(45, rel=1e-13)
    assert doc["planes"][2]["fov_border_mm"] == pytest.approx(28, rel=1e-13)


def folded(d, angles):
    d = d.copy()
    d[angles] = (d[angles] + np.pi / 2) % np.pi - np.pi / 2
    return d


@pytest.mark.parametrize("name", ["egg", "torus", "organ"])
def test_clipped_L_full_matches_finite_differences_of_the_command(cli, meshes, name):
    rng = np.random.default_rng({"egg": 11, "torus": 13, "organ": 14}[name])
    done = 0
    for trial in range(20):
        if done == 2:
            break
        T = random_pose(rng, meshes[name])
        secs = sections(meshes[name], T)
        if any(len(s) == 0 for s in secs):
            continue
        fovs = [random_fov(rng, s) for s in secs]
        proc = features(cli, meshes[name], T, fovs)
        if proc.returncode != 0:  # unseen, whole image or undefined alpha: not this test's cases
            continue
        doc = json.loads(proc.stdout)
        if not all(p["clipped"] for p in doc["planes"]):
            continue
        L = np.array(doc["L_full"])
        best = np.inf
        for h in (1e-5, 1e-6, 1e-4):  # another step when one crosses a vertex
            fd = np.zeros((6, 6))
            ok = True
            for k in range(6):
                e = np.zeros(6)
                e[k] = h
                sides = [features(cli, meshes[name], T @ usvs.exp_se3(sg * e), fovs) for sg in (1, -1)]
                if any(p.returncode != 0 for p in sides):
                    ok = False
                    break
                plus, minus = (np.array(json.loads(p.stdout)["s"]) for p in sides)
                fd[:, k] = folded(plus - minus, [3, 4, 5]) / (2 * h)
            if not ok:
                continue
            err = (np.abs(L - fd).max(axis=1) / np.maximum(np.abs(fd).max(axis=1), 1e-12)).max()
            best = min(best, err)
            if best < 1e-5:
                break
        assert best < 1e-5, (name, trial, [spec(f) for f in fovs], L, fd)
        done += 1
    assert done == 2
