#pragma once
// Plain-data files between stages: magic, format version, payload checksum; written to a
// temporary beside the target and renamed, so a reader never sees a half-written file.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace relight {

// FNV-1a 64 over bytes; used for payload checksums and scene hashes.
uint64_t fnv1a(const void* data, size_t size, uint64_t h = 0xcbf29ce484222325ULL);

// Writes via a temporary in the same directory, then renames over `path`. The writer gets the
// temporary's path (with the same extension, so format-by-extension writers work). On any
// exception the temporary is removed and the exception propagates.
void atomic_write(const std::filesystem::path& path,
                  const std::function<void(const std::filesystem::path& tmp)>& writer);

// Makes SIGINT, SIGTERM, SIGHUP and SIGQUIT first remove the temporaries that atomic_write has
// open (a farm's kill or a ctrl-C leaves no stray ".name.tmpPID.ext" beside the outputs), then
// end the process by the signal as before (its exit status says which). Call once, early.
void remove_temporaries_on_signals();

// Growable byte buffer with typed append/read, for versioned binary files.
class ByteWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    put<uint64_t>(v.size());
    const auto* p = reinterpret_cast<const uint8_t*>(v.data());
    bytes_.insert(bytes_.end(), p, p + v.size() * sizeof(T));
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size, std::string file)
      : data_(data), size_(size), file_(std::move(file)) {}
  template <class T>
  T get() {
    T v;
    need(sizeof(T));
    std::memcpy(&v, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vector() {
    uint64_t n = get<uint64_t>();
    if (n > (size_ - pos_) / sizeof(T)) need(SIZE_MAX);
    std::vector<T> v(n);
    // (an empty vector's data() may be null, and memcpy from or to null is undefined even for
    // no bytes: UBSan stops there)
    if (n) std::memcpy(v.data(), data_ + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }
  bool at_end() const { return pos_ == size_; }

 private:
  void need(size_t n);
  const uint8_t* data_;
  size_t size_, pos_ = 0;
  std::string file_;
};

// Container: [magic 8 bytes][version u32][reserved u32][payload size u64][checksum u64][payload].
void write_container(const std::filesystem::path& path, const char magic[8], uint32_t version,
                     const std::vector<uint8_t>& payload);
// Returns the payload; throws Error naming the file on a wrong magic, a version other than
// `version`, a truncated file or a checksum mismatch.
std::vector<uint8_t> read_container(const std::filesystem::path& path, const char magic[8],
                                    uint32_t version);

}  // namespace relight
