#pragma once
// imu.csv of the dataset directory: a header line "t,wx,wy,wz,ax,ay,az" then one sample per line,
// t [s], angular velocity w [rad/s] and specific force a [m/s^2], both in the IMU frame I
// (core::ImuSample). Streamed in both directions: recordings hold millions of samples.
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/core/imu.h"

namespace esvio::io {

class LineReader;
class AtomicTextWriter;

/// Streaming reader. The header must name the seven columns in order; each may carry a unit
/// ("t [s]") or a leading '#'. Throws InputError "path:LINE: what" for missing columns, trailing
/// garbage, non-numbers, NaN/inf, non-increasing t. A last line without an end of line is read
/// (text_parse.h).
class ImuCsvReader {
 public:
  explicit ImuCsvReader(const std::string& path);
  ~ImuCsvReader();
  ImuCsvReader(ImuCsvReader&&) noexcept;
  ImuCsvReader& operator=(ImuCsvReader&&) noexcept;

  /// Next sample; false at the end of the file.
  bool next(core::ImuSample* sample);
  /// Replaces *batch with every remaining sample with t <= t_end (the first later sample stays
  /// queued for the next call). Returns batch->size().
  std::size_t next(double t_end, std::vector<core::ImuSample>* batch);
  /// Time of the next sample without consuming it; false at the end of the file.
  bool peekTime(double* t);

  const std::string& path() const;

 private:
  bool fill();  // reads one sample into pending_ if none is queued
  std::unique_ptr<LineReader> reader_;
  core::ImuSample pending_;
  bool have_pending_ = false;
  bool have_prev_ = false;
  double prev_t_ = 0.0;
  std::vector<std::string_view> fields_;  // reused: no allocation per line
};

/// Streaming writer: header then one line per sample with every number in its shortest exact
/// form. Atomic: the file appears at path only on close(); destroying an unclosed writer (an
/// exception unwinding) removes the partial temporary. write() throws std::invalid_argument for
/// non-finite values or non-increasing t (which the reader would reject).
class ImuCsvWriter {
 public:
  explicit ImuCsvWriter(const std::string& path);
  ~ImuCsvWriter();
  ImuCsvWriter(const ImuCsvWriter&) = delete;
  ImuCsvWriter& operator=(const ImuCsvWriter&) = delete;

  void write(const core::ImuSample& s);
  void write(const std::vector<core::ImuSample>& samples);
  void close();

 private:
  std::unique_ptr<AtomicTextWriter> out_;
  std::string line_;
  bool have_prev_ = false;
  double prev_t_ = 0.0;
};

/// Writes all samples in one call (ImuCsvWriter + close()).
void writeImuCsv(const std::string& path, const std::vector<core::ImuSample>& samples);

}  // namespace esvio::io
