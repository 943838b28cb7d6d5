// The DSEC events reader's target (dsec_h5): the input bytes describe an events.h5 (which
// datasets exist, their integer or float type, rank, length, chunking and contents, the width /
// height attributes, the sensor size asked for), the file is built in memory with HDF5's core
// driver, and DsecEventReader opens its file image (nothing touches the disk) and reads it every
// way it can be read.
//
// Why not raw bytes as the image: libhdf5's own parser crashes on malformed superblocks and
// object headers (seen within seconds of fuzzing), which is not code of this project and not
// what the reader's validation needs; described files reach every check of the reader instead:
// missing datasets, wrong types and ranks, unequal lengths, unsorted or negative times,
// /ms_to_idx tables that are short, long, decreasing or out of range, huge offsets.
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/io/dsec_event_reader.h"
#include "tests/fuzz/fuzz_targets.h"

namespace esvio::fuzz {
namespace fs = std::filesystem;

namespace {

// Reads the input front to back; past its end every value is 0.
class Bytes {
 public:
  Bytes(const uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  uint8_t u8() { return i_ < n_ ? d_[i_++] : 0; }
  uint64_t u64(int bytes) {
    uint64_t v = 0;
    for (int k = 0; k < bytes; ++k) v = v << 8 | u8();
    return v;
  }
  std::size_t left() const { return n_ - std::min(i_, n_); }

 private:
  const uint8_t* d_;
  std::size_t n_, i_ = 0;
};

// RAII for HDF5 ids in this file only.
struct Id {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Id() {
    if (id >= 0) close(id);
  }
};

hid_t fileType(uint8_t k) {
  switch (k % 10) {
    case 0:
      return H5T_STD_I8LE;
    case 1:
      return H5T_STD_U8LE;
    case 2:
      return H5T_STD_I16LE;
    case 3:
      return H5T_STD_U16LE;
    case 4:
      return H5T_STD_I32LE;
    case 5:
      return H5T_STD_U32LE;
    case 6:
      return H5T_STD_I64LE;
    case 7:
      return H5T_STD_U64LE;
    case 8:
      return H5T_IEEE_F32LE;
    default:
      return H5T_IEEE_F64LE;
  }
}

// One dataset: which of the plausible types (the layout's own, DSEC's) or any of fileType(),
// rank 0 / 1 / 2, up to 4095 elements, values raw or a sorted ramp (times), chunked or not.
void writeDataset(hid_t file, const char* name, uint8_t plausible_type, Bytes& in,
                  const std::vector<int64_t>* values_or_null) {
  const uint8_t flags = in.u8();
  if (flags & 0x80) return;  // missing dataset
  const hid_t type = (flags & 0x40) ? fileType(in.u8()) : fileType(plausible_type);
  const int rank = (flags & 0x30) == 0x30 ? 2 : (flags & 0x30) == 0x20 ? 0 : 1;
  std::vector<int64_t> v;
  if (values_or_null && !(flags & 0x08)) {
    v = *values_or_null;
  } else {
    const std::size_t n = rank == 0 ? 1 : static_cast<std::size_t>(in.u64(2) % 4096);
    v.resize(n);
    const bool ramp = flags & 0x04;
    int64_t acc = static_cast<int64_t>(in.u64(2));
    for (int64_t& x : v) {
      if (ramp) {
        acc += static_cast<int64_t>(in.u8() % 16);
        x = acc;
      } else {
        x = static_cast<int64_t>(in.u64(in.u8() % 9));
        if (in.u8() & 1) x = -x;
      }
    }
  }
  if (rank == 0) v.resize(1);
  hsize_t dims[2] = {rank == 2 ? (v.size() + 1) / 2 : v.size(), 2};
  if (rank == 2) v.resize(static_cast<std::size_t>(dims[0]) * 2);
  Id space{H5Screate_simple(std::max(rank, 1), dims, nullptr), H5Sclose};
  if (rank == 0) {
    H5Sclose(space.id);
    space.id = H5Screate(H5S_SCALAR);
  }
  Id dcpl{H5Pcreate(H5P_DATASET_CREATE), H5Pclose};
  if ((flags & 0x02) && rank == 1 && !v.empty()) {
    // At least 32 elements per chunk (or the whole dataset): HDF5 compresses every chunk with a
    // fresh zlib stream (a 256 KiB state, zeroed), and single-element chunks made building the
    // file cost ~100 ms per input; 32 still gives files of many chunks for the reader.
    hsize_t chunk[1] = {std::max<hsize_t>(1, std::min<hsize_t>(dims[0], 32 + in.u8()))};
    H5Pset_chunk(dcpl.id, 1, chunk);
    if (flags & 0x01) H5Pset_deflate(dcpl.id, 1);
  }
  Id lcpl{H5Pcreate(H5P_LINK_CREATE), H5Pclose};
  H5Pset_create_intermediate_group(lcpl.id, 1);
  Id d{H5Dcreate2(file, name, type, space.id, lcpl.id, dcpl.id, H5P_DEFAULT), H5Dclose};
  if (d.id < 0 || v.empty()) return;
  // Out-of-range values saturate in HDF5's conversion (its default), as a sloppy writer's would.
  H5Dwrite(d.id, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
}

void writeIntAttribute(hid_t file, const char* name, Bytes& in) {
  const uint8_t flags = in.u8();
  if (flags & 0x80) return;
  const int64_t v =
      (flags & 0x40) ? static_cast<int64_t>(in.u64(4)) - (1LL << 31) : (name[0] == 'w' ? 640 : 480);
  Id space{H5Screate(H5S_SCALAR), H5Sclose};
  Id a{H5Acreate2(file, name, (flags & 0x20) ? H5T_IEEE_F64LE : H5T_STD_I32LE, space.id,
                  H5P_DEFAULT, H5P_DEFAULT),
       H5Aclose};
  if (a.id >= 0) H5Awrite(a.id, H5T_NATIVE_INT64, &v);
}

// The described file as an HDF5 file image (empty when HDF5 refused to build it).
std::vector<uint8_t> buildImage(Bytes& in) {
  Id fapl{H5Pcreate(H5P_FILE_ACCESS), H5Pclose};
  H5Pset_fapl_core(fapl.id, 1 << 16, /*backing_store=*/0);
  std::vector<uint8_t> image;
  {
    Id file{H5Fcreate("dsec_fuzz.h5", H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id), H5Fclose};
    if (file.id < 0) return image;
    // A plausible event stream: sorted times (us), pixels, polarities, its /ms_to_idx.
    const std::size_t n = static_cast<std::size_t>(in.u64(2) % 2048);
    std::vector<int64_t> t(n), x(n), y(n), p(n);
    int64_t acc = static_cast<int64_t>(in.u64(1)) * 1000;
    for (std::size_t i = 0; i < n; ++i) {
      acc += static_cast<int64_t>(in.u8() % 64);
      t[i] = acc;
      x[i] = static_cast<int64_t>(in.u64(2) % 700);  // some beyond 640 x 480
      y[i] = static_cast<int64_t>(in.u64(2) % 520);
      p[i] = in.u8() % 3;
    }
    std::vector<int64_t> ms(n ? static_cast<std::size_t>(t.back() / 1000 + 1) : 0);
    for (std::size_t k = 0, i = 0; k < ms.size(); ++k) {
      while (i < n && t[i] < static_cast<int64_t>(k) * 1000) ++i;
      ms[k] = static_cast<int64_t>(i);
    }
    const std::vector<int64_t> off = {static_cast<int64_t>(in.u64(8))};
    writeDataset(file.id, "/events/p", 1, in, &p);
    writeDataset(file.id, "/events/t", 5, in, &t);
    writeDataset(file.id, "/events/x", 3, in, &x);
    writeDataset(file.id, "/events/y", 3, in, &y);
    writeDataset(file.id, "/ms_to_idx", 7, in, &ms);
    writeDataset(file.id, "/t_offset", 6, in, &off);
    writeIntAttribute(file.id, "width", in);
    writeIntAttribute(file.id, "height", in);
    H5Fflush(file.id, H5F_SCOPE_GLOBAL);
    const ssize_t size = H5Fget_file_image(file.id, nullptr, 0);
    if (size > 0) {
      image.resize(static_cast<std::size_t>(size));
      if (H5Fget_file_image(file.id, image.data(), image.size()) != size) image.clear();
    }
  }
  return image;
}

}  // namespace

void dsecH5(const fs::path&, const uint8_t* d, std::size_t n) {
  Bytes in(d, n);
  const int width = 1 + (in.u8() % 2 ? 639 : in.u8());
  const int height = 1 + (in.u8() % 2 ? 479 : in.u8());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // HDF5 prints nothing, the reader words errors
  // Every file open callocs HDF5's metadata cache (over 512 KiB) from its free lists, whose
  // default limits hand such blocks back to malloc on close: under ASan each then came from a
  // fresh mmap, and zeroing its page faults was most of this target's time (perf: 200 instead
  // of ~1000 executions/s). No limits: the block is reused, still zeroed on every open.
  static const bool unlimited = H5set_free_list_limits(-1, -1, -1, -1, -1, -1) >= 0;
  (void)unlimited;
  const std::vector<uint8_t> image = buildImage(in);
  if (image.empty()) return;
  io::DsecEventReader r("fuzz.h5", image.data(), image.size(), width, height);
  // Every way of reading: by time windows, by index range, streaming.
  const double t0 = r.tFirst(), t1 = r.tLast();
  const double step = std::max(1e-4, (t1 - t0) / 7.0);
  for (int k = -1; k <= 8; ++k) {  // by count: t += step may not move a huge t
    const double t = t0 + k * step;
    r.read(t, t + step);
  }
  r.readIndexRange(0, r.size());
  if (r.size() > 2) r.readIndexRange(r.size() / 3, r.size() - 1);
  // At most ~16 streaming calls: once the input is used up u8() is 0, and one event per call
  // over a 4096-event file (4 hyperslab reads each) made this target run at 35 executions/s.
  // Small files still stream one event at a time.
  const std::size_t per = std::max<std::size_t>(1 + in.u8(), r.size() / 16);
  core::EventArray chunk;
  while (r.next(chunk, per)) {
  }
}

}  // namespace esvio::fuzz
