#pragma once
// Versions of what the two halves of the project write for given inputs and options. A change
// of a default (or of an algorithm) that changes the files esvio_sim writes for the same command
// line bumps kSimulatorOutputVersion; one that changes esvio_run's outputs for the same dataset
// and config bumps kEstimatorOutputVersion. esvio_sweep puts both into its datasets' and jobs'
// recipes, so that a sweep resumed after such a change refuses its older folders instead of
// mixing their numbers with new ones; esvio_sim writes its version into meta.yaml.
// Bit-identical changes (speed, refactoring) leave them alone. Format: the date, then a
// counter for that day.
namespace esvio::core {
/// 2026-12-25.2: textures filtered for 0.75 px (supersampling >= 2), the warp's 50 Hz floor.
/// 2026-12-25.3: the warp follows curved image paths (SimulationOptions::warp_curved_paths),
/// with renders 12 px and samples 0.33 px apart by default.
inline constexpr const char* kSimulatorOutputVersion = "2026-12-25.3";
/// 2026-12-25.1: the version in force when the versions were introduced.
inline constexpr const char* kEstimatorOutputVersion = "2026-12-25.1";
}  // namespace esvio::core
