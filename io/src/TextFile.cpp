#include <terracast/io/TextFile.h>

#include <unistd.h>

#include <fstream>

#include "IoSupport.h"

namespace terracast::io {

namespace fs = std::filesystem;

Status writeTextFile(const fs::path& path, const std::string& text, const std::string& what) {
    fs::path tmp = path;
    tmp += ".tmp." + std::to_string(::getpid());
    {
        std::ofstream out(tmp, std::ios::binary);
        out << text;
        out.close();
        if (!out) {
            std::error_code ec;
            fs::remove(tmp, ec);
            return Status::failure(path.string() + ": cannot write " + what);
        }
    }
    return detail::moveIntoPlace(tmp, path, what);
}

}  // namespace terracast::io
