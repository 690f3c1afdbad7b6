// libFuzzer target: camera path JSON (readCameraPath) and the --camera number list
// parser. Every input must parse or end in a UserError; nothing else may escape.

#include <cstdint>
#include <string>

#include "../app/Options.h"
#include "FuzzSupport.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using terracast::app::UserError;
    const std::string path = terracast::fuzz::inputFile(data, size, ".json");
    try {
        const auto specs = terracast::app::readCameraPath(path, 45.0);
        if (specs.empty()) __builtin_trap();  // documented: an empty list is an error
    } catch (const UserError&) {
    }
    try {
        (void)terracast::app::parseNumbers(std::string(reinterpret_cast<const char*>(data), size),
                                           "--camera");
    } catch (const UserError&) {
    }
    return 0;
}
