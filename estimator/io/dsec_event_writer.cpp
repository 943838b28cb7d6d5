#include "estimator/io/dsec_event_writer.h"

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "estimator/io/h5_internal.h"

namespace esvio::io {

using namespace h5;  // the private HDF5 plumbing of h5_internal.h

std::string DsecEventWriter::Options::validate() const {
  if (width <= 0 || width > 65536)
    return "width: must be in 1..65536, got " + std::to_string(width);
  if (height <= 0 || height > 65536)
    return "height: must be in 1..65536, got " + std::to_string(height);
  return compressionError(compression, level, chunk_size);
}

struct DsecEventWriter::Impl {
  std::string path;
  Options opt;
  Hid file;
  std::unique_ptr<Appender<uint8_t>> p;
  std::unique_ptr<Appender<uint32_t>> t;
  std::unique_ptr<Appender<uint16_t>> x;
  std::unique_ptr<Appender<uint16_t>> y;
  std::unique_ptr<Appender<uint64_t>> ms_to_idx;
  std::size_t count = 0;
  std::optional<int64_t> t_offset_us;
  double last_t = -std::numeric_limits<double>::infinity();
  int64_t next_ms = 0;  ///< first millisecond whose ms_to_idx entry is not yet known
  bool closed = false;

  [[noreturn]] void reject(std::size_t i, const std::string& what) const {
    throw std::invalid_argument(path + ": event " + std::to_string(count + i) + " (batch index " +
                                std::to_string(i) + "): " + what);
  }
};

DsecEventWriter::DsecEventWriter(const std::string& path, const Options& options)
    : impl_(std::make_unique<Impl>()) {
  if (const std::string e = options.validate(); !e.empty())
    throw std::invalid_argument("DsecEventWriter::Options." + e);
  QuietHdf5 quiet;
  impl_->path = path;
  impl_->opt = options;
  impl_->t_offset_us = options.t_offset_us;
  impl_->file = createPartialFile(path);
  const hid_t f = impl_->file.get();
  const std::size_t c = options.chunk_size;
  const H5Compression z = options.compression;
  const int l = options.level;
  {  // explicitly, not as an intermediate group of /events/p: those get the default (timed) plist
    Hid gcpl = untimedPlist(H5P_GROUP_CREATE, path);
    Hid g(H5Gcreate2(f, "/events", H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose);
    if (!g.valid())
      throw std::runtime_error(path + ":/events: cannot create group: " + hdf5Error());
  }
  // Dataset order as in DSEC files (alphabetical, as h5py lists them).
  impl_->p = std::make_unique<Appender<uint8_t>>(f, "/events/p", c, z, l, path);
  impl_->t = std::make_unique<Appender<uint32_t>>(f, "/events/t", c, z, l, path);
  impl_->x = std::make_unique<Appender<uint16_t>>(f, "/events/x", c, z, l, path);
  impl_->y = std::make_unique<Appender<uint16_t>>(f, "/events/y", c, z, l, path);
  impl_->ms_to_idx = std::make_unique<Appender<uint64_t>>(f, "/ms_to_idx", 4096, z, l, path);
}

DsecEventWriter::~DsecEventWriter() {
  if (!impl_ || impl_->closed) return;
  // Abandoned (exception or early exit): release the handles, keep only the .partial file.
  QuietHdf5 quiet;
  impl_->p.reset();
  impl_->t.reset();
  impl_->x.reset();
  impl_->y.reset();
  impl_->ms_to_idx.reset();
  impl_->file.reset();
  H5Eclear2(H5E_DEFAULT);
}

void DsecEventWriter::append(const core::EventArray& ev) {
  Impl& m = *impl_;
  if (m.closed) throw std::logic_error(m.path + ": append() after close()");
  const std::size_t n = ev.size();
  if (ev.x.size() != n || ev.y.size() != n || ev.p.size() != n)
    throw std::invalid_argument(m.path + ": EventArray fields have different lengths");
  if (n == 0) return;

  // Validate the whole batch before writing any of it.
  std::optional<int64_t> offset = m.t_offset_us;
  double last = m.last_t;
  for (std::size_t i = 0; i < n; ++i) {
    const double ti = ev.t[i];
    if (!std::isfinite(ti) || std::abs(ti) > 1e12)
      m.reject(i, "t = " + std::to_string(ti) + " s is not a valid time");
    if (ti < last) {
      std::ostringstream s;
      s.precision(17);
      s << "t = " << ti << " s is before the previous event (" << last
        << " s): events must be time-sorted";
      m.reject(i, s.str());
    }
    last = ti;
    const int64_t us = std::llround(ti * 1e6);
    if (!offset) offset = us;
    const int64_t rel = us - *offset;
    if (rel < 0) m.reject(i, "t = " + num(us) + " us is before t_offset = " + num(*offset) + " us");
    if (rel > int64_t{std::numeric_limits<uint32_t>::max()})
      m.reject(i, "t - t_offset = " + num(rel) + " us does not fit /events/t (uint32, 71.6 min)");
    if (ev.x[i] >= m.opt.width)
      m.reject(i, "x = " + std::to_string(ev.x[i]) + " is outside the sensor width " +
                      std::to_string(m.opt.width));
    if (ev.y[i] >= m.opt.height)
      m.reject(i, "y = " + std::to_string(ev.y[i]) + " is outside the sensor height " +
                      std::to_string(m.opt.height));
    if (ev.p[i] != 1 && ev.p[i] != -1)
      m.reject(i, "polarity " + std::to_string(ev.p[i]) + " is not +1 or -1");
  }

  QuietHdf5 quiet;
  m.t_offset_us = offset;
  m.last_t = last;
  for (std::size_t i = 0; i < n; ++i) {
    const int64_t rel = std::llround(ev.t[i] * 1e6) - *offset;
    // ms_to_idx[ms] = first event with t >= 1000 ms: every millisecond up to this event's gets
    // this event's index, unless an earlier event already claimed it.
    while (m.next_ms * 1000 <= rel) {
      m.ms_to_idx->push(m.count + i);
      ++m.next_ms;
    }
    m.p->push(ev.p[i] > 0 ? 1 : 0);
    m.t->push(static_cast<uint32_t>(rel));
    m.x->push(ev.x[i]);
    m.y->push(ev.y[i]);
  }
  m.count += n;
}

void DsecEventWriter::close() {
  Impl& m = *impl_;
  if (m.closed) return;
  QuietHdf5 quiet;
  m.p->close();
  m.t->close();
  m.x->close();
  m.y->close();
  m.ms_to_idx->close();
  const hid_t f = m.file.get();
  {
    const int64_t offset = m.t_offset_us.value_or(0);
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    Hid dcpl = untimedPlist(H5P_DATASET_CREATE, m.path);
    Hid d(H5Dcreate2(f, "/t_offset", H5T_STD_I64LE, space.get(), H5P_DEFAULT, dcpl.get(),
                     H5P_DEFAULT),
          H5Dclose);
    if (!d.valid() ||
        H5Dwrite(d.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &offset) < 0)
      throw std::runtime_error(m.path + ":/t_offset: cannot write: " + hdf5Error());
  }
  const int32_t w = m.opt.width, h = m.opt.height;
  writeScalarAttribute(f, "width", H5T_STD_I32LE, H5T_NATIVE_INT32, w, m.path);
  writeScalarAttribute(f, "height", H5T_STD_I32LE, H5T_NATIVE_INT32, h, m.path);
  publish(m.file, m.path);
  m.closed = true;
}

std::size_t DsecEventWriter::size() const { return impl_->count; }
const std::string& DsecEventWriter::path() const { return impl_->path; }

}  // namespace esvio::io
