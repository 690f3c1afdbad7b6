#include <terracast/io/TextFile.h>

#include <unistd.h>

#include <fstream>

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
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return Status::failure(path.string() + ": cannot write " + what + ": " + ec.message());
    }
    return success();
}

}  // namespace terracast::io
