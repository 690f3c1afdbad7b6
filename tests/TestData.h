#pragma once
// Where tests find real data (../shared/data) and the built terracast binary.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

namespace terracast::test {

/// Exit code of the test binary when a case skipped for missing data (ctest's
/// SKIP_RETURN_CODE: the case is listed as "Skipped", never as "Passed").
inline constexpr int kSkipExitCode = 77;

/// How many real-data files this run asked for and did not find.
inline int& skippedDataCount() {
    static int count = 0;
    return count;
}

/// ../shared/data beside the checkout (TERRACAST_SHARED_DATA overrides), or empty.
inline std::filesystem::path sharedData() {
    if (const char* env = std::getenv("TERRACAST_SHARED_DATA"))
        if (std::filesystem::is_directory(env)) return env;
    const auto p = std::filesystem::path(TERRACAST_SOURCE_DIR) / ".." / "shared" / "data";
    return std::filesystem::is_directory(p) ? p : std::filesystem::path();
}

/// Path of a file under ../shared/data, or empty after a loud SKIPPED warning.
inline std::string dataFile(const std::string& relative) {
    const auto root = sharedData();
    if (root.empty() || !std::filesystem::exists(root / relative)) {
        ++skippedDataCount();
        WARN("SKIPPED: real data file ../shared/data/" << relative << " is absent");
        std::fprintf(stderr, "SKIPPED: real data file ../shared/data/%s is absent\n",
                     relative.c_str());
        return {};
    }
    return (root / relative).string();
}

inline std::string sourceDir() { return TERRACAST_SOURCE_DIR; }
inline std::string terracastBinary() { return TERRACAST_BINARY; }

}  // namespace terracast::test
