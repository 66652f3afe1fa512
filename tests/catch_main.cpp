// The one Catch2 main shared by every test executable, and test::output_dir() (it needs Catch's
// running test case).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>

#include <cctype>
#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>
#include <system_error>

#include "common/test_output.hpp"

namespace diffeomap::test {

namespace {
/// DIFFEOMAP_TEST_OUTPUT_ROOT/EXECUTABLE/CASE for the test case `name`, not created.
std::filesystem::path case_folder(const std::string& name) {
  std::string folder;
  for (const char c : name) folder += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return std::filesystem::path(DIFFEOMAP_TEST_OUTPUT_ROOT) / (ec ? std::string("tests") : exe.filename().string()) /
         folder.substr(0, 120);
}

/// Gives every test case a choice cache of its own (mapcompiler/look.hpp; the tools it runs
/// inherit it): what one case compiles must not change what another one's decompose shows, nor
/// land in the user's home.
struct ChoiceCachePerCase : Catch::TestEventListenerBase {
  using TestEventListenerBase::TestEventListenerBase;
  void testCaseStarting(const Catch::TestCaseInfo& info) override {
    const std::filesystem::path cache = case_folder(info.name) / "choice-cache";
    std::error_code ignored;  // a run's cache starts empty, whatever an earlier run left
    std::filesystem::remove_all(cache, ignored);
    ::setenv("DIFFEOMAP_CACHE_DIR", cache.c_str(), 1);
  }
};
CATCH_REGISTER_LISTENER(ChoiceCachePerCase)
}  // namespace

const std::filesystem::path& output_dir() {
  static std::mutex mutex;
  static std::map<std::string, std::filesystem::path> folders;  // one per test case of this run
  const std::string name = Catch::getResultCapture().getCurrentTestName();
  if (name.empty()) throw std::logic_error("test::output_dir() outside a test case");
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = folders.find(name);
  if (it == folders.end()) {
    const std::filesystem::path dir = case_folder(name);
    std::filesystem::create_directories(dir);
    it = folders.emplace(name, dir).first;
  }
  return it->second;
}

}  // namespace diffeomap::test
