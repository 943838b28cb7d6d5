// Aedat4ImuReader (aedat4.h): the IMUS packets of an Aedat4File as core::ImuSample batches.
#include "estimator/io/aedat4.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "estimator/io/aedat4_imu_generated.h"
#include "estimator/io/aedat4_internal.h"
#include "estimator/io/byte_reader.h"
#include "estimator/io/event_batch.h"
#include "estimator/io/input_error.h"

namespace esvio::io {
namespace {

using aedat4_internal::pickStream;
using aedat4_internal::printable;

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

}  // namespace

struct Aedat4ImuReader::Impl {
  Aedat4File file;
  Aedat4Stream stream;
  Aedat4File::Packet packet;
  const flatbuffers::Vector<flatbuffers::Offset<aedat4::IMU>>* elements = nullptr;
  std::size_t n = 0;
  std::size_t i = 0;
  std::size_t packets = 0;
  int64_t last_us = std::numeric_limits<int64_t>::min();
  std::vector<float> temperatures;

  explicit Impl(Aedat4File f, int id) : file(std::move(f)), stream(pickStream(file, id, "IMUS")) {}

  bool load() {
    while (file.nextPacket(stream.id, &packet)) {
      ++packets;
      // One table per sample: at most one per 4 bytes of buffer.
      flatbuffers::Verifier v(packet.data, packet.size, 8,
                              static_cast<flatbuffers::uoffset_t>(packet.size / 4 + 16));
      if (!aedat4::VerifySizePrefixedIMUPacketBuffer(v))
        file.failPacket(packet, "the IMUPacket flatbuffer fails verification (or is not IMUS)");
      elements = aedat4::GetSizePrefixedIMUPacket(packet.data)->elements();
      n = elements != nullptr ? elements->size() : 0;
      i = 0;
      if (n > 0) return true;
    }
    elements = nullptr;
    n = i = 0;
    return false;
  }

  std::size_t next(std::size_t max_samples, std::vector<core::ImuSample>* out) {
    out->clear();
    temperatures.clear();
    while (out->size() < max_samples) {
      if (i == n && !load()) break;
      for (; i < n && out->size() < max_samples; ++i) {
        const aedat4::IMU* s = elements->Get(static_cast<flatbuffers::uoffset_t>(i));
        const int64_t t = s->timestamp();
        if (t < last_us) {
          file.failPacket(packet, "sample " + std::to_string(i) + " at " + std::to_string(t) +
                                      " us is earlier than the previous sample (" +
                                      std::to_string(last_us) + " us)");
        }
        if (t < 0) file.failPacket(packet, "sample " + std::to_string(i) + ": negative time");
        last_us = t;
        const float v[6] = {s->gyroscope_x(),     s->gyroscope_y(),     s->gyroscope_z(),
                            s->accelerometer_x(), s->accelerometer_y(), s->accelerometer_z()};
        for (const float f : v)
          if (!std::isfinite(f))
            file.failPacket(packet, "sample " + std::to_string(i) + ": a non-finite value");
        core::ImuSample o;
        o.t = microsecondsToSeconds(t);
        o.w = core::Vec3(v[0], v[1], v[2]) * kDegToRad;
        o.a = core::Vec3(v[3], v[4], v[5]) * kAedat4Gravity;
        out->push_back(o);
        temperatures.push_back(s->temperature());
      }
    }
    return out->size();
  }
};

Aedat4ImuReader::Aedat4ImuReader(const std::string& path, const Aedat4Options& options)
    : impl_(std::make_unique<Impl>(Aedat4File(path, options), options.stream_id)) {}
Aedat4ImuReader::Aedat4ImuReader(const std::string& name, const void* image, std::size_t size,
                                 const Aedat4Options& options)
    : impl_(std::make_unique<Impl>(Aedat4File(name, image, size, options), options.stream_id)) {}
Aedat4ImuReader::~Aedat4ImuReader() = default;
Aedat4ImuReader::Aedat4ImuReader(Aedat4ImuReader&&) noexcept = default;
Aedat4ImuReader& Aedat4ImuReader::operator=(Aedat4ImuReader&&) noexcept = default;

const Aedat4File& Aedat4ImuReader::file() const { return impl_->file; }
const Aedat4Stream& Aedat4ImuReader::stream() const { return impl_->stream; }
std::size_t Aedat4ImuReader::packets() const { return impl_->packets; }
const std::vector<float>& Aedat4ImuReader::temperatures() const { return impl_->temperatures; }
std::size_t Aedat4ImuReader::next(std::size_t max_samples, std::vector<core::ImuSample>* out) {
  return impl_->next(max_samples, out);
}

}  // namespace esvio::io
