// The integrity block of a results file (see integrity.hpp; format in README.md "Integrity").
// CRC-32 from zlib (crc32_z: ISO-HDLC polynomial, as Python's zlib.crc32).
#include "results_schema/integrity.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

namespace roverlab::results {
namespace {

// The 8-byte signature that starts an HDF5 superblock (HDF5 File Format Specification §II.A).
constexpr std::string_view kHdf5Signature{"\x89HDF\r\n\x1a\n", 8};
// Bytes read at a time while computing the CRC: large enough for full-speed sequential reads,
// small enough to stay out of the way of the memory a merge or read holds.
constexpr std::size_t kReadBufferBytes = std::size_t{1} << 20;
// Prefix shared by every version of the block's first line: a file that starts with it has an
// integrity block (of this or a damaged version).
constexpr std::string_view kIntegrityPrefix = "roverlab.results integrity";

std::string system_error_text() { return std::strerror(errno); }

// Closes a POSIX file descriptor when it goes out of scope.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) noexcept : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const noexcept { return fd_; }
  // Closes now; false (errno set) if close fails.
  bool close() noexcept {
    const int fd = fd_;
    fd_ = -1;
    return ::close(fd) == 0;
  }

 private:
  int fd_;
};

// Reads up to `size` bytes at `offset`, retrying short reads; the count read (less at the end
// of the file), or -1 with errno set.
long long read_at(int fd, char* buffer, std::size_t size, std::uint64_t offset) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t got = ::pread(fd, buffer + done, size - done, static_cast<off_t>(offset + done));
    if (got < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    if (got == 0) break;
    done += static_cast<std::size_t>(got);
  }
  return static_cast<long long>(done);
}

// CRC-32 of the bytes [kIntegrityBlockBytes, file_bytes) of `fd`; false (errno set) on a read
// error or a file shorter than file_bytes.
bool crc_after_block(int fd, std::uint64_t file_bytes, std::uint32_t& crc) {
  std::vector<char> buffer(kReadBufferBytes);
  uLong value = crc32_z(0L, Z_NULL, 0);
  std::uint64_t offset = kIntegrityBlockBytes;
  while (offset < file_bytes) {
    const std::size_t want =
        static_cast<std::size_t>(std::min<std::uint64_t>(buffer.size(), file_bytes - offset));
    const long long got = read_at(fd, buffer.data(), want, offset);
    if (got < 0) return false;
    if (static_cast<std::size_t>(got) != want) {
      errno = EIO;
      return false;
    }
    value = crc32_z(value, reinterpret_cast<const Bytef*>(buffer.data()), want);
    offset += want;
  }
  crc = static_cast<std::uint32_t>(value);
  return true;
}

// Parses "<key> <value>\n" at `at` in `block`, advancing `at`; `hex` selects base 16.
template <class Number>
bool parse_field(std::string_view block, std::size_t& at, std::string_view key, int base,
                 Number& value) {
  const std::size_t end = block.find('\n', at);
  if (end == std::string_view::npos) return false;
  const std::string_view line = block.substr(at, end - at);
  if (line.size() <= key.size() + 1 || line.substr(0, key.size()) != key ||
      line[key.size()] != ' ') {
    return false;
  }
  const char* first = line.data() + key.size() + 1;
  const char* last = line.data() + line.size();
  const auto parsed = std::from_chars(first, last, value, base);
  if (parsed.ec != std::errc() || parsed.ptr != last) return false;
  at = end + 1;
  return true;
}

}  // namespace

std::string_view to_string(Integrity integrity) {
  switch (integrity) {
    case Integrity::verified: return "verified";
    case Integrity::unsealed: return "unsealed";
    case Integrity::unverified: return "unverified";
  }
  return "unknown";
}

CorruptResultsError::CorruptResultsError(std::string_view path, std::string_view reason)
    : Hdf5Error("verify", path,
                "the results file is corrupt: " + std::string(reason) +
                    " (it was damaged after roverlab wrote it: copy it again, or run the study "
                    "again)",
                std::string()) {}

std::string integrity_block_text(std::uint64_t file_bytes, std::uint32_t crc) {
  char crc_text[9];
  std::snprintf(crc_text, sizeof crc_text, "%08x", static_cast<unsigned>(crc));
  std::string block = std::string(kIntegrityMagic) + "\nbytes " + std::to_string(file_bytes) +
                      "\ncrc32 " + crc_text + "\n";
  block.resize(kIntegrityBlockBytes, '\0');
  return block;
}

void seal_results_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  auto fail = [&](const char* what) {
    throw Hdf5Error("seal", name, std::string(what) + ": " + system_error_text(), std::string());
  };
  FileDescriptor fd(::open(path.c_str(), O_RDWR | O_CLOEXEC));
  if (fd.get() < 0) fail("cannot open the file to write its integrity block");
  struct stat status {};
  if (::fstat(fd.get(), &status) != 0) fail("cannot read the file's size");
  const auto file_bytes = static_cast<std::uint64_t>(status.st_size);
  if (file_bytes < kIntegrityBlockBytes) {
    errno = EINVAL;
    fail("the file is shorter than its integrity block");
  }
  // Only a user block may be overwritten: the HDF5 data must start right after it.
  char signature[kHdf5Signature.size()];
  const long long got =
      read_at(fd.get(), signature, sizeof signature, kIntegrityBlockBytes);
  if (got < 0) fail("cannot read the file back");
  if (std::string_view(signature, static_cast<std::size_t>(got)) != kHdf5Signature) {
    throw Hdf5Error("seal", name,
                    "the file has no " + std::to_string(kIntegrityBlockBytes) +
                        "-byte HDF5 user block to hold its integrity block",
                    std::string());
  }
  std::uint32_t crc = 0;
  if (!crc_after_block(fd.get(), file_bytes, crc)) fail("cannot read the file back");
  const std::string block = integrity_block_text(file_bytes, crc);
  std::size_t written = 0;
  while (written < block.size()) {
    const ssize_t put = ::pwrite(fd.get(), block.data() + written, block.size() - written,
                                 static_cast<off_t>(written));
    if (put < 0) {
      if (errno == EINTR) continue;
      fail("cannot write the integrity block");
    }
    written += static_cast<std::size_t>(put);
  }
  if (!fd.close()) fail("cannot write the integrity block");
}

Integrity check_results_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  FileDescriptor fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    throw Hdf5Error("verify", name, "cannot open the file: " + system_error_text(), std::string());
  }
  struct stat status {};
  if (::fstat(fd.get(), &status) != 0) {
    throw Hdf5Error("verify", name, "cannot read the file's size: " + system_error_text(),
                    std::string());
  }
  const auto file_bytes = static_cast<std::uint64_t>(status.st_size);
  std::string head(kIntegrityBlockBytes + kHdf5Signature.size(), '\0');
  const long long got = read_at(fd.get(), head.data(), head.size(), 0);
  if (got < 0) {
    throw Hdf5Error("verify", name, "cannot read the file: " + system_error_text(),
                    std::string());
  }
  head.resize(static_cast<std::size_t>(got));
  const std::string_view bytes = head;

  if (bytes.substr(0, kHdf5Signature.size()) == kHdf5Signature) return Integrity::unverified;
  const bool hdf5_after_block =
      bytes.size() >= kIntegrityBlockBytes + kHdf5Signature.size() &&
      bytes.substr(kIntegrityBlockBytes, kHdf5Signature.size()) == kHdf5Signature;
  const bool has_block = bytes.substr(0, kIntegrityPrefix.size()) == kIntegrityPrefix;
  if (!has_block) {
    if (!hdf5_after_block) return Integrity::unverified;  // not a results file: HDF5 says so
    if (bytes.substr(0, kIntegrityBlockBytes).find_first_not_of('\0') == std::string_view::npos) {
      return Integrity::unsealed;
    }
    throw CorruptResultsError(name, "its integrity block (the first " +
                                        std::to_string(kIntegrityBlockBytes) +
                                        " bytes) is damaged");
  }

  // The block: the magic line, the length, the CRC, NUL padding; exactly what the writer wrote.
  const std::string_view block = bytes.substr(0, std::min(bytes.size(), kIntegrityBlockBytes));
  std::size_t at = kIntegrityMagic.size() + 1;
  std::uint64_t recorded_bytes = 0;
  std::uint32_t recorded_crc = 0;
  if (block.size() < kIntegrityBlockBytes ||
      block.substr(0, at) != std::string(kIntegrityMagic) + "\n" ||
      !parse_field(block, at, "bytes", 10, recorded_bytes) ||
      !parse_field(block, at, "crc32", 16, recorded_crc) ||
      block != integrity_block_text(recorded_bytes, recorded_crc)) {
    throw CorruptResultsError(name, "its integrity block (the first " +
                                        std::to_string(kIntegrityBlockBytes) +
                                        " bytes) is damaged");
  }
  if (recorded_bytes != file_bytes) {
    throw CorruptResultsError(name, "it has " + std::to_string(file_bytes) +
                                        " bytes, its integrity block records " +
                                        std::to_string(recorded_bytes));
  }
  std::uint32_t crc = 0;
  if (!crc_after_block(fd.get(), file_bytes, crc)) {
    throw Hdf5Error("verify", name, "cannot read the file: " + system_error_text(),
                    std::string());
  }
  if (crc != recorded_crc) {
    char text[64];
    std::snprintf(text, sizeof text, "CRC-32 %08x, its integrity block records %08x",
                  static_cast<unsigned>(crc), static_cast<unsigned>(recorded_crc));
    throw CorruptResultsError(name, std::string("its bytes have ") + text);
  }
  return Integrity::verified;
}

}  // namespace roverlab::results
