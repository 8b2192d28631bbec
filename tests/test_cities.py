"""The city registry and user-defined places."""

from __future__ import annotations

import pytest

from sparsepilot.cities import check_name, custom_place, load_registry, place_from_registry
from sparsepilot.errors import CityError

PAPER_CITIES = [
    "raleigh",
    "atlanta",
    "chicago",
    "seattle",
    "boston",
    "san_francisco",
    "los_angeles",
]


def test_registry_holds_the_papers_seven_cities():
    registry = load_registry()
    assert list(registry) == PAPER_CITIES
    for name, place in registry.items():
        expected = 1 if name == "boston" else 2
        assert len(place.base_stations) == expected, name
        for site in place.base_stations:
            assert abs(site.x_m) < 1000 and abs(site.y_m) < 1000
        assert place.scene is not None and place.scene.origin
    # Back Bay, as the issue gives it.
    assert registry["boston"].center == pytest.approx((42.354, -71.085))


def test_unknown_city_lists_the_known_ones():
    with pytest.raises(CityError) as info:
        place_from_registry("gotham", load_registry())
    for name in PAPER_CITIES:
        assert name in str(info.value)


@pytest.mark.parametrize("name", ["../etc", "Boston", "", "a b", "x" * 65, "-lead"])
def test_unsafe_names_are_refused(name):
    with pytest.raises(CityError, match="safe file name"):
        check_name(name)


def test_custom_place_from_center_and_bbox():
    place = custom_place(
        "boston-downtown", center=(42.3543, -71.0525), default_building_height_m=12.0
    )
    assert place.center == (42.3543, -71.0525) and place.region_half_size_m is None
    boxed = custom_place("box", bbox=(42.35, -71.06, 42.36, -71.04), default_building_height_m=9)
    assert boxed.center == pytest.approx((42.355, -71.05))
    # The box is 1.65 km east-west at this latitude: the larger side sets the region.
    assert boxed.region_half_size_m == pytest.approx(823, abs=3)
    with pytest.raises(CityError, match="exactly one"):
        custom_place("x", default_building_height_m=9)
    with pytest.raises(CityError, match="south < north"):
        custom_place("x", bbox=(42.36, -71.06, 42.35, -71.04), default_building_height_m=9)
    with pytest.raises(CityError, match="latitude first"):
        custom_place("x", center=(142.0, -71.0), default_building_height_m=9)
