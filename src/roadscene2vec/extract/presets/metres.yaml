# Preset "metres": the default rules with every distance read as metres instead of feet. The
# original applied its feet thresholds to CARLA's metres, so this is its effective reach
# (proximity up to 25 m, directional edges up to 16 m, lanes 12 m wide unless the source has a
# lane layout - which our sources have). Keys not listed come from the base preset.
base: default
units: metres
lanes:
  width: 3.66               # lane width when the source has no lane layout [m]
  straddle_max_distance: 50
