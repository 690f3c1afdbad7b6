#pragma once

#include <chrono>
#include <string>

namespace terracast::io {

/// A one-line progress bar on stderr, drawn only when stderr is a terminal and the
/// work has already taken more than `delaySeconds` (quick opens stay silent).
/// GDAL operations can report into it through `gdalCallback` (a GDALProgressFunc).
class Progress {
  public:
    Progress(std::string label, bool enabled, double delaySeconds = 1.0);
    ~Progress();  ///< ends the line if a bar was drawn
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    /// Reports `fraction` in [0, 1] of the work done.
    void update(double fraction);
    /// GDALProgressFunc-compatible: `data` is a Progress*. Always continues (returns 1).
    static int gdalCallback(double fraction, const char* message, void* data);

  private:
    std::string _label;
    bool _enabled;
    double _delaySeconds;
    bool _drawn = false;
    int _lastPercent = -1;
    std::chrono::steady_clock::time_point _start;
};

}  // namespace terracast::io
