#pragma once
// The tests' one way to read a file whole (what a command wrote, a cache's bytes):
// no limits, no checks; an absent file reads as empty.

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace terracast::test {

/// The file's bytes as text; empty when it cannot be opened.
inline std::string fileText(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The file's bytes; empty when it cannot be opened.
inline std::vector<unsigned char> fileBytes(const std::filesystem::path& path) {
    const std::string text = fileText(path);
    return {text.begin(), text.end()};
}

}  // namespace terracast::test
