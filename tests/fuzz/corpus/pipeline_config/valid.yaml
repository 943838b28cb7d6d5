features: gt
init: groundtruth
output_rate: 0
frontend:
  mode: fixed_rate
  frame_rate: 30
  tracker: {max_features: 120, klt_window: 21}
msckf:
  max_clones: 11
  updater: {pixel_sigma: 1.0, triangulator: {max_depth: 60}}
runner: {event_window: 0.01}
