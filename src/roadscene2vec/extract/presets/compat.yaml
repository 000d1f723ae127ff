# Extraction rules "compat": the original roadscene2vec's CARLA rules, defects included, with the
# values of its shipped scenegraph_extraction_config.yaml (docs/extraction-rules.md, "compat").
schema_version: 1
rules: compat
# The original documents its thresholds in feet but compares them with CARLA's integer metres;
# compat reproduces that: the numbers below are used as metres, unconverted.
units: feet

node_kinds: [ego_car, car, moto, bicycle, ped, lane, light, sign, road]  # ACTOR_NAMES
ego_kind: ego_car
lane_kind: lane
road_kind: road
light_kind: light   # in the vocabulary, but the original never makes light or sign nodes
sign_kind: sign
actor_kinds: {}
# <TYPE>_NAMES: a type matches when the display name (or its lower case) equals the type or
# contains one of these strings; types are tried in node_kinds order.
name_synonyms:
  moto: [moto, Harley-Davidson, Kawasaki, Yamaha]
  bicycle: [bicycle, Gazelle, Diamondback, Bh]
  car: [car, TRUCK, BUS, Ford, Bmw, Toyota, Nissan, Mini, Tesla, Seat, Lincoln, Audi, Carlamotors,
        Citroen, Mercedes-Benz, Chevrolet, Volkswagen, Jeep, Nissan, Dodge, Mustang]
  sign: [sign]
  light: [light]
  ped: []
  road: []
  lane: []
kind_groups: {}

relations: [isIn, inDFrontOf, inSFrontOf, atDRearOf, atSRearOf, toLeftOf, toRightOf,
            near_coll, super_near, very_near, near, visible]  # RELATION_NAMES
relation_colors:
  isIn: black
  near_coll: red
  super_near: orange
  very_near: yellow
  near: purple
  visible: green
  inDFrontOf: violet
  inSFrontOf: violet
  atDRearOf: turquoise
  atSRearOf: turquoise
  toLeftOf: blue
  toRightOf: blue

# PROXIMITY_THRESHOLDS: first bin with distance <= max_distance (3-D distance, integer metres).
proximity:
  - {relation: near_coll, max_distance: 4}
  - {relation: super_near, max_distance: 7}
  - {relation: very_near, max_distance: 10}
  - {relation: near, max_distance: 16}
  - {relation: visible, max_distance: 25}

# DIRECTIONAL_THRESHOLDS: inclusive ranges of the original's CARLA angle (0 = ahead of A,
# 90 = A's right, 180 = behind, 270 = left); every matching range gives one edge.
directional:
  gate_relation: null
  sectors:
    - {relation: isIn, ranges_deg: [[0, 0]]}
    - {relation: inDFrontOf, ranges_deg: [[45, 90], [90, 135]]}
    - {relation: inSFrontOf, ranges_deg: [[0, 45], [135, 180]]}
    - {relation: atDRearOf, ranges_deg: [[225, 270], [270, 315]]}
    - {relation: atSRearOf, ranges_deg: [[180, 225], [315, 360]]}

lateral: {left: toLeftOf, right: toRightOf}

lanes:
  relation: isIn
  threshold: 6  # LANE_THRESHOLD ("feet", applied to metres), exclusive
  straddle: false

# proximity_relation_list and directional_relation_list: ordered kind pairs.
pairs:
  - {kinds: [car, road], relations: [proximity], max_distance: 25}
  - {kinds: [ego_car, car], relations: [proximity], max_distance: 25}
  - {kinds: [car, road], relations: [directional], max_distance: 25}
  - {kinds: [ego_car, car], relations: [directional], max_distance: 25}

frames_limit: null
