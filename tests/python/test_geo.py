"""diffeomap.Map.geo: the local frame of a map compiled from a lon/lat environment (issue 16)."""
import numpy as np
import pytest

import diffeomap
from conftest import SOURCE

GOLDEN = SOURCE / "tests" / "golden"


@pytest.fixture(scope="module")
def bled_map():
    """samples/bled.geojson (WGS84 lon/lat) as compiled into the golden version-2 file."""
    return diffeomap.Map.load(str(GOLDEN / "bled-v2.dmap"))


def test_geo_frame_round_trip(bled_map):
    geo = bled_map.geo
    assert isinstance(geo, diffeomap.GeoFrame)
    assert geo.projection == "transverse_mercator"
    lon0, lat0 = geo.origin
    assert lon0 == pytest.approx(14.09325) and lat0 == pytest.approx(46.36225)
    rng = np.random.default_rng(16)
    lonlat = np.column_stack([rng.uniform(14.078, 14.109, 200), rng.uniform(46.355, 46.369, 200)])
    local = geo.to_local(lonlat)
    assert local.shape == (200, 2)
    assert np.abs(local).max() < 1300.0  # metres around the origin
    assert np.abs(geo.to_lonlat(local) - lonlat).max() <= 1e-9
    # One point in, one point out; the origin is the local (0, 0).
    assert np.allclose(geo.to_local([lon0, lat0]), [0.0, 0.0], atol=1e-9)
    # The map's lookups take the local frame: a lake point given in lon/lat is in F.
    assert not np.isnan(bled_map.phi(geo.to_local([14.0850, 46.3600]))).any()
    assert np.isnan(bled_map.phi(geo.to_local([14.0904, 46.3620]))).all()  # Bled island


def test_planar_map_has_no_geo():
    assert diffeomap.Map.load(str(GOLDEN / "scenario1-v1.dmap")).geo is None


def test_geo_rejects_bad_shapes(bled_map):
    with pytest.raises((ValueError, TypeError, diffeomap.Error)):
        bled_map.geo.to_local([[1.0, 2.0, 3.0]])
