#include "core/fileio.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <fstream>

#include "core/error.h"

namespace relight {

uint64_t fnv1a(const void* data, size_t size, uint64_t h) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

namespace {
// The temporaries being written, for the signal handler: fixed slots of plain characters (it
// may only use async-signal-safe calls: unlink, no allocation, no locks).
struct TempSlot {
  std::atomic<int> state{0};  // 0 free, 1 being filled or emptied, 2 holds a path
  char path[4096];
};
TempSlot g_temps[32];

// The slot now holding `tmp`, or -1 (no free slot, or a path too long: not removed on a signal).
int hold_temporary(const std::filesystem::path& tmp) {
  const std::string p = tmp.string();
  if (p.size() >= sizeof g_temps[0].path) return -1;
  for (int i = 0; i < static_cast<int>(std::size(g_temps)); ++i) {
    int expected = 0;
    if (!g_temps[i].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(g_temps[i].path, p.c_str(), p.size() + 1);
    g_temps[i].state.store(2);
    return i;
  }
  return -1;
}

void release_temporary(int slot) {
  if (slot >= 0) g_temps[slot].state.store(0);
}

extern "C" void remove_temporaries_and_reraise(int sig) {
  for (TempSlot& t : g_temps)
    if (t.state.load() == 2) unlink(t.path);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}
}  // namespace

void remove_temporaries_on_signals() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) {
    struct sigaction sa {};
    sa.sa_handler = remove_temporaries_and_reraise;
    sigemptyset(&sa.sa_mask);
    sigaction(sig, &sa, nullptr);
  }
}

void atomic_write(const std::filesystem::path& path,
                  const std::function<void(const std::filesystem::path& tmp)>& writer) {
  namespace fs = std::filesystem;
  fs::path dir = path.parent_path();
  if (!dir.empty() && !fs::exists(dir)) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) fail(dir.string(), "", "cannot create directory: " + ec.message());
  }
  fs::path tmp = dir / ("." + path.stem().string() + ".tmp" + std::to_string(getpid()) +
                        path.extension().string());
  const int slot = hold_temporary(tmp);
  try {
    writer(tmp);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) fail(path.string(), "", "cannot write: " + ec.message());
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    release_temporary(slot);
    throw;
  }
  release_temporary(slot);
}

void ByteReader::need(size_t n) {
  if (n > size_ - pos_) fail(file_, "", "file is truncated or corrupted (payload too short)");
}

namespace {
struct Header {
  char magic[8];
  uint32_t version;
  uint32_t reserved;
  uint64_t payload_size;
  uint64_t checksum;
};
static_assert(sizeof(Header) == 32);
}  // namespace

void write_container(const std::filesystem::path& path, const char magic[8], uint32_t version,
                     const std::vector<uint8_t>& payload) {
  Header h{};
  std::memcpy(h.magic, magic, 8);
  h.version = version;
  h.payload_size = payload.size();
  h.checksum = fnv1a(payload.data(), payload.size());
  atomic_write(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(reinterpret_cast<const char*>(&h), sizeof h);
    out.write(reinterpret_cast<const char*>(payload.data()),
              static_cast<std::streamsize>(payload.size()));
    out.close();
    if (!out) fail(path.string(), "", "write failed (disk full?)");
  });
}

std::vector<uint8_t> read_container(const std::filesystem::path& path, const char magic[8],
                                    uint32_t version) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "", "cannot open file");
  Header h{};
  in.read(reinterpret_cast<char*>(&h), sizeof h);
  if (in.gcount() != sizeof h) fail(path.string(), "", "file is truncated (no header)");
  if (std::memcmp(h.magic, magic, 8) != 0)
    fail(path.string(), "", "not a " + std::string(magic, strnlen(magic, 8)) + " file (bad magic)");
  if (h.version != version)
    fail(path.string(), "",
         "format version " + std::to_string(h.version) + " is not supported (this build reads " +
             std::to_string(version) + ")");
  std::error_code ec;
  uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec || file_size < sizeof h || h.payload_size != file_size - sizeof h)
    fail(path.string(), "", "file is truncated or corrupted (size does not match its header)");
  std::vector<uint8_t> payload(h.payload_size);
  in.read(reinterpret_cast<char*>(payload.data()), static_cast<std::streamsize>(h.payload_size));
  if (static_cast<uint64_t>(in.gcount()) != h.payload_size)
    fail(path.string(), "", "file is truncated");
  if (fnv1a(payload.data(), payload.size()) != h.checksum)
    fail(path.string(), "", "checksum mismatch: file is corrupted");
  return payload;
}

}  // namespace relight
