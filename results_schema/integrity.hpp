// The integrity block of a results file (schema version 3 on; format in README.md
// "Integrity"): a 512-byte HDF5 user block at the front of the file holding the file's length
// and a CRC-32 of every byte after the block. It is written after the file is closed (sealing)
// and checked on the raw bytes before HDF5 opens the file, so a damaged file is reported as
// corrupt instead of reaching HDF5, which can crash on a damaged superblock or object header.
//
// CRC-32 is the ISO-HDLC / zlib polynomial (ITU-T V.42; Python's zlib.crc32). It detects every
// change confined to 32 consecutive bits (so every single-byte change) and any other random
// damage with probability 1 - 2^-32; it is no protection against deliberate tampering.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "results_schema/hdf5_handle.hpp"

namespace roverlab::results {

/// Size of the HDF5 user block that holds the integrity block [bytes] (H5Pset_userblock wants a
/// power of two >= 512; 512 holds the block's three text lines with room to spare).
inline constexpr std::size_t kIntegrityBlockBytes = 512;

/// First line of the integrity block (its format version is the last word).
inline constexpr std::string_view kIntegrityMagic = "roverlab.results integrity 1";

/// What the integrity check found out about a results file that is read.
enum class Integrity {
  /// The integrity block matched: the bytes are those its writer wrote when it closed the file.
  verified,
  /// Schema version 3 with an empty (all-zero) block: the writer did not close the file (it
  /// crashed, or the file is a copy taken after ResultsWriter::flush()). Not checked.
  unsealed,
  /// Schema version 1 or 2: written before files carried an integrity block. Not checked.
  unverified,
};

/// "verified", "unsealed" or "unverified".
std::string_view to_string(Integrity integrity);

/// A results file whose bytes are not those its writer wrote (its integrity block does not
/// match, or is damaged). Derives from Hdf5Error (operation "verify", the file as path), so
/// code that reports unreadable results files reports it too; what() names the file and says
/// it is corrupt.
class CorruptResultsError : public Hdf5Error {
 public:
  CorruptResultsError(std::string_view path, std::string_view reason);
};

/// The text of the integrity block for a file of `file_bytes` bytes whose bytes after the block
/// have CRC-32 `crc`: three lines, then NUL bytes up to kIntegrityBlockBytes.
std::string integrity_block_text(std::uint64_t file_bytes, std::uint32_t crc);

/// Writes the integrity block of the closed HDF5 file `path` (created with a user block of
/// kIntegrityBlockBytes): reads every byte after the block, then writes the block. Throws
/// Hdf5Error (operation "seal") naming the file and the system's reason on I/O failure, and for
/// a file whose HDF5 data does not start right after the block (nothing is written then). Tools
/// that edit a results file in place (which makes the old block fail) call it to seal it anew.
void seal_results_file(const std::filesystem::path& path);

/// Checks the raw bytes of `path` without HDF5. Returns verified for a file whose block matches,
/// unsealed for an all-zero block followed by an HDF5 signature at kIntegrityBlockBytes, and
/// unverified for a file that starts with the HDF5 signature (no user block: schema version 1
/// or 2) or has neither (not a results file; the caller's HDF5 checks name that). Throws
/// CorruptResultsError when the block is damaged or does not match the file, and Hdf5Error
/// when the file cannot be read.
Integrity check_results_file(const std::filesystem::path& path);

}  // namespace roverlab::results
