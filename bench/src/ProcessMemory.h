#pragma once
// This process's memory, for the bench's table (Linux /proc).

#include <algorithm>
#include <string>

#include <terracast/io/InputFile.h>

namespace terracast::bench::detail {

/// The number after `key` on its line of `text` (a /proc file: "VmRSS:  1234 kB"), or 0.
inline double procField(const std::string& text, const std::string& key) {
    for (std::size_t at = 0; at < text.size();) {
        const std::size_t end = std::min(text.find('\n', at), text.size());
        if (text.compare(at, key.size(), key) == 0)
            return std::stod(text.substr(at + key.size(), end - at - key.size()));
        at = end + 1;
    }
    return 0;
}

inline std::string procFile(const std::string& path) {
    auto text = io::readTextInput(path, "a /proc file");
    return text ? std::move(text).value() : std::string();
}

/// Resident and peak memory of this process in MiB (/proc/self/status).
struct MemoryUse {
    double residentMiB = 0;
    double peakMiB = 0;
};
inline MemoryUse processMemory() {
    const std::string status = procFile("/proc/self/status");
    return {procField(status, "VmRSS:") / 1024.0, procField(status, "VmHWM:") / 1024.0};
}

/// Physical memory in GiB (/proc/meminfo).
inline double physicalMemoryGiB() {
    return procField(procFile("/proc/meminfo"), "MemTotal:") / (1024.0 * 1024.0);
}

}  // namespace terracast::bench::detail
