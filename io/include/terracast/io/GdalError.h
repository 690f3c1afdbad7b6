#pragma once

#include <string>

namespace terracast::io {

/// Registers GDAL's drivers once (thread-safe); every io entry point calls it.
void ensureGdalRegistered();

/// The one boundary where GDAL's error reporting becomes terracast's: while alive,
/// GDAL errors and warnings on this thread are captured instead of printed.
/// Nestable (CPLPushErrorHandlerEx / CPLPopErrorHandler). Set TERRACAST_GDAL_DEBUG=1 to
/// also print every captured message to stderr.
class GdalErrorCapture {
  public:
    GdalErrorCapture();
    ~GdalErrorCapture();
    GdalErrorCapture(const GdalErrorCapture&) = delete;
    GdalErrorCapture& operator=(const GdalErrorCapture&) = delete;

    /// The last CE_Failure/CE_Fatal message (one line), or "" when there was none.
    const std::string& lastError() const { return _lastError; }
    /// " (GDAL: message)" when GDAL reported an error, else "": ready to append.
    std::string detail() const;
    void clear() { _lastError.clear(); }

    /// Records one message (called by the CPL handler).
    void record(int errClass, const char* message);

  private:
    std::string _lastError;
};

/// `text` with line breaks and tabs turned into spaces, trimmed: one line.
std::string oneLine(std::string text);

}  // namespace terracast::io
