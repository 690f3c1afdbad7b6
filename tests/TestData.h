#pragma once
// Where tests find real data (../shared/data) and the built terracast binary.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

namespace terracast::test {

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
