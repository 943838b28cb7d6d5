// Aedat4EventReader (aedat4.h): the EVTS packets of an Aedat4File as core::EventArray batches.
#include "estimator/io/aedat4.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "estimator/io/aedat4_events_generated.h"
#include "estimator/io/aedat4_internal.h"
#include "estimator/io/byte_reader.h"
#include "estimator/io/event_batch.h"
#include "estimator/io/input_error.h"

namespace esvio::io {
namespace {

using aedat4_internal::pickStream;
using aedat4_internal::printable;

// First capacity of a batch: what next() asks for up to 2^16 events; a time window (no count
// given) starts at 2^10 and doubles, so short windows do not size (and zero) large arrays.
constexpr std::size_t kFirstBatch = std::size_t{1} << 16;
constexpr std::size_t kFirstWindowBatch = std::size_t{1} << 10;
static_assert(sizeof(aedat4::Event) == 16, "AEDAT 4.0 events are 16-byte structs");

}  // namespace

struct Aedat4EventReader::Impl {
  Aedat4File file;
  Aedat4Stream stream;
  Aedat4File::Packet packet;
  const flatbuffers::Vector<const aedat4::Event*>* elements = nullptr;
  std::size_t n = 0;  // events in the current packet
  std::size_t i = 0;  // next one
  std::size_t packets = 0;
  int64_t last_us = std::numeric_limits<int64_t>::min();
  double last_s = 0.0;

  explicit Impl(Aedat4File f, int id) : file(std::move(f)), stream(pickStream(file, id, "EVTS")) {
    if (stream.width <= 0 || stream.height <= 0) {
      throw InputError(
          file.path(), "byte 14",
          "event stream " + std::to_string(stream.id) + " gives no info/sizeX and sizeY");
    }
  }

  bool load() {
    while (file.nextPacket(stream.id, &packet)) {
      ++packets;
      // Only the root table: the events are one vector of structs.
      flatbuffers::Verifier v(packet.data, packet.size, 8, 16);
      if (!aedat4::VerifySizePrefixedEventPacketBuffer(v))
        file.failPacket(packet, "the EventPacket flatbuffer fails verification (or is not EVTS)");
      elements = aedat4::GetSizePrefixedEventPacket(packet.data)->elements();
      n = elements != nullptr ? elements->size() : 0;
      i = 0;
      if (n > 0) return true;
    }
    elements = nullptr;
    n = i = 0;
    return false;
  }

  std::size_t run(std::size_t max_events, int64_t t_end_us, core::EventArray* out) {
    EventBatchWriter w(out,
                       std::min(max_events, max_events == std::numeric_limits<std::size_t>::max()
                                                ? kFirstWindowBatch
                                                : kFirstBatch));
    const auto width = static_cast<uint32_t>(stream.width);
    const auto height = static_cast<uint32_t>(stream.height);
    while (true) {
      if (i == n && !load()) break;
      if (w.full()) {
        if (w.capacity() >= max_events) break;
        w.grow(std::min(max_events, 2 * w.capacity()));
      }
      // Cursor and state in locals (see EventBatchWriter's raw access).
      double* const out_t = w.tData();
      uint16_t* const out_x = w.xData();
      uint16_t* const out_y = w.yData();
      int8_t* const out_p = w.pData();
      std::size_t k = w.size();
      const aedat4::Event* const events = elements->Get(0);  // structs are stored inline
      std::size_t j = i;
      const std::size_t stop = i + std::min(n - i, w.room());
      int64_t last = last_us;
      bool time_limit = false;
      const std::size_t k0 = k;
      for (; j < stop; ++j) {
        const aedat4::Event& e = events[j];
        const int64_t t = e.timestamp();
        if (t > t_end_us) {
          time_limit = true;
          break;
        }
        // Casting to unsigned folds the negative coordinates into the range check.
        const auto x = static_cast<uint32_t>(static_cast<int32_t>(e.x()));
        const auto y = static_cast<uint32_t>(static_cast<int32_t>(e.y()));
        if (x >= width || y >= height || t < last || t < 0) {
          w.setSize(k);
          microsecondsToSecondsInPlace(out_t + k0, k - k0);
          failEvent(e, j, last);
        }
        last = t;
        std::memcpy(&out_t[k], &t, sizeof t);  // converted to seconds below, all at once
        out_x[k] = static_cast<uint16_t>(x);
        out_y[k] = static_cast<uint16_t>(y);
        uint8_t on;  // the bool's byte (offset 12 of the 16-byte struct), not the bool
        std::memcpy(&on, reinterpret_cast<const uint8_t*>(&e) + 12, 1);
        out_p[k] = polarityFromBit(on);
        ++k;
      }
      microsecondsToSecondsInPlace(out_t + k0, k - k0);
      w.setSize(k);
      i = j;
      last_us = last;
      if (time_limit) break;
    }
    return finish(w);
  }
  [[noreturn]] void failEvent(const aedat4::Event& e, std::size_t j, int64_t last) const {
    const auto width = static_cast<uint32_t>(stream.width);
    const auto height = static_cast<uint32_t>(stream.height);
    if (e.x() < 0 || e.y() < 0 || e.x() >= stream.width || e.y() >= stream.height) {
      file.failPacket(packet, "event " + std::to_string(j) + " (" + std::to_string(e.x()) + ", " +
                                  std::to_string(e.y()) + ") outside the " + std::to_string(width) +
                                  "x" + std::to_string(height) + " sensor");
    }
    if (e.timestamp() < last) {
      file.failPacket(
          packet, "event " + std::to_string(j) + " at " + std::to_string(e.timestamp()) +
                      " us is earlier than the previous event (" + std::to_string(last) + " us)");
    }
    file.failPacket(packet, "event " + std::to_string(j) + ": negative time");
  }
  static std::size_t finish(EventBatchWriter& w) {
    const std::size_t n_out = w.size();
    w.finish();
    return n_out;
  }
};

Aedat4EventReader::Aedat4EventReader(const std::string& path, const Aedat4Options& options)
    : impl_(std::make_unique<Impl>(Aedat4File(path, options), options.stream_id)) {}
Aedat4EventReader::Aedat4EventReader(const std::string& name, const void* image, std::size_t size,
                                     const Aedat4Options& options)
    : impl_(std::make_unique<Impl>(Aedat4File(name, image, size, options), options.stream_id)) {}
Aedat4EventReader::~Aedat4EventReader() = default;
Aedat4EventReader::Aedat4EventReader(Aedat4EventReader&&) noexcept = default;
Aedat4EventReader& Aedat4EventReader::operator=(Aedat4EventReader&&) noexcept = default;

const Aedat4File& Aedat4EventReader::file() const { return impl_->file; }
const Aedat4Stream& Aedat4EventReader::stream() const { return impl_->stream; }
std::size_t Aedat4EventReader::packets() const { return impl_->packets; }

std::size_t Aedat4EventReader::next(std::size_t max_events, core::EventArray* out) {
  if (max_events == 0) {
    out->clear();
    return 0;
  }
  return impl_->run(max_events, std::numeric_limits<int64_t>::max(), out);
}

std::size_t Aedat4EventReader::nextUntil(double t_end, core::EventArray* out) {
  return impl_->run(std::numeric_limits<std::size_t>::max(), lastMicrosecondAtOrBefore(t_end), out);
}

}  // namespace esvio::io
