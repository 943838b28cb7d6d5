#pragma once
// Shared by the reader tests: the one-line error contract of every reader.
#include <gtest/gtest.h>

#include <string>

#include "estimator/io/input_error.h"

namespace esvio::io {

/// Runs f, which must throw InputError "<file>:<line>: ...<what>..." (line 0: "<file>: ..."),
/// all on one line, and InputError::file() must be exactly `file` (unless !check_file).
template <class F>
void expectInputError(F&& f, const std::string& file, int line, const std::string& what,
                      bool check_file = true) {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected '" << what << "'";
  } catch (const InputError& e) {
    const std::string m = e.what();
    const std::string where = line > 0 ? file + ":" + std::to_string(line) + ":" : file + ":";
    EXPECT_NE(m.find(where), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    if (check_file) {
      EXPECT_EQ(e.file(), file);
    }
  }
}

}  // namespace esvio::io
