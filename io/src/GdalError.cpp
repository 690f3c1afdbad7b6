#include <terracast/io/GdalError.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>

#include <sys/resource.h>

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>

namespace terracast::io {

void ensureGdalRegistered() {
    static std::once_flag once;
    std::call_once(once, [] {
        // Mosaics name their sources and GDAL opens them through its dataset pool
        // (default 100 open at once): keep the pool well inside `ulimit -n`.
        if (!CPLGetConfigOption("GDAL_MAX_DATASET_POOL_SIZE", nullptr)) {
            rlimit files{};
            if (::getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur != RLIM_INFINITY &&
                files.rlim_cur < 512) {
                const auto pool = std::max<rlim_t>(8, files.rlim_cur / 4);
                CPLSetConfigOption("GDAL_MAX_DATASET_POOL_SIZE", std::to_string(pool).c_str());
            }
        }
        GDALAllRegister();
    });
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
