#pragma once
// Errors. Two kinds, as in Falcor:
//  - relight::Error: anything a user can cause (bad file, bad key, bad value). Thrown with a
//    message that says what and where; caught once in main, printed as one line, non-zero exit.
//  - RELIGHT_ASSERT: internal invariants, checked in debug builds, printing both sides.
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace relight {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// Formats "file: key: message" with empty parts omitted.
std::string where(const std::string& file, const std::string& key, const std::string& message);

// Throws Error(where(file, key, message)).
[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& message);

}  // namespace relight

#ifndef NDEBUG
#define RELIGHT_ASSERT(cond)                                                            \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: internal check failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                     \
    }                                                                                   \
  } while (0)
#else
#define RELIGHT_ASSERT(cond) ((void)0)
#endif
