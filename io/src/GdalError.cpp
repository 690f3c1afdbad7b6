#include <terracast/io/GdalError.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>

#include <cpl_error.h>
#include <gdal.h>

namespace terracast::io {

void ensureGdalRegistered() {
    static std::once_flag once;
    std::call_once(once, [] { GDALAllRegister(); });
}

namespace {
void CPL_STDCALL captureHandler(CPLErr errClass, CPLErrorNum, const char* message) {
    if (auto* capture = static_cast<GdalErrorCapture*>(CPLGetErrorHandlerUserData()))
        capture->record(int(errClass), message);
}
}  // namespace

GdalErrorCapture::GdalErrorCapture() {
    CPLPushErrorHandlerEx(captureHandler, this);
    CPLErrorReset();
}

GdalErrorCapture::~GdalErrorCapture() { CPLPopErrorHandler(); }

void GdalErrorCapture::record(int errClass, const char* message) {
    if (std::getenv("TERRACAST_GDAL_DEBUG"))
        std::fprintf(stderr, "[gdal %d] %s\n", errClass, message);
    if (errClass >= int(CE_Failure) && message) _lastError = oneLine(message);
}

std::string GdalErrorCapture::detail() const {
    return _lastError.empty() ? std::string() : " (GDAL: " + _lastError + ")";
}

std::string oneLine(std::string text) {
    for (char& c : text)
        if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    const auto first = text.find_first_not_of(' ');
    if (first == std::string::npos) return {};
    const auto last = text.find_last_not_of(' ');
    return text.substr(first, last - first + 1);
}

}  // namespace terracast::io
