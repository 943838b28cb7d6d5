#include "estimator/io/dsec_labels.h"

#include <memory>
#include <stdexcept>

#include "estimator/io/h5_internal.h"

namespace esvio::io {

using namespace h5;  // the private HDF5 plumbing of h5_internal.h

std::string DsecLabelWriter::Options::validate() const {
  return compressionError(compression, level, chunk_size);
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
  if (const std::string e = options.validate(); !e.empty())
    throw std::invalid_argument("DsecLabelWriter::Options." + e);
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
