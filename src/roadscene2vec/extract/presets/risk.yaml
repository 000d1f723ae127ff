# Preset "risk": the preset for risk assessment and collision prediction (chosen by the ablation
# in the README, configs/experiments/ablation-extraction.yaml). The "metres" rules, plus the
# timing family between the ego and every road user up to 150 m: how soon they would touch at
# their current velocities (TTC bins at the risk labeller's 1.5 / 3 / 5 s) and how many seconds
# the follower drives behind its leader in the same lane (headway bins 0.5 / 1 / 2 / 3 s).
# Distance bins alone end at 25 m: at 30 m/s a car 1 s ahead has no edge to the ego.
base: metres
relations: [isIn, Near_Collision, Super_Near, Very_Near, Near, Visible,
            Front_Left, Left_Front, Left_Rear, Rear_Left, Rear_Right, Right_Rear, Right_Front, Front_Right,
            toLeftOf, toRightOf,
            TTC_Critical, TTC_Short, TTC_Long, Headway_Critical, Headway_Short, Headway_Medium, Headway_Long]
relation_colors:
  TTC_Critical: red3
  TTC_Short: orangered
  TTC_Long: orange3
  Headway_Critical: magenta4
  Headway_Short: magenta
  Headway_Medium: orchid
  Headway_Long: plum
timing:
  ttc:
    - {relation: TTC_Critical, max_s: 1.5}
    - {relation: TTC_Short, max_s: 3.0}
    - {relation: TTC_Long, max_s: 5.0}
  headway:
    - {relation: Headway_Critical, max_s: 0.5}
    - {relation: Headway_Short, max_s: 1.0}
    - {relation: Headway_Medium, max_s: 2.0}
    - {relation: Headway_Long, max_s: 3.0}
  min_follow_speed_mps: 5.0
  max_opening_speed_mps: 1.0
  max_heading_diff_deg: 45
pairs:
  - {kinds: [ego, vehicle], relations: [proximity, directional, lateral], max_distance: 25}
  - {kinds: [vehicle, vehicle], relations: [proximity, directional, lateral], max_distance: 25}
  - {kinds: [ego, pedestrian], relations: [proximity, directional], max_distance: 25}
  - {kinds: [vehicle, pedestrian], relations: [proximity, directional], max_distance: 25}
  - {kinds: [ego, light], relations: [proximity, directional], max_distance: 25}
  - {kinds: [ego, sign], relations: [proximity, directional], max_distance: 25}
  - {kinds: [ego, vehicle], relations: [timing], max_distance: 150}
  - {kinds: [ego, pedestrian], relations: [timing], max_distance: 150}
