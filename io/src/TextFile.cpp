#include <terracast/io/TextFile.h>

namespace terracast::io {

namespace fs = std::filesystem;

Status stageTextFile(OutputSet& outputs, const fs::path& path, const std::string& text,
                     const std::string& what) {
    auto staged = outputs.stage(path, StagedFile::Kind::Descriptor, what);
    if (!staged) return Status::failure(staged.error());
    if (auto ok = staged.value()->write(text.data(), text.size()); !ok) return ok;
    return staged.value()->finish(text.size());
}

Status writeTextFile(const fs::path& path, const std::string& text, const std::string& what) {
    OutputSet outputs;
    if (auto ok = stageTextFile(outputs, path, text, what); !ok) return ok;
    return outputs.commit();
}

}  // namespace terracast::io
