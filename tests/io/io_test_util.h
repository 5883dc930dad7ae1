// Small helpers shared by the io tests: write a text file, and check that a Status names the
// file and the problem.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "host/core/status.h"

namespace facexfer::testing {

inline std::filesystem::path write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  return path;
}

// The error message contains every one of `parts` (file name, line, problem).
inline ::testing::AssertionResult error_mentions(const Status& s, std::initializer_list<std::string> parts) {
  if (s.ok()) return ::testing::AssertionFailure() << "expected an error, got ok";
  for (const auto& p : parts)
    if (s.message().find(p) == std::string::npos)
      return ::testing::AssertionFailure() << "the message does not mention '" << p << "': " << s.message();
  return ::testing::AssertionSuccess() << s.message();
}

}  // namespace facexfer::testing
