#include "estimator/io/text_parse.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "estimator/io/input_error.h"

namespace esvio::io {

LineReader::LineReader(const std::string& path) : path_(path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, "", "is a directory, expected a file");
  in_.open(path, std::ios::in | std::ios::binary);
  if (!in_) throw InputError(path, "", std::string("cannot open: ") + std::strerror(errno));
}

bool LineReader::next(std::string_view* line) {
  if (!std::getline(in_, buf_)) {
    if (in_.bad()) fail("read error");
    return false;
  }
  ++line_no_;
  std::string_view v(buf_);
  if (!v.empty() && v.back() == '\r') v.remove_suffix(1);
  *line = v;
  return true;
}

void LineReader::fail(const std::string& what) const {
  throw InputError(path_, std::to_string(line_no_), what);
}

std::string lastDataLine(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  const std::streamoff n = std::min<std::streamoff>(size, 64 * 1024);
  std::string tail(static_cast<std::size_t>(n), '\0');
  in.seekg(size - n);
  if (!in.read(tail.data(), n)) return "";
  std::string_view rest(tail);
  // When the window starts inside the file (n < size), its first line may be cut: never the
  // answer. begin_min is where the first whole line starts.
  std::size_t begin_min = 0;
  if (n < size) {
    const std::size_t nl = rest.find('\n');
    if (nl == std::string_view::npos) return "";
    begin_min = nl + 1;
  }
  while (!rest.empty()) {
    const std::size_t nl = rest.rfind('\n', rest.size() - 1);
    const std::size_t begin = nl == std::string_view::npos ? 0 : nl + 1;
    if (begin < begin_min) return "";
    const std::string_view line = rest.substr(begin);
    if (!isBlankOrComment(line)) return std::string(trim(line));
    if (nl == std::string_view::npos) break;
    rest = rest.substr(0, nl);
  }
  return "";
}

std::string_view trim(std::string_view s) {
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

bool isBlankOrComment(std::string_view line) {
  const std::string_view t = trim(line);
  return t.empty() || t.front() == '#';
}

void splitFields(std::string_view line, char sep, std::vector<std::string_view>* out) {
  out->clear();
  if (sep == ' ') {
    std::size_t i = 0;
    const std::size_t n = line.size();
    while (i < n) {
      while (i < n && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i >= n) break;
      std::size_t j = i;
      while (j < n && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
      out->push_back(line.substr(i, j - i));
      i = j;
    }
    return;
  }
  std::size_t start = 0;
  while (true) {
    const std::size_t pos = line.find(sep, start);
    if (pos == std::string_view::npos) {
      out->push_back(trim(line.substr(start)));
      return;
    }
    out->push_back(trim(line.substr(start, pos - start)));
    start = pos + 1;
  }
}

bool parseDouble(std::string_view tok, double* out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const char* end = tok.data() + tok.size();
  const auto r = std::from_chars(tok.data(), end, *out, std::chars_format::general);
  // ERANGE: from_chars leaves *out untouched; treat under/overflow as not a (finite) number.
  return r.ec == std::errc() && r.ptr == end;
}

bool parseInt64(std::string_view tok, int64_t* out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const char* end = tok.data() + tok.size();
  const auto r = std::from_chars(tok.data(), end, *out);
  return r.ec == std::errc() && r.ptr == end;
}

void expectFieldCount(const LineReader& r, const std::vector<std::string_view>& fields,
                      const std::vector<const char*>& names) {
  const std::size_t n = names.size();
  if (fields.size() < n) {
    r.fail("column " + std::to_string(fields.size() + 1) + " (" + names[fields.size()] +
           ") missing: expected " + std::to_string(n) + " columns, found " +
           std::to_string(fields.size()));
  }
  if (fields.size() > n) {
    r.fail("trailing garbage after column " + std::to_string(n) + " (" + names[n - 1] + "): '" +
           std::string(fields[n]) + "'");
  }
}

double fieldDouble(const LineReader& r, const std::vector<std::string_view>& fields,
                   std::size_t i, const char* name) {
  double v = 0.0;
  const bool number = parseDouble(fields[i], &v);
  if (number && std::isfinite(v)) return v;  // the message is built only on failure
  r.fail("column " + std::to_string(i + 1) + " (" + name + ") " +
         (number ? "is not finite: '" : "is not a number: '") + std::string(fields[i]) + "'");
}

int64_t fieldInt(const LineReader& r, const std::vector<std::string_view>& fields, std::size_t i,
                 const char* name) {
  int64_t v = 0;
  if (!parseInt64(fields[i], &v)) {
    r.fail("column " + std::to_string(i + 1) + " (" + name + ") is not an integer: '" +
           std::string(fields[i]) + "'");
  }
  return v;
}

void appendDouble(std::string* s, double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), x);  // shortest round-trip form
  s->append(buf, r.ptr);
}

std::string formatDouble(double x) {
  std::string s;
  appendDouble(&s, x);
  return s;
}

AtomicTextWriter::AtomicTextWriter(const std::string& path)
    : path_(path), tmp_(path + ".tmp." + std::to_string(::getpid())) {
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) {
    throw std::runtime_error(path_ + ": cannot create temporary file '" + tmp_ +
                             "': " + std::strerror(errno));
  }
}

AtomicTextWriter::~AtomicTextWriter() { discard(); }

void AtomicTextWriter::discard() noexcept {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
    std::remove(tmp_.c_str());
  }
}

void AtomicTextWriter::write(std::string_view text) {
  if (!file_) throw std::logic_error(path_ + ": write after commit");
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) {
    const std::string err = std::strerror(errno);
    discard();
    throw std::runtime_error(path_ + ": write failed: " + err);
  }
}

void AtomicTextWriter::commit() {
  if (!file_) throw std::logic_error(path_ + ": commit twice");
  const bool ok = std::fflush(file_) == 0 && ::fsync(::fileno(file_)) == 0;
  const std::string err = ok ? "" : std::strerror(errno);
  if (std::fclose(file_) != 0 || !ok) {
    file_ = nullptr;
    std::remove(tmp_.c_str());
    throw std::runtime_error(path_ + ": write failed: " + err);
  }
  file_ = nullptr;
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const std::string e = std::strerror(errno);
    std::remove(tmp_.c_str());
    throw std::runtime_error(path_ + ": cannot rename '" + tmp_ + "' over it: " + e);
  }
  done_ = true;
}

void writeTextFileAtomically(const std::string& path, std::string_view text) {
  AtomicTextWriter w(path);
  w.write(text);
  w.commit();
}

}  // namespace esvio::io
