#pragma once
// Shared by the case-file suites: parse a document and check the error it gives.
#include <gtest/gtest.h>

#include <string>

#include "core/cases/case_file.hpp"

namespace ff::cases::testing {

// The error message of parsing `doc`, or "" if it parsed.
inline std::string error_of(const json& doc) {
  try {
    parse_case(doc);
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

// The document is refused with a message that starts with `path` and contains `words`.
inline void expect_error(const json& doc, const std::string& path, const std::string& words) {
  const std::string message = error_of(doc);
  ASSERT_FALSE(message.empty()) << "accepted bad input, expected an error at " << path;
  EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
  EXPECT_NE(message.find(words), std::string::npos) << message;
}

}  // namespace ff::cases::testing
