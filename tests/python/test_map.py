"""diffeomap.Map against `mapcompiler query`, its input conversions and every error path."""
import subprocess

import numpy as np
import pytest

import diffeomap
from conftest import tool


def query(dmap, fn, points, exact):
    """`mapcompiler query DMAP --fn FN [--exact]` on the points, as an array (NaN outside)."""
    text = "".join(f"{x!r} {y!r}\n" for x, y in points)
    args = [tool("mapcompiler"), "query", str(dmap), "--fn", fn] + (["--exact"] if exact else [])
    out = subprocess.run(args, input=text, capture_output=True, text=True, check=True).stdout
    return np.array([[float(v) for v in line.split()] for line in out.splitlines()])


def sample(m, n, seed, margin=0.05):
    """n points drawn uniformly in Q's bounding box grown by `margin` of its size (fixed seed)."""
    lo, hi = m.box
    pad = margin * (hi - lo)
    return np.random.default_rng(seed).uniform(lo - pad, hi + pad, size=(n, 2))


def diam(m):
    lo, hi = m.box
    return float(np.linalg.norm(hi - lo))


def test_load_properties(scenario1_map, scenario1_dmap):
    m = scenario1_map
    assert m.path == str(scenario1_dmap.resolve())
    assert isinstance(m.fingerprint, str) and m.fingerprint
    assert m.region.shape[1] == 2 and m.region.dtype == np.float64
    assert len(m.obstacles) >= 1 and all(o.shape[1] == 2 for o in m.obstacles)
    assert m.collapse_points.ndim == 2 and m.collapse_points.shape[1] == 2
    assert m.hull.shape[1] == 2
    assert 0 < m.free_area < np.prod(m.box[1] - m.box[0])
    assert 0 <= m.exact_cell_fraction < 1


@pytest.mark.parametrize("fn,method", [("phi", "phi_exact"), ("phi-inv", "phi_inv_exact"),
                                       ("jacobian", "jacobian_exact")])
def test_exact_matches_cli(scenario1_map, scenario1_dmap, fn, method):
    m = scenario1_map
    pts = sample(m, 400, seed=11)
    if fn == "phi-inv":
        pts = m.phi(pts)[~np.isnan(m.phi(pts)[:, 0])]
    assert worst_difference(m, scenario1_dmap, fn, method, pts, exact=True) <= 1e-9


def worst_difference(m, dmap, fn, method, pts, exact):
    """max |Map.method − query --fn fn| over pts (NaN patterns must agree), relative to diam for
    points, absolute for Jacobians; and how many points were in the domain."""
    ours = getattr(m, method)(pts).reshape(len(pts), -1)
    theirs = query(dmap, fn, pts, exact=exact)
    assert ours.shape == theirs.shape
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(theirs))
    ok = ~np.isnan(theirs)
    assert ok[:, 0].sum() > 0.4 * len(pts)
    scale = diam(m) if fn != "jacobian" else 1.0
    return np.max(np.abs(ours[ok] - theirs[ok])) / scale


def near_walls(rings, n, diam, seed):
    """n points within 1e-9..1e-2 of diam of the rings' edges (either side), edges by length."""
    rng = np.random.default_rng(seed)
    a = np.concatenate([r for r in rings])
    b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    length = np.linalg.norm(b - a, axis=1)
    k = rng.choice(len(a), size=n, p=length / length.sum())
    t = (b[k] - a[k]) / length[k, None]
    normal = np.stack([-t[:, 1], t[:, 0]], axis=1)
    d = diam * 10.0 ** rng.uniform(-9, -2, size=n) * rng.choice([-1.0, 1.0], size=n)
    return a[k] + rng.uniform(size=(n, 1)) * (b[k] - a[k]) + d[:, None] * normal


@pytest.mark.parametrize("fn,method", [("phi", "phi"), ("phi-inv", "phi_inv"), ("jacobian", "jacobian")])
def test_table_lookup_is_the_cli_lookup(scenario1_map, scenario1_dmap, fn, method):
    # Issue 32: query and Python are one lookup (runtime::Map), near the walls too: to 1e-12.
    m = scenario1_map
    walls = near_walls(list(m.obstacles) + [m.region], 3000, diam(m), seed=15)
    pts = np.concatenate([sample(m, 3000, seed=12), walls])
    if fn == "phi-inv":
        images = m.phi_exact(walls)
        pts = np.concatenate([sample(m, 3000, seed=16), images[~np.isnan(images[:, 0])]])
    assert worst_difference(m, scenario1_dmap, fn, method, pts, exact=False) <= 1e-12


def test_domain_and_round_trip(scenario1_map):
    m = scenario1_map
    pts = sample(m, 3000, seed=13)
    inside = m.contains(pts)
    q = m.phi(pts)
    assert inside.dtype == bool and inside.shape == (3000,)
    np.testing.assert_array_equal(~np.isnan(q[:, 0]), inside | (~inside & ~np.isnan(q[:, 0])))
    far = m.clearance(pts) > 1e-3 * diam(m)
    np.testing.assert_array_equal(np.isnan(q[far, 0]), ~inside[far])
    sel = far & inside
    exact = m.phi_inv_exact(m.phi_exact(pts[sel]))
    assert np.max(np.linalg.norm(exact - pts[sel], axis=1)) < 1e-7 * diam(m)
    # tables: phi^-1 is steep next to collapsed obstacles, so the contract is on the bulk
    table = np.linalg.norm(m.phi_inv(q[sel]) - pts[sel], axis=1)
    assert np.percentile(table, 99) < 1e-3 * diam(m)
    assert np.all(np.isnan(m.jacobian(pts[far & ~inside])))


def test_det_jacobian_inv_consistent(scenario1_map):
    m = scenario1_map
    pts = sample(m, 500, seed=14, margin=0.0)
    pts = pts[m.clearance(pts) > 0.02 * diam(m)]
    pts = pts[m.contains(pts)]
    J = m.jacobian_exact(pts)
    q = m.phi_exact(pts)
    d_exact = m.det_jacobian_inv_exact(q)
    np.testing.assert_allclose(d_exact * np.abs(np.linalg.det(J)), 1.0, rtol=1e-6)
    d = m.det_jacobian_inv(q)
    assert d.shape == (len(pts),)
    assert np.median(np.abs(d / d_exact - 1.0)) < 0.05


def test_single_point_equals_batch(scenario1_map):
    m = scenario1_map
    pts = sample(m, 50, seed=15)
    for p, q, J, d, c, inside in zip(pts, m.phi(pts), m.jacobian(pts), m.det_jacobian_inv(pts),
                                     m.clearance(pts), m.contains(pts)):
        np.testing.assert_array_equal(m.phi(p), q)
        np.testing.assert_array_equal(m.jacobian(p), J)
        assert m.phi(p).shape == (2,) and m.jacobian(p).shape == (2, 2)
        assert isinstance(m.det_jacobian_inv(p), float)
        np.testing.assert_equal(m.det_jacobian_inv(p), d)
        assert m.clearance(tuple(p)) == c and m.contains(list(p)) == inside


def test_array_likes_are_converted(scenario1_map):
    m = scenario1_map
    pts = sample(m, 64, seed=16)
    ref = m.phi(pts)
    np.testing.assert_array_equal(m.phi(pts.tolist()), ref)                       # nested lists
    np.testing.assert_array_equal(m.phi(np.asfortranarray(pts)), ref)             # column-major
    wide = np.zeros((64, 4))
    wide[:, ::2] = pts
    np.testing.assert_array_equal(m.phi(wide[:, ::2]), ref)                       # strided view
    ro = pts.copy()
    ro.setflags(write=False)
    np.testing.assert_array_equal(m.phi(ro), ref)                                 # read-only
    raw = np.zeros(2 * 64 + 1)
    mis = raw[1:].reshape(64, 2)  # C-contiguous, 8 bytes off the 16-byte alignment of Point2
    mis[:] = pts
    mis.setflags(write=False)
    assert mis.flags.c_contiguous and mis.ctypes.data % 16 == 8
    np.testing.assert_array_equal(m.phi(mis), ref)                                # misaligned
    np.testing.assert_array_equal(m.phi(pts.astype(np.float32)), m.phi(pts.astype(np.float32).astype(np.float64)))
    ints = np.array([[1, 2], [3, 4]])
    np.testing.assert_array_equal(m.phi(ints), m.phi(ints.astype(float)))
    assert m.phi(np.zeros((0, 2))).shape == (0, 2)
    assert m.jacobian(np.zeros((0, 2))).shape == (0, 2, 2)


def test_nan_and_inf_inputs_give_nan(scenario1_map):
    m = scenario1_map
    bad = np.array([[np.nan, 1.0], [np.inf, 2.0], [-np.inf, np.nan], [1e300, -1e300]])
    for f in (m.phi, m.phi_inv, m.phi_exact, m.phi_inv_exact):
        assert np.all(np.isnan(f(bad)))
    assert np.all(np.isnan(m.jacobian(bad))) and np.all(np.isnan(m.jacobian_exact(bad)))
    assert np.all(np.isnan(m.det_jacobian_inv(bad)))
    assert not m.contains(bad).any()


@pytest.mark.parametrize("method", ["phi", "phi_inv", "jacobian", "det_jacobian_inv", "phi_exact",
                                    "phi_inv_exact", "jacobian_exact", "det_jacobian_inv_exact",
                                    "contains", "clearance"])
def test_wrong_shape_and_dtype(scenario1_map, method):
    f = getattr(scenario1_map, method)
    for shape in [(3,), (4, 3), (2, 2, 2), ()]:
        with pytest.raises(ValueError, match=r"^points: expected shape \(2,\) or \(N, 2\), got"):
            f(np.zeros(shape))
    for bad in [np.zeros((3, 2), dtype=complex), np.array([["a", "b"]]), np.array([[True, False]]),
                [[object(), 1.0]]]:
        with pytest.raises(TypeError, match=r"^points: expected real numbers"):
            f(bad)
    with pytest.raises(TypeError):
        f(None)


def test_segment_clearance(scenario1_map):
    m = scenario1_map
    a = sample(m, 40, seed=17, margin=0.0)
    b = sample(m, 40, seed=18, margin=0.0)
    d = m.segment_clearance(a, b)
    assert d.shape == (40,) and np.all(d >= 0)
    assert np.all(d <= np.minimum(m.clearance(a), m.clearance(b)) + 1e-12)
    with pytest.raises(ValueError, match="^b: expected as many points as a"):
        m.segment_clearance(a, b[:3])
    with pytest.raises(TypeError, match="^a: expected real numbers"):
        m.segment_clearance(a.astype(complex), b)


def test_bad_files_raise_the_cli_message(tmp_path, scenario1_dmap):
    assert issubclass(diffeomap.Error, Exception)
    missing = tmp_path / "missing.dmap"
    truncated = tmp_path / "truncated.dmap"
    truncated.write_bytes(scenario1_dmap.read_bytes()[:1000])
    flipped = tmp_path / "flipped.dmap"
    data = bytearray(scenario1_dmap.read_bytes())
    data[len(data) // 2] ^= 0xFF
    flipped.write_bytes(bytes(data))
    garbage = tmp_path / "garbage.dmap"
    garbage.write_bytes(b"not a map at all\n")
    for path in (missing, truncated, flipped, garbage, tmp_path):
        with pytest.raises(diffeomap.Error) as e:
            diffeomap.Map.load(str(path))
        msg = str(e.value)
        assert "\n" not in msg and not msg.startswith("mapcompiler") and str(path) in msg
        cli = subprocess.run([tool("mapcompiler"), "inspect", str(path)], capture_output=True, text=True)
        if cli.returncode == 1 and cli.stderr.startswith("mapcompiler: " + str(path)):
            assert cli.stderr == "mapcompiler: " + msg + "\n"
    with pytest.raises(TypeError):
        diffeomap.Map.load(None)
