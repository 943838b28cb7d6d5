# The check of the map-purity evaluation (tools/esvio_sweep/README.md): the filter on the
# simulator's ground-truth feature tracks (noise-free, 30 Hz), where map points
# can only be as wrong as the filter makes them.
#   build/release/bin/esvio_sweep docs/sweep/desk_gt_tracks.yaml --out /tmp/sweep_gt_tracks -j 2
name: desk-gt-tracks
scenes: [desk]
trajectories:
  - {motion: handheld, seed: 1, duration: 6}
rigs: [rpg]
noise: [clean]
seeds: [1]
variants: [full, no_management]
# The warp these results were made with: its render spacing and floor (esvio_sim's defaults until
# 2026-12-24; then, at an even supersampling, 8 px and 100 Hz; since later on 2026-12-25, 50 Hz)
# and straight paths (curved ones are the default since 2026-12-25 (night)).
simulation: {interpolation: warp, supersampling: 1, warp_render_px: 4, min_render_rate: 200,
             warp_paths: straight, gt_rate: 30}
run: {init: groundtruth, features: gt}
