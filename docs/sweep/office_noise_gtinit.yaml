# office_noise.yaml's datasets with the filter started at the ground truth (esvio_run --init
# groundtruth, test-only): what the estimator does at each noise level once it is initialised,
# so that a failure of the initialisation is told apart from a failure of tracking.
#   build/release/bin/esvio_sweep docs/sweep/office_noise_gtinit.yaml --out /tmp/sweep_office_gtinit \
#       --datasets /tmp/sweep_office/datasets -j 2
name: office-noise-gtinit
scenes: [office]
trajectories:
  - {motion: handheld, seed: 1, duration: 5}
rigs: [vector]
noise: [clean, default, noisy, extreme]
seeds: [1, 2, 3]
variants: [full, no_management, no_map_points]
# The warp these results were made with: its render spacing and floor (esvio_sim's defaults until
# 2026-12-24; then, at an even supersampling, 8 px and 100 Hz; since later on 2026-12-25, 50 Hz)
# and straight paths (curved ones are the default since 2026-12-25 (night)).
simulation: {interpolation: warp, supersampling: 1, warp_render_px: 4, min_render_rate: 200,
             warp_paths: straight}
run:
  init: groundtruth
  config: {msckf.max_clones: 5}
report:
  trajectory: {noise: extreme, seed: 1, variant: full}
