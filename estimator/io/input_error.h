#pragma once
// Every reader reports bad input the same way: an InputError whose what() is one line naming the
// file and the place (line number, HDF5 dataset, YAML field), e.g.
//   "imu.csv:17: column 3 (wy) is not a number: 'abc'"
// Tools catch it, print it, and exit non-zero.
#include <stdexcept>
#include <string>

namespace esvio::io {

class InputError : public std::runtime_error {
 public:
  /// where: "line 17", "/events/t", "cam0.intrinsics"...; may be empty.
  InputError(const std::string& file, const std::string& where, const std::string& what)
      : std::runtime_error(format(file, where, what)), file_(file) {}
  const std::string& file() const { return file_; }

 private:
  static std::string format(const std::string& file, const std::string& where,
                            const std::string& what) {
    return where.empty() ? file + ": " + what : file + ":" + where + ": " + what;
  }
  std::string file_;
};

}  // namespace esvio::io
