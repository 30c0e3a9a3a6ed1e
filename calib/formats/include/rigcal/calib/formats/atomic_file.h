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

// Writes and fsyncs path in place, without a rename: for the files of a directory that becomes
// visible as a whole by rename_or_throw or replace_directory (a session's set, the report).
// Throws std::system_error naming the path.
void write_file_synced(const std::string& path, std::string_view content);

// fsync of a directory, so that a rename in it survives a power cut.
void fsync_directory(const std::string& dir);

// rename(2) from over to; throws std::system_error "<what> <to>" on failure. Durability is the
// caller's: fsync the directories concerned when it must survive a power cut.
void rename_or_throw(const std::string& from, const std::string& to, const std::string& what);

// Swaps the finished directory staged in for final_dir: the old final_dir (if any) stays whole
// until staged is complete and in place, then is removed; the parent is fsynced.
void replace_directory(const std::string& staged, const std::string& final_dir);

std::string read_file(const std::string& path);  // throws std::system_error naming the path

}  // namespace rigcal
