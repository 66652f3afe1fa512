#pragma once
/// @file test_output.hpp
/// The output folder of the running test case, for every test that writes files.

#include <filesystem>
#include <string>

namespace diffeomap::test {

/// DIFFEOMAP_TEST_OUTPUT_ROOT/EXECUTABLE/TEST-CASE (the test case's name with every character
/// but letters, digits, '-' and '_' as '_'), created on first use. CTest runs every test case as a
/// process of its own, several at once: a folder per test case keeps one case's files, and its
/// half-written .tmp files, out of another's listings (issue 32: a render test found another
/// test's .tmp file in a shared folder). Call it inside a test case: before one runs there is no
/// test case to name, and it throws std::logic_error.
const std::filesystem::path& output_dir();

/// output_dir() / name, as a string.
inline std::string output_path(const std::string& name) { return (output_dir() / name).string(); }

}  // namespace diffeomap::test
