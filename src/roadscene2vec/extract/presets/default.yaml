# Extraction rules "default": the corrected rules of roadscene2vec (docs/extraction-rules.md).
# A YAML of your own may leave keys out: they are taken from this preset (or from compat.yaml
# when it says `rules: compat`). Lists replace the preset's list; mappings are merged key by key.
schema_version: 1
rules: default
# Unit of every distance below. Converted once to metres (1 ft = 0.3048 m).
units: feet

# Node-kind vocabulary: FrameGraph.node_kind indexes it and it is the one-hot order.
node_kinds: [ego, car, truck, bus, motorcycle, bicycle, pedestrian, light, sign, lane, road]
ego_kind: ego
lane_kind: lane
road_kind: road
light_kind: light
sign_kind: sign
# Node kind of each source actor kind (null drops those actors).
actor_kinds: {car: car, truck: truck, bus: bus, motorcycle: motorcycle, bicycle: bicycle, pedestrian: pedestrian}
# A display name containing one of these words (whole word, any case) overrides the source kind.
# CARLA files its two-wheelers under vehicle.*, so they are listed here.
name_synonyms:
  motorcycle: [Harley-Davidson, Kawasaki, Yamaha, Vespa]
  bicycle: [Gazelle, Diamondback, Bh, Crossbike]
kind_groups:
  vehicle: [car, truck, bus, motorcycle, bicycle]

# Relation vocabulary: FrameGraph.edge_type indexes it.
relations: [isIn, Near_Collision, Super_Near, Very_Near, Near, Visible,
            Front_Left, Left_Front, Left_Rear, Rear_Left, Rear_Right, Right_Rear, Right_Front, Front_Right,
            toLeftOf, toRightOf]
relation_colors:
  isIn: black
  Near_Collision: red
  Super_Near: orange
  Very_Near: yellow
  Near: purple
  Visible: green
  Front_Left: violet
  Left_Front: violet
  Left_Rear: turquoise
  Rear_Left: turquoise
  Rear_Right: turquoise
  Right_Rear: turquoise
  Right_Front: violet
  Front_Right: violet
  toLeftOf: blue
  toRightOf: blue

# Ground distance d between two nodes: a relation holds for lower bound <= d < max_distance
# (the lower bound is the previous bin's max_distance, 0 for the first). Edges in both directions.
proximity:
  - {relation: Near_Collision, max_distance: 4}
  - {relation: Super_Near, max_distance: 7}
  - {relation: Very_Near, max_distance: 10}
  - {relation: Near, max_distance: 16}
  - {relation: Visible, max_distance: 25}

# "B is <sector> of A": angle of B seen from A, in A's heading frame, 0 deg = straight ahead,
# counter-clockwise (to A's left) positive; each range is half-open [from, to).
directional:
  gate_relation: Near  # only for pairs closer than Near's max_distance (16 ft), as in the paper
  sectors:
    - {relation: Front_Left, ranges_deg: [[0, 45]]}     # ahead, slightly left
    - {relation: Left_Front, ranges_deg: [[45, 90]]}    # left, slightly ahead
    - {relation: Left_Rear, ranges_deg: [[90, 135]]}    # left, slightly behind
    - {relation: Rear_Left, ranges_deg: [[135, 180]]}   # behind, slightly left
    - {relation: Rear_Right, ranges_deg: [[180, 225]]}  # behind, slightly right
    - {relation: Right_Rear, ranges_deg: [[225, 270]]}  # right, slightly behind
    - {relation: Right_Front, ranges_deg: [[270, 315]]} # right, slightly ahead
    - {relation: Front_Right, ranges_deg: [[315, 360]]} # ahead, slightly right

# "B toLeftOf A" when B's lane index is smaller than A's (lane 0 = leftmost), and the mirror edge.
lateral: {left: toLeftOf, right: toRightOf}

lanes:
  relation: isIn
  width: 12                 # lane width when the source has no lane layout (12 ft = 3.66 m)
  straddle: true            # a body crossing the lane border is in both lanes (lane change)
  straddle_max_distance: 50 # border test only within 50 ft of the ego (straight-lane estimate)
  max_lanes_each_side: 3    # without a layout, lanes are inferred up to 3 widths left and right
  kinds: [ego, car, truck, bus, motorcycle, bicycle]

# Unordered kind pairs (a kind or a kind group) and the families extracted up to max_distance.
pairs:
  - {kinds: [ego, vehicle], relations: [proximity, directional, lateral], max_distance: 25}
  - {kinds: [vehicle, vehicle], relations: [proximity, directional, lateral], max_distance: 25}
  - {kinds: [ego, pedestrian], relations: [proximity, directional], max_distance: 25}
  - {kinds: [vehicle, pedestrian], relations: [proximity, directional], max_distance: 25}
  - {kinds: [ego, light], relations: [proximity, directional], max_distance: 25}
  - {kinds: [ego, sign], relations: [proximity, directional], max_distance: 25}

# Keep at most this many frames per clip (the original's subsampling, docs §"frames_limit").
frames_limit: null
