#pragma once
/// @file version.hpp
/// The project's version, and what a compiled map records of the compiler that wrote it.

namespace diffeomap {

/// The project's version, as CMakeLists.txt's project() names it (test_contract_limits checks
/// that the two agree).
inline constexpr char kVersion[] = "0.1.0";

/// DmapFile::generator of every map this version's compiler writes. A map cache keyed by it
/// (searchsim's, docs/cli.md) trusts a map of the same generator: a change of the compiler that
/// changes its maps must come with a new version.
inline constexpr char kCompilerGenerator[] = "diffeomap mapcompiler 0.1.0";

}  // namespace diffeomap
