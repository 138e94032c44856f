#include "core/error.h"

namespace relight {

std::string where(const std::string& file, const std::string& key, const std::string& message) {
  std::string s;
  if (!file.empty()) s += file + ": ";
  if (!key.empty()) s += key + ": ";
  return s + message;
}

void fail(const std::string& file, const std::string& key, const std::string& message) {
  throw Error(where(file, key, message));
}

}  // namespace relight
