// libFuzzer target: camera path JSON (io::readCameraPath) and the --camera number
// list parser. Every input must parse or fail with a message (the path) or a
// UserError (the numbers); nothing else may escape.

#include <cstdint>
#include <string>

#include <terracast/io/CameraFile.h>

#include "../app/Options.h"
#include "FuzzSupport.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using terracast::app::UserError;
    const std::string path = terracast::fuzz::inputFile(data, size, ".json");
    const auto specs = terracast::io::readCameraPath(path, 45.0);
    if (specs && specs->empty()) __builtin_trap();          // documented: an empty list is an error
    if (!specs && specs.error().empty()) __builtin_trap();  // a failure says why
    try {
        (void)terracast::app::parseNumbers(std::string(reinterpret_cast<const char*>(data), size),
                                           "--camera");
    } catch (const UserError&) {
    }
    return 0;
}
