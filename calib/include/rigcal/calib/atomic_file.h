#pragma once
// Writing files so that readers see the old content or the new, never half of either.

#include <string>
#include <string_view>

namespace rigcal {

// kDurable survives a power cut once the call returns (results, sessions); kAtomicOnly still never
// shows a half-written file but may lose the newest write in a crash: for caches, whose entries
// are recomputed when missing, where two fsyncs per entry serialised the parallel detection.
enum class Durability { kDurable, kAtomicOnly };

// Writes to "<path>.tmp-<pid>-<n>" (unique per call, so concurrent writers of one path never
// collide), fsyncs it (kDurable), renames it over path and fsyncs the directory (kDurable).
// Throws std::system_error naming the path on any failure (disk full included); on failure the
// temporary is removed and path is untouched.
void write_file_atomically(const std::string& path, std::string_view content,
                           Durability durability = Durability::kDurable);

// fsync of a directory, so that a rename in it survives a power cut.
void fsync_directory(const std::string& dir);

std::string read_file(const std::string& path);  // throws std::system_error naming the path

}  // namespace rigcal
