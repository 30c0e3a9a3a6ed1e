#pragma once
// A scratch directory for one test, unique per instance (tests run in parallel under ctest -j),
// removed with everything in it when the test ends.

#include <filesystem>
#include <random>
#include <string>
#include <system_error>

namespace rigcal::test {

class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag) {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("rigcal-" + tag + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  std::filesystem::path path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace rigcal::test
