#include "estimator/io/imu_csv.h"

#include <cmath>
#include <stdexcept>

#include "estimator/io/text_parse.h"

namespace esvio::io {
namespace {

const std::vector<const char*> kNames = {"t", "wx", "wy", "wz", "ax", "ay", "az"};

// "t [s]" -> "t", "# t" -> "t".
std::string_view headerName(std::string_view f) {
  f = trim(f);
  if (!f.empty() && f.front() == '#') f = trim(f.substr(1));
  const std::size_t unit = f.find_first_of("[(");
  if (unit != std::string_view::npos) f = trim(f.substr(0, unit));
  return f;
}

}  // namespace

ImuCsvReader::ImuCsvReader(const std::string& path) : reader_(std::make_unique<LineReader>(path)) {
  std::string_view line;
  if (!reader_->next(&line)) reader_->fail("empty file: expected header 't,wx,wy,wz,ax,ay,az'");
  std::vector<std::string_view> f;
  splitFields(line, ',', &f);
  double dummy = 0.0;
  if (!f.empty() && parseDouble(f[0], &dummy))
    reader_->fail("missing header line 't,wx,wy,wz,ax,ay,az' (first line is data)");
  if (f.size() != kNames.size()) {
    reader_->fail("header has " + std::to_string(f.size()) +
                  " columns, expected 7: 't,wx,wy,wz,ax,ay,az'");
  }
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (headerName(f[i]) != kNames[i]) {
      reader_->fail("header column " + std::to_string(i + 1) + " is '" + std::string(f[i]) +
                    "', expected '" + kNames[i] + "'");
    }
  }
}

ImuCsvReader::~ImuCsvReader() = default;
ImuCsvReader::ImuCsvReader(ImuCsvReader&&) noexcept = default;
ImuCsvReader& ImuCsvReader::operator=(ImuCsvReader&&) noexcept = default;

const std::string& ImuCsvReader::path() const { return reader_->path(); }

bool ImuCsvReader::fill() {
  if (have_pending_) return true;
  std::string_view line;
  std::vector<std::string_view>& f = fields_;
  while (reader_->next(&line)) {
    if (isBlankOrComment(line)) continue;
    splitFields(line, ',', &f);
    expectFieldCount(*reader_, f, kNames);
    double v[7];
    for (int i = 0; i < 7; ++i) v[i] = fieldDouble(*reader_, f, i, kNames[i]);
    if (have_prev_ && !(v[0] > prev_t_)) {
      reader_->fail("t = " + std::string(f[0]) + " is not after the previous sample (" +
                    formatDouble(prev_t_) + " s)");
    }
    prev_t_ = v[0];
    have_prev_ = true;
    pending_.t = v[0];
    pending_.w = core::Vec3(v[1], v[2], v[3]);
    pending_.a = core::Vec3(v[4], v[5], v[6]);
    have_pending_ = true;
    return true;
  }
  return false;
}

bool ImuCsvReader::next(core::ImuSample* sample) {
  if (!fill()) return false;
  *sample = pending_;
  have_pending_ = false;
  return true;
}

std::size_t ImuCsvReader::next(double t_end, std::vector<core::ImuSample>* batch) {
  batch->clear();
  while (fill() && pending_.t <= t_end) {
    batch->push_back(pending_);
    have_pending_ = false;
  }
  return batch->size();
}

bool ImuCsvReader::peekTime(double* t) {
  if (!fill()) return false;
  *t = pending_.t;
  return true;
}

ImuCsvWriter::ImuCsvWriter(const std::string& path)
    : out_(std::make_unique<AtomicTextWriter>(path)) {
  out_->write("t,wx,wy,wz,ax,ay,az\n");
}

ImuCsvWriter::~ImuCsvWriter() = default;  // AtomicTextWriter discards an uncommitted file

void ImuCsvWriter::write(const core::ImuSample& s) {
  if (!out_) throw std::logic_error("ImuCsvWriter: write after close");
  if (!std::isfinite(s.t) || !s.w.allFinite() || !s.a.allFinite())
    throw std::invalid_argument(out_->path() + ": IMU sample at t = " + formatDouble(s.t) +
                                " is not finite");
  if (have_prev_ && !(s.t > prev_t_))
    throw std::invalid_argument(out_->path() + ": IMU sample t = " + formatDouble(s.t) +
                                " is not after the previous one");
  have_prev_ = true;
  prev_t_ = s.t;
  line_.clear();
  appendDouble(&line_, s.t);
  for (double v : {s.w.x(), s.w.y(), s.w.z(), s.a.x(), s.a.y(), s.a.z()}) {
    line_ += ',';
    appendDouble(&line_, v);
  }
  line_ += '\n';
  out_->write(line_);
}

void ImuCsvWriter::write(const std::vector<core::ImuSample>& samples) {
  for (const auto& s : samples) write(s);
}

void ImuCsvWriter::close() {
  if (!out_) return;
  out_->commit();
  out_.reset();
}

void writeImuCsv(const std::string& path, const std::vector<core::ImuSample>& samples) {
  ImuCsvWriter w(path);
  w.write(samples);
  w.close();
}

}  // namespace esvio::io
