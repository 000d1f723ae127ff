# Preset "risk-path": preset "risk" with the timing relations measured as the risk labeller
# measures them (safety/risk.py, timing.ttc_model: path). Between vehicles heading the same way,
# TTC is the bumper gap over the closing speed and headway counts, only while one is in the
# other's path: overlapping laterally, or one of them changing into the other's lane (the ego's
# recorded lane-change target). A car beside in the next lane gets no TTC however it drifts, and
# a slower car in the lane the ego is changing into does. Crossing traffic and pedestrians keep
# the box-contact TTC. Chosen over "risk" by the README's ablation; "risk" stays as it was, so
# experiments that name it repeat.
base: risk
timing:
  ttc_model: path
