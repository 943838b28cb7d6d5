#pragma once
// Raw DSEC-layout HDF5 files written dataset by dataset, bypassing DsecEventWriter, so the tests
// can make every kind of malformed file (the bad-input tests of the reader and of the tools).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace esvio::io::test_raw {

struct RawFile {
  std::vector<int64_t> p, t, x, y, ms_to_idx;
  int64_t t_offset = 0;
  hid_t t_type = H5T_STD_U32LE;
  bool with_p = true, with_t = true, with_x = true, with_y = true, with_ms = true,
       with_offset = true;
};

inline void writeRawDataset(hid_t file, const char* name, hid_t type,
                            const std::vector<int64_t>& v) {
  const hsize_t dims[1] = {v.size()};
  hid_t space = H5Screate_simple(1, dims, nullptr);
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t d = H5Dcreate2(file, name, type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  if (!v.empty()) {
    ASSERT_GE(H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  }
  H5Dclose(d);
  H5Pclose(lcpl);
  H5Sclose(space);
}

/// Writes f as dir/name; returns the path.
inline std::string writeRaw(const std::filesystem::path& dir, const RawFile& f,
                            const char* name = "events.h5") {
  const std::string path = (dir / name).string();
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(file, 0);
  if (f.with_p) writeRawDataset(file, "/events/p", H5T_STD_U8LE, f.p);
  if (f.with_t) writeRawDataset(file, "/events/t", f.t_type, f.t);
  if (f.with_x) writeRawDataset(file, "/events/x", H5T_STD_U16LE, f.x);
  if (f.with_y) writeRawDataset(file, "/events/y", H5T_STD_U16LE, f.y);
  if (f.with_ms) writeRawDataset(file, "/ms_to_idx", H5T_STD_U64LE, f.ms_to_idx);
  if (f.with_offset) {
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t d =
        H5Dcreate2(file, "/t_offset", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &f.t_offset);
    H5Dclose(d);
    H5Sclose(space);
  }
  H5Fclose(file);
  return path;
}

}  // namespace esvio::io::test_raw
