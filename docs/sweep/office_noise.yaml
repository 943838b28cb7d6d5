# The noise sweep of docs/sweep/README.md on the office scene seen by the vector rig (stereo
# 640 x 480), 5 s hand-held, the four noise presets, three seeds, the paper's four variants plus
# the estimator at esvio_run's defaults. Same run settings as desk_noise.yaml.
#   build/release/bin/esvio_sweep docs/sweep/office_noise.yaml --out /tmp/sweep_office -j 2
name: office-noise
scenes: [office]
trajectories:
  - {motion: handheld, seed: 1, duration: 5}
rigs: [vector]
noise: [clean, default, noisy, extreme]
seeds: [1, 2, 3]
variants:
  - full
  - no_voxel_selection
  - no_management
  - no_map_points
  # esvio_run as it ships: no map points and the 11-clone window.
  - name: defaults
    label: "no map points, 11 clones (esvio_run defaults)"
    base: no_map_points
    config: {msckf.max_clones: 11}
# The warp these results were made with: its render spacing and floor (esvio_sim's defaults until
# 2026-12-24; then, at an even supersampling, 8 px and 100 Hz; since later on 2026-12-25, 50 Hz)
# and straight paths (curved ones are the default since 2026-12-25 (night)).
simulation: {interpolation: warp, supersampling: 1, warp_render_px: 4, min_render_rate: 200,
             warp_paths: straight}
run:
  init: auto
  # The 5-clone window of desk_noise.yaml under every variant (esvio_run's default is 11).
  config: {msckf.max_clones: 5}
report:
  trajectory: {noise: noisy, seed: 1, variant: full}
