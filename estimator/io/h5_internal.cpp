#include "estimator/io/h5_internal.h"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <system_error>

namespace esvio::io {
namespace h5 {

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

namespace {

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

}  // namespace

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

Hid untimedPlist(hid_t cls, const std::string& path) {
  Hid p(H5Pcreate(cls), H5Pclose);
  if (!p.valid() || H5Pset_obj_track_times(p.get(), false) < 0)
    throw std::runtime_error(path + ": cannot set up HDF5 creation properties: " + hdf5Error());
  return p;
}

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

void publish(Hid& file, const std::string& path) {
  const std::string partial = partialPath(path);
  if (!file.reset()) throw std::runtime_error(partial + ": cannot close HDF5 file: " + hdf5Error());
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec) throw std::runtime_error(partial + ": cannot rename to " + path + ": " + ec.message());
}

std::string compressionError(H5Compression c, int level, std::size_t chunk_size) {
  if (chunk_size == 0) return "chunk_size: must be > 0";
  if (chunk_size > (std::size_t{1} << 26)) return "chunk_size: must be <= 2^26 events";
  if (c != H5Compression::kNone && (level < 0 || level > 9))
    return "level: must be in 0..9, got " + std::to_string(level);
  return "";
}

ConversionBuffer::ConversionBuffer(std::size_t bytes)
    : buf_(new unsigned char[bytes]), dxpl_(H5Pcreate(H5P_DATASET_XFER), H5Pclose) {
  if (!dxpl_.valid() || H5Pset_buffer(dxpl_.get(), bytes, buf_.get(), nullptr) < 0)
    throw std::runtime_error("HDF5: cannot set a type-conversion buffer: " + hdf5Error());
}

void InDataset::read(hsize_t begin, hsize_t count, hid_t mem_type, void* buf, hid_t dxpl) const {
  if (count == 0) return;
  const hsize_t start[1] = {begin};
  const hsize_t n[1] = {count};
  Hid mspace(H5Screate_simple(1, n, nullptr), H5Sclose);
  if (H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, n, nullptr) < 0 ||
      H5Dread(dset.get(), mem_type, mspace.get(), space.get(), dxpl, buf) < 0) {
    std::string msg = hdf5Error();
    if (blosc && !ensureBlosc())
      msg += " (Blosc filter 32001 not available: install hdf5-filter-plugin-blosc-serial)";
    fail("cannot read elements [" + std::to_string(begin) + ", " + std::to_string(begin + count) +
         "): " + msg + " (corrupted or truncated file?)");
  }
}

int64_t InDataset::readOne(hsize_t i) const {
  int64_t v = 0;
  read(i, 1, H5T_NATIVE_INT64, &v);
  return v;
}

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

Hid openImageForReading(const std::string& name, const void* image, std::size_t size) {
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (!fapl.valid() || H5Pset_fapl_core(fapl.get(), 1 << 16, /*backing_store=*/0) < 0 ||
      H5Pset_file_image(fapl.get(), const_cast<void*>(image), size) < 0)
    throw InputError(name, "", "cannot set up the in-memory HDF5 file: " + hdf5Error());
  Hid file(H5Fopen(name.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
  if (!file.valid())
    throw InputError(name, "",
                     "cannot open the HDF5 file image (truncated or corrupted?): " + hdf5Error());
  return file;
}

bool linkExists(hid_t file, const std::string& name) {
  // H5Lexists fails (negative) if an intermediate group is missing: check each level.
  std::size_t pos = 0;
  while ((pos = name.find('/', pos + 1)) != std::string::npos)
    if (H5Lexists(file, name.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  return H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0;
}

bool InDataset::storedAs(hid_t mem_type) const {
  Hid type(H5Dget_type(dset.get()), H5Tclose);
  return type.valid() && H5Tequal(type.get(), mem_type) > 0;
}

InDataset openIntDataset(hid_t file, const std::string& path, const std::string& name,
                         bool scalar_ok) {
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

}  // namespace h5

bool bloscAvailable() { return h5::ensureBlosc(); }

}  // namespace esvio::io
