#include <terracast/io/Progress.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace terracast::io {

Progress::Progress(std::string label, bool enabled, double delaySeconds)
    : _label(std::move(label)),
      _enabled(enabled && isatty(STDERR_FILENO)),
      _delaySeconds(delaySeconds),
      _start(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
    if (_drawn) std::fputc('\n', stderr);
}

void Progress::update(double fraction) {
    if (!_enabled) return;
    const int percent = int(std::clamp(fraction, 0.0, 1.0) * 100.0);
    if (percent == _lastPercent) return;
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - _start;
    if (!_drawn && elapsed.count() < _delaySeconds) return;
    _lastPercent = percent;
    _drawn = true;
    constexpr int kBarWidth = 40;
    const int filled = percent * kBarWidth / 100;
    std::fprintf(stderr, "\r%s [%s%s] %3d%%", _label.c_str(),
                 std::string(size_t(filled), '#').c_str(),
                 std::string(size_t(kBarWidth - filled), ' ').c_str(), percent);
    std::fflush(stderr);
}

int Progress::gdalCallback(double fraction, const char*, void* data) {
    if (data) static_cast<Progress*>(data)->update(fraction);
    return 1;
}

}  // namespace terracast::io
