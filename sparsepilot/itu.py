"""ITU-R P.2040 radio materials, as data: what the configuration validates material names
against and what :mod:`sparsepilot.propagation.materials` computes permittivities from;
and which OSM material tags are one of them (what the scene stage gives each surface)."""

__all__ = ["ITU_PARAMETERS", "OSM_MATERIALS", "itu_name", "osm_material"]

#: ``(f_min, f_max) [GHz] -> (a, b, c, d)`` per material: ITU-R P.2040 Table 3, the bands
#: below 100 GHz that Sionna RT uses.
ITU_PARAMETERS = {
    "vacuum": {(0.001, 100.0): (1.0, 0.0, 0.0, 0.0)},
    "concrete": {(1.0, 100.0): (5.24, 0.0, 0.0462, 0.7822)},
    "brick": {(1.0, 40.0): (3.91, 0.0, 0.0238, 0.16)},
    "plasterboard": {(1.0, 100.0): (2.73, 0.0, 0.0085, 0.9395)},
    "wood": {(0.001, 100.0): (1.99, 0.0, 0.0047, 1.0718)},
    "glass": {(0.1, 100.0): (6.31, 0.0, 0.0036, 1.3394)},
    "ceiling_board": {(1.0, 100.0): (1.48, 0.0, 0.0011, 1.0750)},
    "chipboard": {(1.0, 100.0): (2.58, 0.0, 0.0217, 0.7800)},
    "plywood": {(1.0, 40.0): (2.71, 0.0, 0.33, 0.0)},
    "marble": {(1.0, 60.0): (7.074, 0.0, 0.0055, 0.9262)},
    "floorboard": {(50.0, 100.0): (3.66, 0.0, 0.0044, 1.3515)},
    "vinyl_tile": {(1.0, 40.0): (3.62, 0.0, 0.0051, 0.8422)},
    "carpet_tile": {(1.0, 40.0): (2.08, 0.0, 0.0009, 0.8200)},
    "asphalt_concrete": {(1.0, 40.0): (4.83, 0.0, 0.0108, 1.3969)},
    "metal": {(1.0, 100.0): (1.0, 0.0, 1e7, 0.0)},
    "very_dry_ground": {(1.0, 10.0): (3.0, 0.0, 0.00015, 2.52)},
    "medium_dry_ground": {(1.0, 10.0): (15.0, -0.1, 0.035, 1.63)},
    "wet_ground": {(1.0, 10.0): (30.0, -0.4, 0.15, 1.30)},
}

#: OSM ``building:material`` / ``roof:material`` values that are one of the ITU materials
#: above (https://wiki.openstreetmap.org/wiki/Key:building:material). Anything else
#: (stone, plaster, tiles, ...) has no ITU counterpart and gets the scene's default.
OSM_MATERIALS = {
    "concrete": "concrete",
    "reinforced_concrete": "concrete",
    "cement_block": "concrete",
    "cement": "concrete",
    "brick": "brick",
    "bricks": "brick",
    "glass": "glass",
    "metal": "metal",
    "metal_plates": "metal",
    "steel": "metal",
    "aluminium": "metal",
    "aluminum": "metal",
    "tin": "metal",
    "copper": "metal",
    "zinc": "metal",
    "wood": "wood",
    "timber": "wood",
    "timber_framing": "wood",
    "wooden": "wood",
    "marble": "marble",
    "plywood": "plywood",
    "plasterboard": "plasterboard",
}


def itu_name(material: str) -> str | None:
    """``itu_<kind>`` of a material spelt with or without a prefix (``mat-itu_brick``,
    ``itu_brick``, ``brick``), None if it is no ITU material."""
    name = material.strip().lower()
    for prefix in ("mat-", "mat_", "itu_", "itu-"):
        name = name.removeprefix(prefix)
    return f"itu_{name}" if name in ITU_PARAMETERS and name != "vacuum" else None


def osm_material(value: str | None) -> str | None:
    """``itu_<kind>`` of an OSM material tag's value (the first of ``a;b``), or None."""
    if not value:
        return None
    kind = OSM_MATERIALS.get(value.split(";")[0].strip().lower())
    return f"itu_{kind}" if kind else None
