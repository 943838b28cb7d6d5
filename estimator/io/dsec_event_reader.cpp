#include "estimator/io/dsec_event_reader.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "estimator/io/dataset.h"
#include "estimator/io/event_batch.h"
#include "estimator/io/h5_internal.h"

namespace esvio::io {

using namespace h5;  // the private HDF5 plumbing of h5_internal.h

namespace {

// Microseconds of any clock are below kMaxPlausibleSeconds (1e11 s = 1e17 us); beyond, the
// value is not a time in this layout's unit, and sums of such values overflow int64.
void requirePlausibleMicroseconds(const std::string& path, const char* where, int64_t us,
                                  const char* what = nullptr) {
  constexpr double kMaxUs = kMaxPlausibleSeconds * 1e6;
  if (static_cast<double>(us) < kMaxUs && static_cast<double>(us) > -kMaxUs) return;
  throw InputError(path, where,
                   std::string(what ? what : "value") + " " + std::to_string(us) +
                       " us is not a time of any clock (beyond 1e11 s; the layout stores "
                       "microseconds)");
}

}  // namespace

struct DsecEventReader::Impl {
  std::string path;
  int width = 0, height = 0;
  Hid file;
  InDataset p, t, x, y;
  std::vector<uint64_t> ms_to_idx;
  std::size_t n = 0;
  int64_t t_offset = 0;
  int64_t t_first_us = 0, t_last_us = 0;  ///< relative (as stored)
  std::size_t pos = 0;                    ///< next() cursor
  int64_t last_t_streamed = -1;           ///< t of event pos-1, for the order check across chunks
  uint64_t window_k = 0;                  ///< nextWindow() cursor

  // In double: the int64 sum overflows for a hostile file (t near INT64_MAX; fuzzing found it).
  // Both terms below 2^53 us (every plausible stamp, checked at open) are exact as doubles, so
  // their double sum is the int64 sum rounded once, as before.
  double toSeconds(int64_t t_rel) const {
    return (static_cast<double>(t_offset) + static_cast<double>(t_rel)) / 1e6;
  }

  /// Checks entry ms of /ms_to_idx against t directly (two point reads).
  void spotCheckMs(std::size_t ms) const {
    const uint64_t k = ms_to_idx[ms];
    const int64_t bound = static_cast<int64_t>(ms) * 1000;
    if (k < n && t.readOne(k) < bound)
      throw InputError(path, "/ms_to_idx",
                       "entry " + std::to_string(ms) + " = " + std::to_string(k) + " but t[" +
                           std::to_string(k) + "] < " + num(bound) + " us");
    if (k > 0 && t.readOne(k - 1) >= bound)
      throw InputError(path, "/ms_to_idx",
                       "entry " + std::to_string(ms) + " = " + std::to_string(k) + " but t[" +
                           std::to_string(k - 1) + "] >= " + num(bound) + " us");
  }

  /// Scratch columns of readBlock, kept between calls and never zero-filled (their contents
  /// are always written by H5Dread before they are read): a fresh std::vector per block cost a
  /// memset of 20 bytes per event, 28 % of the stream's time (perf, bench_io BM_Stream).
  template <class T>
  struct Scratch {
    std::unique_ptr<T[]> data;
    std::size_t capacity = 0;
    T* get(std::size_t n) {
      if (n > capacity) {
        data.reset(new T[n]);
        capacity = n;
      }
      return data.get();
    }
  };
  ConversionBuffer conversion;  ///< HDF5's type-conversion buffer, allocated once
  mutable Scratch<int64_t> t_buf;
  mutable Scratch<int32_t> x_buf, y_buf, p_buf;
  /// The columns are stored as DSEC stores them (t uint32, x and y uint16, p uint8, this
  /// machine's byte order): then they are read as stored, with no HDF5 type conversion (its
  /// conversion pass and buffer copies were a fifth of esvio_run's reading time on VGA
  /// datasets), and widened here. Any other integer types go through the wide path.
  bool narrow = false;
  mutable Scratch<uint32_t> t_narrow;
  mutable Scratch<uint16_t> x_narrow, y_narrow;
  mutable Scratch<uint8_t> p_narrow;

  /// Reads and validates events [begin, end) into out (appending). On an error out is as it
  /// was: every check runs before the first event is appended.
  void readBlock(std::size_t begin, std::size_t end, core::EventArray& out) const {
    if (narrow)
      readBlockAs(begin, end, out, t_narrow, x_narrow, y_narrow, p_narrow, H5T_NATIVE_UINT32,
                  H5T_NATIVE_UINT16, H5T_NATIVE_UINT8);
    else
      // Wide memory types on purpose: HDF5 converts any integer dtype to them exactly (a
      // narrower type would clamp, and x = -1 would read as a valid 0).
      readBlockAs(begin, end, out, t_buf, x_buf, y_buf, p_buf, H5T_NATIVE_INT64, H5T_NATIVE_INT32,
                  H5T_NATIVE_INT32);
  }

  template <class TT, class XT, class PT>
  void readBlockAs(std::size_t begin, std::size_t end, core::EventArray& out, Scratch<TT>& t_s,
                   Scratch<XT>& x_s, Scratch<XT>& y_s, Scratch<PT>& p_s, hid_t t_type,
                   hid_t xy_type, hid_t p_type) const {
    const std::size_t cnt = end - begin;
    if (cnt == 0) return;
    const std::size_t extra = begin > 0 ? 1 : 0;  // t[begin - 1] for the ordering check
    TT* const tb = t_s.get(cnt + extra);
    XT* const xb = x_s.get(cnt);
    XT* const yb = y_s.get(cnt);
    PT* const pb = p_s.get(cnt);
    const hid_t dxpl = conversion.list();
    t.read(begin - extra, cnt + extra, t_type, tb, dxpl);
    x.read(begin, cnt, xy_type, xb, dxpl);
    y.read(begin, cnt, xy_type, yb, dxpl);
    p.read(begin, cnt, p_type, pb, dxpl);
    const TT* tt = tb + extra;
    validate(begin, cnt, extra ? static_cast<int64_t>(tb[0]) : 0, extra != 0, tt, xb, yb, pb);

    const std::size_t o = out.size();
    out.t.resize(o + cnt);
    out.x.resize(o + cnt);
    out.y.resize(o + cnt);
    out.p.resize(o + cnt);
    double* const ot = out.t.data() + o;
    uint16_t* const ox = out.x.data() + o;
    uint16_t* const oy = out.y.data() + o;
    int8_t* const op = out.p.data() + o;
    // Seconds exactly as toSeconds() gives them. Where t_offset and every t_offset + t of the
    // block lie in [0, 2^52) (every real recording: Unix microseconds until 2112), the double
    // sum of toSeconds() is the exact integer sum, so (t_offset + t) / 1e6 is the same double:
    // computed two at a time (microsecondsToSecondsInPlace, SSE2). Otherwise the formula itself.
    constexpr int64_t kTwo52 = int64_t{1} << 52;
    const int64_t off = t_offset;
    const int64_t t0 = static_cast<int64_t>(tt[0]), t1 = static_cast<int64_t>(tt[cnt - 1]);
    if (off >= 0 && off < kTwo52 && t0 >= 0 && t1 < kTwo52 - off) {
      for (std::size_t i = 0; i < cnt; ++i) {
        const int64_t us = off + static_cast<int64_t>(tt[i]);
        std::memcpy(ot + i, &us, sizeof us);
      }
      microsecondsToSecondsInPlace(ot, cnt);
    } else {
      for (std::size_t i = 0; i < cnt; ++i) ot[i] = toSeconds(static_cast<int64_t>(tt[i]));
    }
    for (std::size_t i = 0; i < cnt; ++i) {
      ox[i] = static_cast<uint16_t>(xb[i]);
      oy[i] = static_cast<uint16_t>(yb[i]);
      op[i] = static_cast<int8_t>(2 * static_cast<int>(pb[i]) - 1);  // validated 0 or 1
    }
  }

  /// The checks of readBlock: order of t (from prev, t[begin - 1], when has_prev), pixels inside
  /// the sensor, polarity 0 / 1, and every /ms_to_idx entry that points into the block.
  template <class TT, class XT, class PT>
  void validate(std::size_t begin, std::size_t cnt, int64_t prev, bool has_prev, const TT* tt,
                const XT* xb, const XT* yb, const PT* pb) const {
    // First millisecond whose ms_to_idx entry must point into this block, and its bound.
    std::size_t ms = has_prev ? static_cast<std::size_t>(prev / 1000 + 1) : 0;
    const std::size_t n_ms = ms_to_idx.size();
    int64_t ms_bound = ms < n_ms ? static_cast<int64_t>(ms) * 1000 : INT64_MAX;
    const int w = width, h = height;
    for (std::size_t i = 0; i < cnt; ++i) {
      const std::size_t k = begin + i;
      const int64_t ti = static_cast<int64_t>(tt[i]);
      if (ti < prev)
        throw InputError(path, "/events/t",
                         "event " + std::to_string(k) + ": t = " + num(ti) +
                             " us is before the previous event's " + num(prev) + " us");
      prev = ti;
      if (static_cast<uint32_t>(xb[i]) >= static_cast<uint32_t>(w))
        throw InputError(path, "/events/x",
                         "event " + std::to_string(k) + ": x = " + std::to_string(xb[i]) +
                             " is outside the sensor width " + std::to_string(w));
      if (static_cast<uint32_t>(yb[i]) >= static_cast<uint32_t>(h))
        throw InputError(path, "/events/y",
                         "event " + std::to_string(k) + ": y = " + std::to_string(yb[i]) +
                             " is outside the sensor height " + std::to_string(h));
      if (static_cast<uint32_t>(pb[i]) > 1u)
        throw InputError(path, "/events/p",
                         "event " + std::to_string(k) + ": polarity " +
                             std::to_string(static_cast<int>(pb[i])) + " is not 0 or 1");
      while (ms_bound <= ti) {
        if (ms_to_idx[ms] != k)
          throw InputError(path, "/ms_to_idx",
                           "entry " + std::to_string(ms) + " = " + std::to_string(ms_to_idx[ms]) +
                               " but the first event with t >= " + num(int64_t(ms) * 1000) +
                               " us is " + std::to_string(k));
        ++ms;
        ms_bound = ms < n_ms ? static_cast<int64_t>(ms) * 1000 : INT64_MAX;
      }
    }
  }

  /// Events [begin, end) into out (cleared first; empty again if an error is thrown).
  void readRange(std::size_t begin, std::size_t end, core::EventArray& out) const {
    QuietHdf5 quiet;
    out.clear();
    out.reserve(end - begin);
    // Bounds the scratch columns: 65 536 events = 1.3 MB stay in cache (bench_io BM_Stream,
    // chunk 200 000: 2^13 / 2^14 / 2^16 / 2^20 gave 97 / 161 / 174 / 79 M events/s).
    constexpr std::size_t kBlock = std::size_t{1} << 16;
    try {
      for (std::size_t b = begin; b < end; b += kBlock)
        readBlock(b, std::min(end, b + kBlock), out);
    } catch (...) {
      out.clear();
      throw;
    }
  }

  /// First event index with toSeconds(t) >= ts.
  std::size_t lowerBound(double ts) const {
    if (n == 0) return 0;
    // Approximate relative microseconds; conversion error is far below 1 us, so widening the
    // millisecond range by 2 us on each side brackets the exact answer.
    const double r = ts * 1e6 - static_cast<double>(t_offset);
    if (!(r >= -2.0)) return 0;  // also NaN
    if (r > static_cast<double>(t_last_us) + 2.0) return n;
    const int64_t lo_ms = static_cast<int64_t>(std::floor((r - 2.0) / 1000.0));
    const int64_t hi_ms = static_cast<int64_t>(std::floor((r + 2.0) / 1000.0)) + 1;
    const int64_t L = static_cast<int64_t>(ms_to_idx.size());
    std::size_t lo = lo_ms < 0 ? 0 : ms_to_idx[static_cast<std::size_t>(std::min(lo_ms, L - 1))];
    std::size_t hi = hi_ms < L ? ms_to_idx[static_cast<std::size_t>(hi_ms)] : n;
    // A /ms_to_idx shorter than the events leaves [lo, n) unbounded: bisect with point reads
    // until the bracket is small (never the case for files of our writer or DSEC's).
    constexpr std::size_t kMaxBracket = 1 << 16;
    while (hi - lo > kMaxBracket) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (toSeconds(t.readOne(mid)) < ts)
        lo = mid + 1;
      else
        hi = mid;  // answer <= mid, and the search below can return hi itself
    }
    if (hi <= lo) return lo;
    std::vector<int64_t> tb(hi - lo);
    t.read(lo, hi - lo, H5T_NATIVE_INT64, tb.data());
    for (std::size_t i = 1; i < tb.size(); ++i)
      if (tb[i] < tb[i - 1])
        throw InputError(path, "/events/t",
                         "event " + std::to_string(lo + i) + ": t = " + num(tb[i]) +
                             " us is before the previous event's " + num(tb[i - 1]) + " us");
    const auto it =
        std::partition_point(tb.begin(), tb.end(), [&](int64_t v) { return toSeconds(v) < ts; });
    return lo + static_cast<std::size_t>(it - tb.begin());
  }
};

DsecEventReader::DsecEventReader(const std::string& path, int width, int height)
    : DsecEventReader(path, nullptr, 0, width, height) {}

DsecEventReader::DsecEventReader(const std::string& path, const void* image, std::size_t size,
                                 int width, int height)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.width = width;
  m.height = height;
  if (width <= 0 || height <= 0)
    throw std::invalid_argument(path + ": sensor size must be positive, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  QuietHdf5 quiet;
  // No image: the file at path (an empty image is no HDF5 file either: the same error).
  if (image && size == 0) throw InputError(path, "", "not an HDF5 file (empty image)");
  m.file = image ? openImageForReading(path, image, size) : openForReading(path);
  const hid_t f = m.file.get();

  m.p = openIntDataset(f, path, "/events/p");
  m.t = openIntDataset(f, path, "/events/t");
  m.x = openIntDataset(f, path, "/events/x");
  m.y = openIntDataset(f, path, "/events/y");
  m.narrow = m.t.storedAs(H5T_NATIVE_UINT32) && m.x.storedAs(H5T_NATIVE_UINT16) &&
             m.y.storedAs(H5T_NATIVE_UINT16) && m.p.storedAs(H5T_NATIVE_UINT8);
  m.n = m.t.length;
  for (const InDataset* d : {&m.p, &m.x, &m.y})
    if (d->length != m.n)
      d->fail("has " + std::to_string(d->length) + " events but /events/t has " +
              std::to_string(m.n));

  InDataset off = openIntDataset(f, path, "/t_offset", /*scalar_ok=*/true);
  if (off.length != 1) off.fail("must hold one value, has " + std::to_string(off.length));
  if (H5Dread(off.dset.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &m.t_offset) < 0)
    off.fail("cannot read: " + hdf5Error());
  requirePlausibleMicroseconds(path, "/t_offset", m.t_offset);

  for (const char* name : {"width", "height"}) {
    const auto v = readRootIntAttribute(f, name);
    const int expected = name[0] == 'w' ? width : height;
    if (v && *v != expected)
      throw InputError(path, std::string("attribute ") + name,
                       "file says " + num(*v) + ", expected " + std::to_string(expected));
  }

  if (m.n > 0) {
    m.t_first_us = m.t.readOne(0);
    m.t_last_us = m.t.readOne(m.n - 1);
    if (m.t_first_us < 0)
      m.t.fail("event 0: t = " + num(m.t_first_us) +
               " us is negative (t is relative to /t_offset)");
    if (m.t_last_us < m.t_first_us)
      m.t.fail("last event's t = " + num(m.t_last_us) + " us is before the first event's " +
               num(m.t_first_us) + " us");
    requirePlausibleMicroseconds(path, "/events/t", m.t_last_us, "last event's t");
  }

  InDataset ms = openIntDataset(f, path, "/ms_to_idx");
  // One entry per millisecond 0 .. floor(t_last / 1000). Tolerated, since other writers may
  // count differently: up to 1 s of trailing entries (all = N), and a shorter table (the
  // milliseconds it lacks are found by bisection). Refused: none at all, or absurd lengths.
  const hsize_t needed = m.n > 0 ? static_cast<hsize_t>(m.t_last_us / 1000 + 1) : 0;
  if (m.n > 0 && ms.length == 0)
    ms.fail("is empty but there are " + std::to_string(m.n) + " events");
  if (ms.length > needed + 1000)
    ms.fail("has " + std::to_string(ms.length) + " entries, but the last event at t = " +
            num(m.t_last_us) + " us needs only " + std::to_string(needed));
  std::vector<int64_t> raw(ms.length);
  ms.read(0, ms.length, H5T_NATIVE_INT64, raw.data());
  m.ms_to_idx.resize(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] < 0 || static_cast<uint64_t>(raw[i]) > m.n)
      ms.fail("entry " + std::to_string(i) + " = " + num(raw[i]) + " is outside [0, " +
              std::to_string(m.n) + "]");
    if (i > 0 && raw[i] < raw[i - 1])
      ms.fail("entry " + std::to_string(i) + " = " + num(raw[i]) + " is below entry " +
              std::to_string(i - 1) + " = " + num(raw[i - 1]) + " (must be non-decreasing)");
    if (i >= needed && static_cast<uint64_t>(raw[i]) != m.n)
      ms.fail("entry " + std::to_string(i) + " is after the last event and must be " +
              std::to_string(m.n) + ", is " + num(raw[i]));
    m.ms_to_idx[i] = static_cast<uint64_t>(raw[i]);
  }
  // Spot checks at both ends and 30 evenly spaced entries; next() checks every entry it passes.
  // L = 0 for a file without events, whose table may still hold trailing entries (all 0, as
  // checked above): nothing to check against t then.
  const std::size_t L = std::min(m.ms_to_idx.size(), static_cast<std::size_t>(needed));
  if (L > 0) {
    for (std::size_t s = 0; s <= 31; ++s) m.spotCheckMs(std::min(L - 1, s * (L - 1) / 31));
  }
}

DsecEventReader::~DsecEventReader() {
  if (impl_) {
    QuietHdf5 quiet;
    impl_.reset();
  }
}
DsecEventReader::DsecEventReader(DsecEventReader&&) noexcept = default;
DsecEventReader& DsecEventReader::operator=(DsecEventReader&&) noexcept = default;

std::size_t DsecEventReader::size() const { return impl_->n; }
int64_t DsecEventReader::tOffsetUs() const { return impl_->t_offset; }
double DsecEventReader::tFirst() const { return impl_->toSeconds(impl_->t_first_us); }
double DsecEventReader::tLast() const { return impl_->toSeconds(impl_->t_last_us); }
const std::string& DsecEventReader::path() const { return impl_->path; }
const std::vector<uint64_t>& DsecEventReader::msToIdx() const { return impl_->ms_to_idx; }

std::pair<std::size_t, std::size_t> DsecEventReader::indexRange(double t0, double t1) {
  QuietHdf5 quiet;
  const std::size_t b = impl_->lowerBound(t0);
  if (!(t1 > t0)) return {b, b};
  return {b, std::max(b, impl_->lowerBound(t1))};
}

core::EventArray DsecEventReader::read(double t0, double t1) {
  const auto [b, e] = indexRange(t0, t1);
  return readIndexRange(b, e);
}

core::EventArray DsecEventReader::readIndexRange(std::size_t begin, std::size_t end) {
  if (begin > end || end > impl_->n)
    throw std::out_of_range(impl_->path + ": event range [" + std::to_string(begin) + ", " +
                            std::to_string(end) + ") outside [0, " + std::to_string(impl_->n) +
                            ")");
  core::EventArray out;
  impl_->readRange(begin, end, out);
  return out;
}

bool DsecEventReader::next(core::EventArray& out, std::size_t max_events) {
  if (max_events == 0) throw std::invalid_argument(impl_->path + ": next() needs max_events > 0");
  Impl& m = *impl_;
  out.clear();
  if (m.pos >= m.n) return false;
  const std::size_t end = std::min(m.n, m.pos + max_events);
  m.readRange(m.pos, end, out);  // into out's own storage: no allocation in steady state
  m.pos = end;
  return true;
}

bool DsecEventReader::nextWindow(core::EventArray& out, double dt) {
  if (!(dt > 0.0)) throw std::invalid_argument(impl_->path + ": nextWindow() needs dt > 0");
  Impl& m = *impl_;
  out.clear();
  if (m.n == 0) return false;
  // Window k is [tFirst + k dt, tFirst + (k+1) dt): computing both ends from k (not by summing)
  // makes consecutive windows share their boundary exactly, so no event is lost or repeated.
  const double t0 = tFirst() + static_cast<double>(m.window_k) * dt;
  if (t0 > tLast()) return false;
  const double t1 = tFirst() + static_cast<double>(m.window_k + 1) * dt;
  const auto [b, e] = indexRange(t0, t1);
  m.readRange(b, e, out);
  ++m.window_k;
  return true;
}

void DsecEventReader::rewind() {
  impl_->pos = 0;
  impl_->window_k = 0;
}
std::size_t DsecEventReader::position() const { return impl_->pos; }

}  // namespace esvio::io
