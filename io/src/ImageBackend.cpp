#include "ImageBackend.h"

#include <mutex>

#include <dlfcn.h>

namespace terracast::io::detail {

Result<const ImageBackend*> imageBackend() {
    using R = Result<const ImageBackend*>;
    static std::once_flag once;
    static const ImageBackend* backend = nullptr;
    static std::string error;
    std::call_once(once, [] {
        const std::string what =
            std::string("cannot load terracast's image module ") + kImageBackendLibrary + " (";
        // Searched in the executable's RUNPATH; never closed: the backend's objects
        // live as long as the process.
        void* module = dlopen(kImageBackendLibrary, RTLD_NOW | RTLD_LOCAL);
        if (!module) {
            error = what + dlerror() + "); it belongs in ../lib from the terracast executable";
            return;
        }
        void* entry = dlsym(module, kImageBackendEntryName);
        if (!entry) {
            error = what + dlerror() + "); rebuild terracast";
            return;
        }
        backend = reinterpret_cast<ImageBackendEntry>(entry)(kImageBackendVersion);
        if (!backend) error = what + "from another terracast build); rebuild terracast";
    });
    return backend ? R(backend) : R::failure(error);
}

}  // namespace terracast::io::detail
