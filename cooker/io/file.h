// Whole-file reading with the checks hostile paths need, and writing that never leaves a partial
// output file behind.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace wavelod
{

// Largest input file the cooker reads (its contents are held in memory).
constexpr uint64_t kMaxInputFileBytes = uint64_t(4) << 30;

// Reads a regular file into memory; refuses directories, devices and pipes (a glTF buffer URI
// of /dev/zero must not hang the importer) and files over kMaxInputFileBytes.
// Throws Error naming the path.
std::string readFile(const std::string& path);

// Writes bytes to a temporary file next to path and renames it over path once everything was
// written, so a failure leaves no partial file. Throws Error naming the path.
void writeFileAtomic(const std::string& path, std::string_view bytes);
// Several files, all or none: every one is written in full beside its path first, and only then
// are they renamed into place (a rename that fails after others succeeded is the only way to
// get part of them).
void writeFilesAtomic(const std::vector<std::pair<std::string, std::string>>& files);

// Which file on disk a path names (device and inode), so that two names of one file compare
// equal; `known` is false when the path cannot be looked at (the read that follows says why).
struct FileIdentity
{
    bool known = false;
    uint64_t device = 0, inode = 0;
    bool operator==(const FileIdentity& o) const
    {
        return known && o.known && device == o.device && inode == o.inode;
    }
};
FileIdentity fileIdentity(const std::string& path);

// "dir/name.ext" -> ".ext" in lower case ("" when there is none).
std::string fileExtension(const std::string& path);

// "dir/name.ext" -> "name.ext"
std::string fileName(const std::string& path);

} // namespace wavelod
