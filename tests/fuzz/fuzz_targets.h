#pragma once
// One fuzz target per text reader: the input bytes become the file the reader opens (or the
// text it parses). A target may end only normally or with esvio::io::InputError, the readers'
// one-line error; anything else (another exception type, a crash, a sanitizer report, a hang)
// is a finding. Used by the libFuzzer binaries (ESVIO_FUZZ=ON, fuzz_main.cpp) and by the
// corpus replay test that runs in every build (test_fuzz_corpus.cpp).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace esvio::fuzz {

struct Target {
  const char* name;  ///< also the corpus folder tests/fuzz/corpus/<name>/
  /// Feeds the input to the reader; `dir` is a private folder for the input files.
  void (*run)(const std::filesystem::path& dir, const uint8_t* data, std::size_t size);
};

/// The io readers' targets (fuzz_targets.cpp, needs only the io library): tum, esim_csv,
/// imu_csv, rpg_events, calibration, ros_calibration, meta_yaml, gt_features, dsec_h5
/// (fuzz_targets_h5.cpp),
/// prophesee_raw, aedat4, ros_messages (fuzz_targets_event_files.cpp).
const std::vector<Target>& ioTargets();
/// The DSEC events reader on an HDF5 file image built in memory from the input's description.
void dsecH5(const std::filesystem::path& dir, const uint8_t* data, std::size_t size);
/// The binary event-camera readers on the input as a file image (fuzz_targets_event_files.cpp):
/// Prophesee RAW (EVT 2.0 / 3.0) and AEDAT 4.0 (events, then IMU).
void propheseeRaw(const std::filesystem::path& dir, const uint8_t* data, std::size_t size);
void aedat4(const std::filesystem::path& dir, const uint8_t* data, std::size_t size);
/// The ROS1 message decoders of the bag reader: first byte the type, then the message bytes.
void rosMessages(const std::filesystem::path& dir, const uint8_t* data, std::size_t size);
/// The simulator's scene YAML (fuzz_targets_sim.cpp): scene_yaml.
const std::vector<Target>& simTargets();
/// The pipeline readers' (fuzz_targets_pipeline.cpp): pipeline_config.
const std::vector<Target>& pipelineTargets();
/// Every list (fuzz_targets_pipeline.cpp).
const std::vector<Target>& targets();
/// The target of that name in the list; aborts for an unknown one.
const Target& target(const std::vector<Target>& list, const std::string& name);

/// Writes the input as dir/name; returns the path.
std::string writeInput(const std::filesystem::path& dir, const char* name, const uint8_t* data,
                       std::size_t size);

/// Runs the input through the target: returns when it ended normally or with an InputError,
/// else prints what happened and aborts (so libFuzzer and the replay test both see a crash).
void runOne(const Target& t, const std::filesystem::path& dir, const uint8_t* data,
            std::size_t size);

}  // namespace esvio::fuzz
