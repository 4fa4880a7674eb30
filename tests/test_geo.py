import numpy as np
import pytest
from pyproj import Geod

from gcs_planner.geo import LocalFrame


@pytest.mark.parametrize("origin", [(47.397, 8.545, 488.0), (-34.93, 138.6, 45.0), (64.1, -21.9, 10.0)])
def test_round_trip_is_below_a_millimetre_over_5_km(origin):
    frame = LocalFrame(*origin)
    xy = np.random.default_rng(3).uniform(-5000, 5000, (5000, 2))
    assert np.abs(frame.to_local(frame.to_geo(xy)) - xy).max() < 1e-3


def test_distances_and_bearings_from_the_origin_are_geodesic():
    frame = LocalFrame(30.5728, 114.3546, 24.0)
    ((lat, lon),) = frame.to_geo(np.array([[3000.0, 4000.0]]))
    az, _, dist = Geod(ellps="WGS84").inv(114.3546, 30.5728, lon, lat)
    assert dist == pytest.approx(5000.0, abs=1e-3)
    assert az == pytest.approx(np.degrees(np.arctan2(3000.0, 4000.0)), abs=1e-6)


def test_bad_origin_is_refused():
    with pytest.raises(ValueError, match="lat_deg"):
        LocalFrame(91.0, 0.0)
