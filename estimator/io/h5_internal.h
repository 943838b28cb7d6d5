#pragma once
// Private to estimator/io (not installed, see the top-level CMakeLists.txt): the HDF5 plumbing
// shared by the DSEC event writer / reader and the label files (dsec_event_writer.cpp,
// dsec_event_reader.cpp, dsec_labels.cpp, h5_internal.cpp). Includes <hdf5.h>, which the public
// headers keep out of their users' builds.
#include <hdf5.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "estimator/io/dsec_h5.h"
#include "estimator/io/input_error.h"

namespace esvio::io::h5 {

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
/// "truncated file: eof = 4096, sblock->base_addr = 0, stored_eof = 1048576"; clears the stack.
std::string hdf5Error();

/// True if HDF5 can use the Blosc filter; the first call tries HDF5's default plugin folder
/// when HDF5_PLUGIN_PATH hides it (dsec_h5.h).
bool ensureBlosc();

/// "<path>.partial": where every writer writes until close() renames the file into place.
inline std::string partialPath(const std::string& path) { return path + ".partial"; }

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// A creation property list (file, group or dataset) that does not stamp the object with its
/// creation / modification times, which HDF5 does by default: with them two writes of the same
/// data differ byte for byte and a dataset cannot be verified by checksum.
Hid untimedPlist(hid_t cls, const std::string& path);

/// Dataset creation properties: chunked, extendible, compressed as asked.
Hid makeDcpl(std::size_t chunk, H5Compression compression, int level, const std::string& path);

/// HDF5 types of the unsigned integer T: in memory (native) and in the file (little-endian).
struct UintTypes {
  hid_t native, file;
};
template <typename T>
UintTypes uintTypes() {
  // H5T_* are run-time ids (they need the library open), hence a function, not a constant.
  static_assert(std::is_unsigned_v<T> && sizeof(T) <= 8, "an unsigned integer of <= 64 bits");
  if constexpr (sizeof(T) == 1)
    return {H5T_NATIVE_UINT8, H5T_STD_U8LE};
  else if constexpr (sizeof(T) == 2)
    return {H5T_NATIVE_UINT16, H5T_STD_U16LE};
  else if constexpr (sizeof(T) == 4)
    return {H5T_NATIVE_UINT32, H5T_STD_U32LE};
  else
    return {H5T_NATIVE_UINT64, H5T_STD_U64LE};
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

/// A fixed-length, NUL-padded string attribute (what h5py reads as bytes).
void writeStringAttribute(hid_t obj, const char* name, const std::string& value,
                          const std::string& path);

/// Creates (truncating) partialPath(path), the root group without time stamps.
Hid createPartialFile(const std::string& path);

/// Closes the file (the final flush can fail: disk full) and publishes it under its real name.
void publish(Hid& file, const std::string& path);

/// The writers' shared Options checks: chunk_size in 1..2^26, level in 0..9 when compressed;
/// "" or "field: reason" (the validate() convention).
std::string compressionError(H5Compression c, int level, std::size_t chunk_size);

// ---------------------------------------------------------------------------------------------
// Reading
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
  /// out-of-range values saturate, which the range checks then reject). dxpl: a
  /// ConversionBuffer's list for reads repeated in a loop.
  void read(hsize_t begin, hsize_t count, hid_t mem_type, void* buf,
            hid_t dxpl = H5P_DEFAULT) const;
  /// Element i as an int64.
  int64_t readOne(hsize_t i) const;
  /// True if the stored dtype is the memory type mem_type (same size, sign and byte order), so
  /// that reading into it converts nothing.
  bool storedAs(hid_t mem_type) const;
};

/// A dataset-transfer property list that owns HDF5's type-conversion buffer. With the default
/// list, every H5Dread that converts types callocs a fresh 1 MiB buffer (H5FL_blk_calloc in
/// H5D__read): on 10 000-event reads of four columns, that memset was a third of the DSEC
/// reader's time (perf, bench_io BM_Stream). HDF5 uses a buffer given by H5Pset_buffer as it is.
class ConversionBuffer {
 public:
  explicit ConversionBuffer(std::size_t bytes = std::size_t{1} << 20);
  hid_t list() const { return dxpl_.get(); }

 private:
  std::unique_ptr<unsigned char[]> buf_;
  Hid dxpl_;
};

/// Opens an existing HDF5 file read-only; errors name the file (missing, not HDF5, unreadable).
/// Call with HDF5's error printing off (QuietHdf5).
Hid openForReading(const std::string& path);

/// Opens an HDF5 file image (a copy of it) read-only with the core driver.
Hid openImageForReading(const std::string& name, const void* image, std::size_t size);

/// True if the absolute path name (e.g. "/events/t") exists, checking each group on the way.
bool linkExists(hid_t file, const std::string& name);

/// Opens name as an integer dataset of rank 1 (or rank 0 when scalar_ok).
InDataset openIntDataset(hid_t file, const std::string& path, const std::string& name,
                         bool scalar_ok = false);

/// Reads a scalar integer attribute of the root group if present.
std::optional<int64_t> readRootIntAttribute(hid_t file, const char* name);

inline std::string num(int64_t v) { return std::to_string(v); }

}  // namespace esvio::io::h5
