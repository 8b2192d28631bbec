# The city registry: the paper's seven cities.
#
# center: (lat, lon) [deg] of the 2 km x 2 km region, the area of the shared scene of the
#   same name (lat/lon boxes from Lognam-Huang/RL-AERPAW-DT outer_loop_scenes.csv, see
#   ../shared/osm/SOURCES.md), so that an online OSM fetch covers the same place.
# default_building_height_m: used where OSM gives neither height nor levels (ours).
# base_stations: sites in the local frame (east, north) [m]; the antenna stands
#   scene.bs_mast_height_m above the roof found there (or scene.bs_ground_mast_height_m
#   above ground where there is none). Ours: the rule of
#   sparsepilot.scene.sites.auto_bs_sites on the imported shared scene (roofs of
#   15-60 m, typical macro rooftop sites, with at least 300 m^2 not under a taller part:
#   the tallest within 450 m of the anchor (-450, -350) for bs1 and (450, 350) for bs2;
#   Boston, which has one BS in the paper, the anchor (0, 0)), fixed here so that an OSM
#   build of the same city uses the same sites; tests/test_shared_data.py checks that
#   the rule still gives them and that each antenna stands on such a roof. (Chicago bs1
#   and Seattle bs2 are not their first points: those lay under taller towers, so the
#   antennas stood on 67 m and 62 m roofs.)
#   `ref` names the roof in the imported scene.
# scene: where the scene of this area comes from when it is imported rather than built
#   from OSM (folder and XML under the directory in $SPARSEPILOT_SCENE_DIR).

raleigh:
  display_name: Raleigh
  area: Downtown, Union Square / State Capitol
  center: [35.7796, -78.6382]
  default_building_height_m: 9.0
  base_stations:
    - {name: bs1, x_m: -236.4, y_m: -289.1, ref: roof of 57.9 m}
    - {name: bs2, x_m: 384.2, y_m: 230.1, ref: roof of 19.5 m}
  scene:
    folder: raleigh
    xml: raleigh_union_square.xml
    origin: Lognam-Huang/MetaFANET-DT scenarios/raleigh_scene/raleigh_union_square.xml @ 0435153e

atlanta:
  display_name: Atlanta
  area: Midtown
  center: [33.783, -84.390]
  default_building_height_m: 12.0
  base_stations:
    - {name: bs1, x_m: -412.7, y_m: 16.6, ref: roof of 57.1 m}
    - {name: bs2, x_m: 283.6, y_m: -13.7, ref: roof of 49.6 m}
  scene:
    folder: atlanta
    xml: final-scene.xml
    origin: Lognam-Huang/MetaFANET-DT scenarios/Atlanta-(Midtown)/final-scene.xml @ 0435153e

chicago:
  display_name: Chicago
  area: Near South Side
  center: [41.857, -87.625]
  default_building_height_m: 15.0
  base_stations:
    - {name: bs1, x_m: -492.8, y_m: -195.8, ref: roof of 59.7 m}
    - {name: bs2, x_m: 446.1, y_m: 284.6, ref: roof of 57.6 m}
  scene:
    folder: chicago
    xml: final-scene.xml
    origin: Lognam-Huang/MetaFANET-DT scenarios/Chicago-(Near-South-Side)/final-scene.xml @ c80c9300

seattle:
  display_name: Seattle
  area: Downtown
  center: [47.612, -122.330]
  default_building_height_m: 15.0
  base_stations:
    - {name: bs1, x_m: -157.9, y_m: -357.5, ref: roof of 58.2 m}
    - {name: bs2, x_m: 603.0, y_m: 474.2, ref: roof of 57.7 m}
  scene:
    folder: seattle
    xml: final-scene.xml
    origin: Lognam-Huang/MetaFANET-DT scenarios/Seattle-(Downtown)/final-scene.xml @ 0435153e

boston:
  display_name: Boston
  area: Back Bay
  center: [42.354, -71.085]
  default_building_height_m: 12.0
  base_stations:
    - {name: bs1, x_m: -103.8, y_m: -120.9, ref: roof of 53.3 m}
  scene:
    folder: boston
    xml: final-scene.xml
    origin: Lognam-Huang/MetaFANET-DT scenarios/Boston-(Back-Bay)/final-scene.xml @ c80c9300

san_francisco:
  display_name: San Francisco
  area: SoMa
  center: [37.783, -122.400]
  default_building_height_m: 12.0
  base_stations:
    - {name: bs1, x_m: -598.1, y_m: -505.0, ref: roof of 60.0 m}
    - {name: bs2, x_m: 831.8, y_m: 447.8, ref: roof of 58.8 m}
  scene:
    folder: san_francisco
    xml: final-scene.xml
    origin: Lognam-Huang/MetaFANET-DT scenarios/San-Francisco-(SoMa)/final-scene.xml @ c80c9300

los_angeles:
  display_name: Los Angeles
  area: Downtown
  center: [34.049, -118.250]
  default_building_height_m: 12.0
  base_stations:
    - {name: bs1, x_m: -172.6, y_m: -101.7, ref: roof of 58.4 m}
    - {name: bs2, x_m: 788.2, y_m: 282.7, ref: roof of 59.8 m}
  scene:
    folder: los_angeles
    xml: final-scene.xml
    origin: Lognam-Huang/MetaFANET-DT scenarios/Los-Angeles-(Downtown)/final-scene.xml @ 0435153e
