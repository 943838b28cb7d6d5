#pragma once
// Event files in the DSEC layout (Gehrig et al., RA-L 2021; github.com/uzh-rpg/DSEC README):
//
//   /events/p   uint8   polarity 0 (darker) or 1 (brighter)
//   /events/t   uint32  microseconds, relative to /t_offset, non-decreasing
//   /events/x   uint16  column, 0 = left
//   /events/y   uint16  row, 0 = top
//   /ms_to_idx  uint64  ms_to_idx[ms] = index of the first event with t >= ms * 1000, i.e.
//                       t[ms_to_idx[ms]] >= 1000 ms and t[ms_to_idx[ms] - 1] < 1000 ms;
//                       one entry per millisecond 0 .. floor(t_last / 1000)
//   /t_offset   int64   scalar, microseconds; t_offset + t is the time shared with the other
//                       camera, the images and the ground truth
//
// The writer produces exactly these dtypes (plus root attributes "width"/"height", which DSEC
// files do not have and the reader does not require). The reader accepts any integer dtype for
// every dataset, so files from other DSEC-style writers (int64 t, int8 p) read too, and /t_offset
// may also be a 1-element array: VECtor's <seq>.synced.*_event.hdf5 are "in DSEC format" (its
// download page) and the scripts that read them index /t_offset with [:].
//
// In memory, time is seconds as double: t = (t_offset + t_file) / 1e6, exact to the microsecond
// (both terms are exact in a double below 2^53 us = 285 years, so their sum rounds once, and
// the division once more). The reader refuses a /t_offset or a last t beyond 1e17 us (1e11 s,
// kMaxPlausibleSeconds): not microseconds of any clock, and their int64 sum could overflow.
//
// Compression: none, gzip (built into HDF5) or Blosc (HDF5 filter 32001, what DSEC uses). Blosc is
// a dynamically loaded filter plugin; on Debian it comes from hdf5-filter-plugin-blosc-serial,
// installed at /usr/lib/<multiarch>/hdf5/serial/plugins/libH5Zblosc.so. That folder is HDF5's
// compiled-in default plugin path (H5_DEFAULT_PLUGINDIR), so HDF5 normally finds it by itself;
// but setting HDF5_PLUGIN_PATH in the environment *replaces* the default path, so before writing
// or reading Blosc data we check H5Zfilter_avail(32001) and, if it is missing, H5PLprepend() the
// default folder (prepend, because HDF5 1.10.8 stops searching at the first listed folder that
// does not exist; checked with HDF5_PLUGIN_PATH=/nonexistent). If it is still missing, writing
// throws and reading throws InputError naming the filter.
// Install: `apt-get install hdf5-filter-plugin-blosc-serial`.
//
// Labels: a per-event uint8 class (signal, shot noise, leak, hot pixel... as the simulator
// defines) lives in a separate file, e.g. labels_left.h5 beside events_left.h5, as one dataset
// /labels with the same length and order as /events/*; optional root string attribute "legend".
// Index ranges from DsecEventReader::indexRange() select the matching labels.
//
// Threads: Debian's serial HDF5 is built without thread safety, so use these classes (and any
// other HDF5 code in the process) from one thread at a time.
//
// All writers write "<path>.partial" and rename it to <path> in close(), so a crashed or
// interrupted run never leaves a complete-looking file. A writer destroyed without close()
// leaves only the .partial file.
//
// The classes: DsecEventWriter (dsec_event_writer.h), DsecEventReader (dsec_event_reader.h),
// DsecLabelWriter / DsecLabelReader (dsec_labels.h); this header holds what they share. The
// HDF5 plumbing behind them is private to estimator/io (h5_internal.h).

#include <stdexcept>
#include <string>

namespace esvio::io {

enum class H5Compression { kNone, kGzip, kBlosc };

/// "none" | "gzip" | "blosc" (the tools' --compression); throws std::invalid_argument naming
/// `what` (e.g. "--compression") for anything else.
inline H5Compression parseH5Compression(const std::string& s, const std::string& what) {
  if (s == "none") return H5Compression::kNone;
  if (s == "gzip") return H5Compression::kGzip;
  if (s == "blosc") return H5Compression::kBlosc;
  throw std::invalid_argument(what + ": expected none, gzip or blosc, got '" + s + "'");
}

/// HDF5 filter id of Blosc, registered with the HDF Group.
inline constexpr int kBloscFilterId = 32001;

/// True if HDF5 can use the Blosc filter (after trying the default plugin folder, see above).
bool bloscAvailable();

}  // namespace esvio::io
