// Fuzz targets of the binary event-camera readers (fuzz_targets.h): the input bytes are the file,
// handed over as a memory image (the readers' image constructors), so nothing touches the disk.
//   prophesee_raw  the '%' header and EVT 2.0 / 3.0 words: read by batches of odd sizes (EVT 3.0
//                  vectors split across calls) and by time windows, in 64-byte chunks; a header
//                  without a sensor size is read again with 1280x720 given
//   aedat4         the container, the XML stream table, LZ4 / Zstd / raw packet bodies and the
//                  EventPacket / IMUPacket flatbuffers: events by batches and windows, then IMU
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/core/imu.h"
#include "estimator/io/aedat4.h"
#include "estimator/io/input_error.h"
#include "estimator/io/prophesee_raw.h"
#include "estimator/io/ros_messages.h"
#include "tests/fuzz/fuzz_targets.h"

namespace esvio::fuzz {

namespace {

void readRaw(io::PropheseeRawReader& r) {
  core::EventArray ev;
  double t = 0.0;
  // next() always advances or ends the loop; nextUntil() may return nothing.
  for (int k = 0;; ++k) {
    const std::size_t got = k % 2 == 0 ? r.next(1 + k % 13, &ev) : r.nextUntil(t, &ev);
    if (got > 0) t = ev.t.back() + 1e-4;
    if (got == 0 && k % 2 == 0) break;
  }
}

}  // namespace

void propheseeRaw(const std::filesystem::path&, const uint8_t* d, std::size_t n) {
  io::PropheseeRawOptions o;
  o.chunk_bytes = 64;  // refills and words cut by the chunk end on short inputs too
  std::unique_ptr<io::PropheseeRawReader> r;
  try {
    r = std::make_unique<io::PropheseeRawReader>("fuzz.raw", d, n, o);
  } catch (const io::InputError& e) {
    // A header without a sensor size: read it again with one given.
    if (std::string(e.what()).find("gives no sensor size") == std::string::npos) throw;
    o.width = 1280;
    o.height = 720;
    r = std::make_unique<io::PropheseeRawReader>("fuzz.raw", d, n, o);
  }
  readRaw(*r);
}

void aedat4(const std::filesystem::path&, const uint8_t* d, std::size_t n) {
  io::Aedat4Options o;
  o.max_packet_bytes = std::size_t{1} << 22;  // a small cap: decompression bombs fail fast
  {
    io::Aedat4EventReader r("fuzz.aedat4", d, n, o);
    core::EventArray ev;
    double t = 0.0;
    for (int k = 0;; ++k) {
      const std::size_t got = k % 2 == 0 ? r.next(1 + k % 997, &ev) : r.nextUntil(t, &ev);
      if (got > 0) t = ev.t.back() + 1e-3;
      if (got == 0 && k % 2 == 0) break;
    }
  }
  io::Aedat4ImuReader imu("fuzz.aedat4", d, n, o);
  std::vector<core::ImuSample> s;
  while (imu.next(100, &s) > 0) {
  }
}

// The ROS1 message decoders of the bag reader (ros_messages.h): the first byte picks the type
// (dvs / Prophesee event array, Imu, PoseStamped), the rest is the message. librosbag itself is
// not fuzzed (not this project's code); these decoders are what turns a bag's bytes into events.
void rosMessages(const std::filesystem::path&, const uint8_t* d, std::size_t n) {
  if (n == 0) return;
  const uint8_t kind = d[0] % 4;
  try {
    if (kind < 2) {
      core::EventArray out;
      io::ros::decodeEventArray(
          kind == 0 ? io::ros::EventArrayType::kDvs : io::ros::EventArrayType::kProphesee, d + 1,
          n - 1, &out);
    } else if (kind == 2) {
      io::ros::decodeImu(d + 1, n - 1);
    } else {
      io::ros::decodePoseStamped(d + 1, n - 1);
    }
  } catch (const io::ros::MessageError& e) {
    throw io::InputError("fuzz.msg", "", e.what());  // the reader's way to report it
  }
}

}  // namespace esvio::fuzz
