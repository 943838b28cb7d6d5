#include "estimator/io/dsec_h5.h"

#include <dlfcn.h>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <type_traits>

#include "estimator/io/input_error.h"

namespace esvio::io {
namespace {

// ---------------------------------------------------------------------------------------------
// HDF5 plumbing
// ---------------------------------------------------------------------------------------------

/// Owns one HDF5 id and closes it with the matching H5?close.
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Hid() { reset(); }
  Hid(Hid&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  /// Closes now and reports whether HDF5 accepted (matters for files: the final flush).
  bool reset() {
    bool ok = true;
    if (id_ >= 0 && closer_ != nullptr) ok = closer_(id_) >= 0;
    id_ = H5I_INVALID_HID;
    return ok;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

/// HDF5 prints its error stack to stderr by default; our callers get the text in an exception
/// instead. Scoped so that other users of the library in the process keep their setting.
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// The innermost (most specific) message of the current HDF5 error stack, e.g.
/// "truncated file: eof = 4096, sblock->base_addr = 0, stored_eof = 1048576".
std::string hdf5Error() {
  std::string innermost;
  auto walk = [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
    if (e->desc != nullptr && e->desc[0] != '\0') *static_cast<std::string*>(data) = e->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walk, &innermost);
  H5Eclear2(H5E_DEFAULT);
  return innermost.empty() ? "unknown HDF5 error" : innermost;
}

/// The Blosc filter makes libblosc allocate its global context once and never frees it (no
/// blosc_destroy). HDF5 unloads its plugins at exit, which unmaps libblosc and leaves that block
/// unreachable, so LeakSanitizer reports it in every process that used Blosc. Keeping libblosc
/// mapped for the life of the process (RTLD_NODELETE) keeps the block reachable; if the library
/// has another name on some system, dlopen fails and nothing changes.
void pinBloscLibrary() {
  static const bool pinned = dlopen("libblosc.so.1", RTLD_NOW | RTLD_NODELETE) != nullptr;
  (void)pinned;
}

std::once_flag g_blosc_once;
bool g_blosc_available = false;

bool ensureBlosc() {
  std::call_once(g_blosc_once, [] {
    QuietHdf5 quiet;
    // H5Zfilter_avail also tries to load the plugin from the plugin path.
    if (H5Zfilter_avail(kBloscFilterId) > 0) {
      g_blosc_available = true;
      return;
    }
    // HDF5_PLUGIN_PATH replaces the compiled-in folder; put Debian's folder back (dsec_h5.h).
    // Prepend, not append: HDF5 1.10.8 gives up at the first listed folder it cannot open.
    H5PLprepend(H5_DEFAULT_PLUGINDIR);
    g_blosc_available = H5Zfilter_avail(kBloscFilterId) > 0;
    H5Eclear2(H5E_DEFAULT);
  });
  if (g_blosc_available) pinBloscLibrary();
  return g_blosc_available;
}

std::string partialPath(const std::string& path) { return path + ".partial"; }

/// A creation property list (file, group or dataset) that does not stamp the object with its
/// creation / modification times, which HDF5 does by default: with them two writes of the same
/// data differ byte for byte and a dataset cannot be verified by checksum.
Hid untimedPlist(hid_t cls, const std::string& path) {
  Hid p(H5Pcreate(cls), H5Pclose);
  if (!p.valid() || H5Pset_obj_track_times(p.get(), false) < 0)
    throw std::runtime_error(path + ": cannot set up HDF5 creation properties: " + hdf5Error());
  return p;
}

/// Dataset creation properties: chunked, extendible, compressed as asked.
Hid makeDcpl(std::size_t chunk, H5Compression compression, int level, const std::string& path) {
  Hid dcpl = untimedPlist(H5P_DATASET_CREATE, path);
  const hsize_t dims[1] = {static_cast<hsize_t>(chunk)};
  bool ok = H5Pset_chunk(dcpl.get(), 1, dims) >= 0 &&
            H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER) >= 0;
  if (ok && compression == H5Compression::kGzip) {
    // Shuffle groups the bytes of multi-byte integers; slowly varying t and y compress far better.
    ok = H5Pset_shuffle(dcpl.get()) >= 0 &&
         H5Pset_deflate(dcpl.get(), static_cast<unsigned>(level)) >= 0;
  } else if (ok && compression == H5Compression::kBlosc) {
    if (!ensureBlosc())
      throw std::runtime_error(path +
                               ": Blosc HDF5 filter (id 32001) not available; install "
                               "hdf5-filter-plugin-blosc-serial");
    // cd_values[0..3] are filled by the filter's set_local (version, typesize, chunk bytes);
    // [4] clevel, [5] byte shuffle on, [6] compressor 1 = lz4 (fast to decode, as in DSEC).
    const unsigned cd[7] = {0, 0, 0, 0, static_cast<unsigned>(level), 1, 1};
    // Optional: Blosc declines incompressible chunks, HDF5 then stores them raw.
    ok = H5Pset_filter(dcpl.get(), kBloscFilterId, H5Z_FLAG_OPTIONAL, 7, cd) >= 0;
  }
  if (!ok)
    throw std::runtime_error(path + ": cannot set up HDF5 dataset properties: " + hdf5Error());
  return dcpl;
}

/// HDF5 types of the unsigned integer T: in memory (native) and in the file (little-endian).
struct UintTypes {
  hid_t native, file;
};
template <typename T>
UintTypes uintTypes() {
  // H5T_* are run-time ids (they need the library open), hence a function, not a constant.
  static_assert(std::is_unsigned_v<T> && sizeof(T) <= 8, "an unsigned integer of <= 64 bits");
  if constexpr (sizeof(T) == 1) return {H5T_NATIVE_UINT8, H5T_STD_U8LE};
  else if constexpr (sizeof(T) == 2) return {H5T_NATIVE_UINT16, H5T_STD_U16LE};
  else if constexpr (sizeof(T) == 4) return {H5T_NATIVE_UINT32, H5T_STD_U32LE};
  else return {H5T_NATIVE_UINT64, H5T_STD_U64LE};
}

/// One extendible 1-D dataset filled through a buffer of one chunk, so every write covers whole
/// chunks (compressed chunks are then encoded once) except the tail written by flush().
template <typename T>
class Appender {
 public:
  Appender(hid_t file, const std::string& name, std::size_t chunk, H5Compression compression,
           int level, const std::string& path)
      : name_(name), path_(path), chunk_(chunk) {
    const hsize_t zero[1] = {0};
    const hsize_t unlimited[1] = {H5S_UNLIMITED};
    Hid space(H5Screate_simple(1, zero, unlimited), H5Sclose);
    Hid dcpl = makeDcpl(chunk, compression, level, path);
    Hid lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
    H5Pset_create_intermediate_group(lcpl.get(), 1);
    dset_ = Hid(H5Dcreate2(file, name.c_str(), uintTypes<T>().file, space.get(), lcpl.get(),
                           dcpl.get(), H5P_DEFAULT),
                H5Dclose);
    if (!dset_.valid()) fail("cannot create dataset");
    buffer_.reserve(chunk);
  }
  void push(T v) {
    buffer_.push_back(v);
    if (buffer_.size() >= chunk_) flush();
  }
  void flush() {
    if (buffer_.empty()) return;
    const hsize_t start[1] = {written_};
    const hsize_t count[1] = {buffer_.size()};
    const hsize_t total[1] = {written_ + buffer_.size()};
    if (H5Dset_extent(dset_.get(), total) < 0) fail("cannot extend dataset");
    Hid fspace(H5Dget_space(dset_.get()), H5Sclose);
    Hid mspace(H5Screate_simple(1, count, nullptr), H5Sclose);
    if (!fspace.valid() || !mspace.valid() ||
        H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0 ||
        H5Dwrite(dset_.get(), uintTypes<T>().native, mspace.get(), fspace.get(), H5P_DEFAULT,
                 buffer_.data()) < 0)
      fail("cannot write");
    written_ += buffer_.size();
    buffer_.clear();
  }
  void close() {
    flush();
    if (!dset_.reset()) fail("cannot close dataset");
  }
  std::size_t size() const { return written_ + buffer_.size(); }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path_ + ":" + name_ + ": " + what + ": " + hdf5Error());
  }
  std::string name_, path_;
  std::size_t chunk_;
  Hid dset_;
  std::vector<T> buffer_;
  hsize_t written_ = 0;
};

template <typename T>
void writeScalarAttribute(hid_t obj, const char* name, hid_t file_type, hid_t mem_type,
                          const T& value, const std::string& path) {
  Hid space(H5Screate(H5S_SCALAR), H5Sclose);
  Hid attr(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.valid() || H5Awrite(attr.get(), mem_type, &value) < 0)
    throw std::runtime_error(path + ": cannot write attribute " + name + ": " + hdf5Error());
}

void writeStringAttribute(hid_t obj, const char* name, const std::string& value,
                          const std::string& path) {
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  Hid space(H5Screate(H5S_SCALAR), H5Sclose);
  Hid attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  std::string padded = value.empty() ? std::string(1, '\0') : value;
  if (!attr.valid() || H5Awrite(attr.get(), type.get(), padded.data()) < 0)
    throw std::runtime_error(path + ": cannot write attribute " + name + ": " + hdf5Error());
}

Hid createPartialFile(const std::string& path) {
  const std::string partial = partialPath(path);
  Hid fcpl = untimedPlist(H5P_FILE_CREATE, path);  // the root group's times
  Hid file(H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose);
  if (!file.valid())
    throw std::runtime_error(partial + ": cannot create HDF5 file: " + hdf5Error());
  return file;
}

/// Closes the file (the final flush can fail: disk full) and publishes it under its real name.
void publish(Hid& file, const std::string& path) {
  const std::string partial = partialPath(path);
  if (!file.reset()) throw std::runtime_error(partial + ": cannot close HDF5 file: " + hdf5Error());
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec) throw std::runtime_error(partial + ": cannot rename to " + path + ": " + ec.message());
}

void validateCompression(H5Compression c, int level, std::size_t chunk_size) {
  if (chunk_size == 0) throw std::invalid_argument("Options.chunk_size must be > 0");
  if (chunk_size > (std::size_t{1} << 26))
    throw std::invalid_argument("Options.chunk_size must be <= 2^26 events");
  if (c != H5Compression::kNone && (level < 0 || level > 9))
    throw std::invalid_argument("Options.level must be in 0..9, got " + std::to_string(level));
}

// ---------------------------------------------------------------------------------------------
// Reading helpers
// ---------------------------------------------------------------------------------------------

/// An opened 1-D integer dataset of a file being read; errors name file and dataset.
struct InDataset {
  std::string file;
  std::string name;
  Hid dset;
  Hid space;
  hsize_t length = 0;
  bool blosc = false;  ///< uses filter 32001 (for a better error message)

  [[noreturn]] void fail(const std::string& what) const { throw InputError(file, name, what); }

  /// Reads elements [begin, begin + count) converted to mem_type (HDF5 converts integer types;
  /// out-of-range values saturate, which the range checks then reject).
  void read(hsize_t begin, hsize_t count, hid_t mem_type, void* buf) const {
    if (count == 0) return;
    const hsize_t start[1] = {begin};
    const hsize_t n[1] = {count};
    Hid mspace(H5Screate_simple(1, n, nullptr), H5Sclose);
    if (H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, n, nullptr) < 0 ||
        H5Dread(dset.get(), mem_type, mspace.get(), space.get(), H5P_DEFAULT, buf) < 0) {
      std::string msg = hdf5Error();
      if (blosc && !ensureBlosc())
        msg += " (Blosc filter 32001 not available: install hdf5-filter-plugin-blosc-serial)";
      fail("cannot read elements [" + std::to_string(begin) + ", " + std::to_string(begin + count) +
           "): " + msg + " (corrupted or truncated file?)");
    }
  }
  int64_t readOne(hsize_t i) const {
    int64_t v = 0;
    read(i, 1, H5T_NATIVE_INT64, &v);
    return v;
  }
};

/// Opens an existing HDF5 file read-only; errors name the file (missing, not HDF5, unreadable).
/// Call with HDF5's error printing off (QuietHdf5).
Hid openForReading(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw InputError(path, "", "not an HDF5 file");
  }
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid())
    throw InputError(path, "", "cannot open HDF5 file (truncated or corrupted?): " + hdf5Error());
  return file;
}

/// Opens an HDF5 file image (a copy of it) read-only with the core driver.
Hid openImageForReading(const std::string& name, const void* image, std::size_t size) {
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (!fapl.valid() || H5Pset_fapl_core(fapl.get(), 1 << 16, /*backing_store=*/0) < 0 ||
      H5Pset_file_image(fapl.get(), const_cast<void*>(image), size) < 0)
    throw InputError(name, "", "cannot set up the in-memory HDF5 file: " + hdf5Error());
  Hid file(H5Fopen(name.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
  if (!file.valid())
    throw InputError(name, "", "cannot open the HDF5 file image (truncated or corrupted?): " +
                                   hdf5Error());
  return file;
}

bool linkExists(hid_t file, const std::string& name) {
  // H5Lexists fails (negative) if an intermediate group is missing: check each level.
  std::size_t pos = 0;
  while ((pos = name.find('/', pos + 1)) != std::string::npos)
    if (H5Lexists(file, name.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  return H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0;
}

/// Opens name as an integer dataset of rank 1 (or rank 0 when scalar_ok).
InDataset openIntDataset(hid_t file, const std::string& path, const std::string& name,
                         bool scalar_ok = false) {
  InDataset d;
  d.file = path;
  d.name = name;
  if (!linkExists(file, name)) d.fail("missing dataset");
  d.dset = Hid(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.dset.valid()) d.fail("cannot open dataset: " + hdf5Error());
  Hid type(H5Dget_type(d.dset.get()), H5Tclose);
  if (!type.valid() || H5Tget_class(type.get()) != H5T_INTEGER)
    d.fail("dtype must be an integer type");
  d.space = Hid(H5Dget_space(d.dset.get()), H5Sclose);
  const int rank = d.space.valid() ? H5Sget_simple_extent_ndims(d.space.get()) : -1;
  if (rank == 0 && scalar_ok) {
    d.length = 1;
  } else if (rank == 1) {
    hsize_t dims[1] = {0};
    H5Sget_simple_extent_dims(d.space.get(), dims, nullptr);
    d.length = dims[0];
  } else {
    d.fail("must be a 1-D array, has rank " + std::to_string(rank));
  }
  Hid dcpl(H5Dget_create_plist(d.dset.get()), H5Pclose);
  if (dcpl.valid()) {
    const int nfilters = H5Pget_nfilters(dcpl.get());
    for (int i = 0; i < nfilters; ++i) {
      unsigned flags = 0;
      std::size_t nelem = 0;
      unsigned cd[1];
      unsigned config = 0;
      if (H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &nelem, cd, 0, nullptr,
                         &config) == kBloscFilterId)
        d.blosc = true;
    }
  }
  if (d.blosc) ensureBlosc();
  H5Eclear2(H5E_DEFAULT);
  return d;
}

/// Reads a scalar integer attribute of the root group if present.
std::optional<int64_t> readRootIntAttribute(hid_t file, const char* name) {
  if (H5Aexists(file, name) <= 0) return std::nullopt;
  Hid attr(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
  Hid type(attr.valid() ? H5Aget_type(attr.get()) : H5I_INVALID_HID, H5Tclose);
  int64_t v = 0;
  if (!type.valid() || H5Tget_class(type.get()) != H5T_INTEGER ||
      H5Aread(attr.get(), H5T_NATIVE_INT64, &v) < 0)
    return std::nullopt;
  return v;
}

std::string num(int64_t v) { return std::to_string(v); }

}  // namespace

bool bloscAvailable() { return ensureBlosc(); }

// =============================================================================================
// DsecEventWriter
// =============================================================================================

void DsecEventWriter::Options::validate() const {
  if (width <= 0 || width > 65536)
    throw std::invalid_argument("DsecEventWriter::Options.width must be in 1..65536, got " +
                                std::to_string(width));
  if (height <= 0 || height > 65536)
    throw std::invalid_argument("DsecEventWriter::Options.height must be in 1..65536, got " +
                                std::to_string(height));
  validateCompression(compression, level, chunk_size);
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
  options.validate();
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

// =============================================================================================
// DsecEventReader
// =============================================================================================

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

  double toSeconds(int64_t t_rel) const { return static_cast<double>(t_offset + t_rel) / 1e6; }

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

  /// Reads and validates events [begin, end) into out (appending).
  void readBlock(std::size_t begin, std::size_t end, core::EventArray& out) const {
    const std::size_t cnt = end - begin;
    const std::size_t extra = begin > 0 ? 1 : 0;  // t[begin - 1] for the ordering check
    std::vector<int64_t> tb(cnt + extra);
    std::vector<int32_t> xb(cnt), yb(cnt), pb(cnt);
    t.read(begin - extra, cnt + extra, H5T_NATIVE_INT64, tb.data());
    x.read(begin, cnt, H5T_NATIVE_INT32, xb.data());
    y.read(begin, cnt, H5T_NATIVE_INT32, yb.data());
    p.read(begin, cnt, H5T_NATIVE_INT32, pb.data());
    const int64_t* tt = tb.data() + extra;
    int64_t prev = extra ? tb[0] : 0;
    // First millisecond whose ms_to_idx entry must point into this block.
    std::size_t ms = extra ? static_cast<std::size_t>(prev / 1000 + 1) : 0;
    for (std::size_t i = 0; i < cnt; ++i) {
      const std::size_t k = begin + i;
      if (tt[i] < prev)
        throw InputError(path, "/events/t",
                         "event " + std::to_string(k) + ": t = " + num(tt[i]) +
                             " us is before the previous event's " + num(prev) + " us");
      prev = tt[i];
      if (xb[i] < 0 || xb[i] >= width)
        throw InputError(path, "/events/x",
                         "event " + std::to_string(k) + ": x = " + std::to_string(xb[i]) +
                             " is outside the sensor width " + std::to_string(width));
      if (yb[i] < 0 || yb[i] >= height)
        throw InputError(path, "/events/y",
                         "event " + std::to_string(k) + ": y = " + std::to_string(yb[i]) +
                             " is outside the sensor height " + std::to_string(height));
      if (pb[i] != 0 && pb[i] != 1)
        throw InputError(path, "/events/p",
                         "event " + std::to_string(k) + ": polarity " + std::to_string(pb[i]) +
                             " is not 0 or 1");
      while (ms < ms_to_idx.size() && static_cast<int64_t>(ms) * 1000 <= tt[i]) {
        if (ms_to_idx[ms] != k)
          throw InputError(path, "/ms_to_idx",
                           "entry " + std::to_string(ms) + " = " + std::to_string(ms_to_idx[ms]) +
                               " but the first event with t >= " + num(int64_t(ms) * 1000) +
                               " us is " + std::to_string(k));
        ++ms;
      }
    }
    const std::size_t o = out.size();
    out.t.resize(o + cnt);
    out.x.resize(o + cnt);
    out.y.resize(o + cnt);
    out.p.resize(o + cnt);
    for (std::size_t i = 0; i < cnt; ++i) {
      out.t[o + i] = toSeconds(tt[i]);
      out.x[o + i] = static_cast<uint16_t>(xb[i]);
      out.y[o + i] = static_cast<uint16_t>(yb[i]);
      out.p[o + i] = pb[i] ? int8_t{1} : int8_t{-1};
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
  m.n = m.t.length;
  for (const InDataset* d : {&m.p, &m.x, &m.y})
    if (d->length != m.n)
      d->fail("has " + std::to_string(d->length) + " events but /events/t has " +
              std::to_string(m.n));

  InDataset off = openIntDataset(f, path, "/t_offset", /*scalar_ok=*/true);
  if (off.length != 1) off.fail("must hold one value, has " + std::to_string(off.length));
  if (H5Dread(off.dset.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &m.t_offset) < 0)
    off.fail("cannot read: " + hdf5Error());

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
  QuietHdf5 quiet;
  core::EventArray out;
  out.reserve(end - begin);
  constexpr std::size_t kBlock = std::size_t{1} << 20;  // bounds the temporary buffers
  for (std::size_t b = begin; b < end; b += kBlock)
    impl_->readBlock(b, std::min(end, b + kBlock), out);
  return out;
}

bool DsecEventReader::next(core::EventArray& out, std::size_t max_events) {
  if (max_events == 0) throw std::invalid_argument(impl_->path + ": next() needs max_events > 0");
  Impl& m = *impl_;
  out.clear();
  if (m.pos >= m.n) return false;
  const std::size_t end = std::min(m.n, m.pos + max_events);
  out = readIndexRange(m.pos, end);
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
  out = read(t0, t1);
  ++m.window_k;
  return true;
}

void DsecEventReader::rewind() {
  impl_->pos = 0;
  impl_->window_k = 0;
}
std::size_t DsecEventReader::position() const { return impl_->pos; }

// =============================================================================================
// Labels
// =============================================================================================

void DsecLabelWriter::Options::validate() const {
  validateCompression(compression, level, chunk_size);
}

struct DsecLabelWriter::Impl {
  std::string path;
  Options opt;
  Hid file;
  std::unique_ptr<Appender<uint8_t>> labels;
  bool closed = false;
};

DsecLabelWriter::DsecLabelWriter(const std::string& path, const Options& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  QuietHdf5 quiet;
  impl_->path = path;
  impl_->opt = options;
  impl_->file = createPartialFile(path);
  impl_->labels = std::make_unique<Appender<uint8_t>>(
      impl_->file.get(), "/labels", options.chunk_size, options.compression, options.level, path);
}

DsecLabelWriter::~DsecLabelWriter() {
  if (!impl_ || impl_->closed) return;
  QuietHdf5 quiet;
  impl_->labels.reset();
  impl_->file.reset();
  H5Eclear2(H5E_DEFAULT);
}

void DsecLabelWriter::append(const std::vector<uint8_t>& labels) {
  if (impl_->closed) throw std::logic_error(impl_->path + ": append() after close()");
  QuietHdf5 quiet;
  for (uint8_t v : labels) impl_->labels->push(v);
}

void DsecLabelWriter::close() {
  Impl& m = *impl_;
  if (m.closed) return;
  QuietHdf5 quiet;
  m.labels->close();
  if (!m.opt.legend.empty()) writeStringAttribute(m.file.get(), "legend", m.opt.legend, m.path);
  publish(m.file, m.path);
  m.closed = true;
}

std::size_t DsecLabelWriter::size() const { return impl_->labels ? impl_->labels->size() : 0; }

struct DsecLabelReader::Impl {
  std::string path;
  Hid file;
  InDataset labels;
  std::string legend;
};

DsecLabelReader::DsecLabelReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  QuietHdf5 quiet;
  m.file = openForReading(path);
  m.labels = openIntDataset(m.file.get(), path, "/labels");
  if (H5Aexists(m.file.get(), "legend") > 0) {
    Hid attr(H5Aopen(m.file.get(), "legend", H5P_DEFAULT), H5Aclose);
    Hid type(attr.valid() ? H5Aget_type(attr.get()) : H5I_INVALID_HID, H5Tclose);
    if (type.valid() && H5Tget_class(type.get()) == H5T_STRING && !H5Tis_variable_str(type.get())) {
      std::string s(H5Tget_size(type.get()), '\0');
      if (H5Aread(attr.get(), type.get(), s.data()) >= 0) m.legend = s.substr(0, s.find('\0'));
    }
  }
  H5Eclear2(H5E_DEFAULT);
}

DsecLabelReader::~DsecLabelReader() {
  if (impl_) {
    QuietHdf5 quiet;
    impl_.reset();
  }
}
DsecLabelReader::DsecLabelReader(DsecLabelReader&&) noexcept = default;
DsecLabelReader& DsecLabelReader::operator=(DsecLabelReader&&) noexcept = default;

std::size_t DsecLabelReader::size() const { return impl_->labels.length; }
std::string DsecLabelReader::legend() const { return impl_->legend; }

std::vector<uint8_t> DsecLabelReader::read(std::size_t begin, std::size_t end) {
  Impl& m = *impl_;
  if (begin > end || end > m.labels.length)
    throw InputError(m.path, "/labels",
                     "range [" + std::to_string(begin) + ", " + std::to_string(end) +
                         ") outside the " + std::to_string(m.labels.length) + " labels");
  QuietHdf5 quiet;
  std::vector<int32_t> raw(end - begin);
  m.labels.read(begin, end - begin, H5T_NATIVE_INT32, raw.data());
  std::vector<uint8_t> out(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] < 0 || raw[i] > 255)
      m.labels.fail("label " + std::to_string(begin + i) + " = " + std::to_string(raw[i]) +
                    " is outside 0..255");
    out[i] = static_cast<uint8_t>(raw[i]);
  }
  return out;
}

}  // namespace esvio::io
