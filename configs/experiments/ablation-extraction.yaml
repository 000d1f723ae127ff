# Which graphs carry the risk? The extraction ablation of the README (issue #10, item 3) on the
# 271-clip generated highway set of paper-risk.yaml (graphs only, no images), paper protocol.
#   rs2v experiment configs/experiments/ablation-extraction.yaml --out runs/ablation --workers 2
# Variants:
#   default      the paper's thresholds in feet, converted (reach 7.6 m), one-hot node kinds
#   metres       the same numbers read as metres (the original's effective CARLA reach: 25 m)
#   compat       the original's CARLA rules, defects included
#   risk         metres + time-to-collision and headway relations to every road user within 150 m
#   risk-kin     risk + kinematic node features (position and velocity relative to the ego)
#   timing-only  lane membership + the timing relations only (defined here; not in the grid run
#                for the README: add a cell to try it)
# Models: mrgcn = configs/train-risk.yaml (max readout, mean over frames); mrgcn-paper = the
# paper's head (add readout, LSTM + attention), on risk.
name: ablation-extraction
description: Extraction rules, relation sets, node features and the temporal head, MRGCN risk assessment.
datasets:
  syn-271:
    generate: {simulator: sumo, scenarios: [highway-lanechange], clips: 271, seed: 271, duration_s: 10,
               fps_hz: 10, images: false, topdown: false, risky_share: 0.5}
extraction:
  default: {rules: default}
  metres: {rules: metres}
  compat: {rules: compat}
  risk: {rules: risk}
  risk-path: {rules: risk-path}   # TTC/headway as the risk labeller measures them
  risk-kin: {rules: risk, kinematic_features: true}
  timing-only:
    rules: risk
    overrides:
      pairs:
        - {kinds: [ego, vehicle], relations: [timing], max_distance: 150}
        - {kinds: [ego, pedestrian], relations: [timing], max_distance: 150}
models:
  mrgcn: {train_config: ../train-risk.yaml}
  mrgcn-paper: {train_config: ../train-risk-paper.yaml}
tasks:
  risk: {kind: sequence_classification}
grid:
  cells:
    - {task: risk, dataset: syn-271, extraction: default, model: mrgcn}
    - {task: risk, dataset: syn-271, extraction: metres, model: mrgcn}
    - {task: risk, dataset: syn-271, extraction: compat, model: mrgcn}
    - {task: risk, dataset: syn-271, extraction: risk, model: mrgcn}
    - {task: risk, dataset: syn-271, extraction: risk-path, model: mrgcn}
    - {task: risk, dataset: syn-271, extraction: risk-kin, model: mrgcn}
    - {task: risk, dataset: syn-271, extraction: risk, model: mrgcn-paper}
protocol: {kind: paper, splits: 3, test_fraction: 0.3, val_fraction: 0.15, seed: 0}  # 3 of the 5 paper splits (compute budget)
overrides: [logging.tensorboard=false]
