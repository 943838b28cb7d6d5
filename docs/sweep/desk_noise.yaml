# The noise sweep of docs/sweep/README.md: the desk scene seen by the rpg rig (stereo 240 x 180),
# 8 s hand-held (the README example's motion), the four noise presets, three seeds, the paper's
# four variants plus the estimator at esvio_run's defaults.
#   build/release/bin/esvio_sweep docs/sweep/desk_noise.yaml --out /tmp/sweep_desk -j 2
name: desk-noise
scenes: [desk]
trajectories:
  - {motion: handheld, seed: 1, duration: 8}
rigs: [rpg]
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
  # A 5-clone window under every variant (esvio_run's default is 11): with 11, event tracks on
  # these 8 s span the whole window so rarely that one map point is registered per run and the
  # map-point variants equal the filter without them.
  config: {msckf.max_clones: 5}
report:
  trajectory: {noise: noisy, seed: 1, variant: full}
