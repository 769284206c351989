#include "file.h"

#include "../error.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace wavelod
{

std::string readFile(const std::string& path)
{
    struct stat st;
    if (stat(path.c_str(), &st) != 0)
        fail(path, std::strerror(errno));
    if (!S_ISREG(st.st_mode))
        fail(path, "not a regular file");
    if (uint64_t(st.st_size) > kMaxInputFileBytes)
        fail(path, "file is larger than " + std::to_string(kMaxInputFileBytes >> 30) + " GiB");

    FILE* file = std::fopen(path.c_str(), "rb");
    if (!file)
        fail(path, std::strerror(errno));

    std::string data(size_t(st.st_size), '\0');
    size_t read = data.empty() ? 0 : std::fread(&data[0], 1, data.size(), file);
    bool failed = std::ferror(file) != 0;
    std::fclose(file);
    if (failed || read != data.size())
        fail(path, "read error");
    return data;
}

namespace
{

// Writes bytes to a temporary file beside `path`, returning its name; on failure removes it and
// throws naming `path`.
std::string writeTemporary(const std::string& path, std::string_view bytes)
{
    std::string temp = path + ".tmp" + std::to_string(getpid());
    FILE* file = std::fopen(temp.c_str(), "wb");
    if (!file)
        fail(path, std::string("cannot create file: ") + std::strerror(errno));

    bool ok = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
    ok = std::fflush(file) == 0 && ok;
    const int saved_errno = errno;
    ok = std::fclose(file) == 0 && ok;
    if (!ok)
    {
        std::remove(temp.c_str());
        fail(path, std::string("write failed: ") + std::strerror(saved_errno));
    }
    return temp;
}

} // namespace

void writeFileAtomic(const std::string& path, std::string_view bytes)
{
    const std::string temp = writeTemporary(path, bytes);
    if (std::rename(temp.c_str(), path.c_str()) != 0)
    {
        const int saved_errno = errno;
        std::remove(temp.c_str());
        fail(path, std::string("write failed: ") + std::strerror(saved_errno));
    }
}

void writeFilesAtomic(const std::vector<std::pair<std::string, std::string>>& files)
{
    std::vector<std::string> temps;
    try
    {
        for (const auto& [path, bytes] : files)
            temps.push_back(writeTemporary(path, bytes));
    }
    catch (...)
    {
        for (const std::string& t : temps)
            std::remove(t.c_str());
        throw;
    }
    for (size_t i = 0; i < files.size(); ++i)
        if (std::rename(temps[i].c_str(), files[i].first.c_str()) != 0)
        {
            const int saved_errno = errno;
            for (size_t k = i; k < temps.size(); ++k)
                std::remove(temps[k].c_str());
            fail(files[i].first, std::string("write failed: ") + std::strerror(saved_errno));
        }
}

FileIdentity fileIdentity(const std::string& path)
{
    struct stat st;
    FileIdentity id;
    if (stat(path.c_str(), &st) == 0)
        id = {true, uint64_t(st.st_dev), uint64_t(st.st_ino)};
    return id;
}

std::string fileExtension(const std::string& path)
{
    size_t slash = path.find_last_of('/');
    size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
        return "";
    std::string ext = path.substr(dot);
    for (char& c : ext)
        if (c >= 'A' && c <= 'Z')
            c = char(c - 'A' + 'a');
    return ext;
}

std::string fileName(const std::string& path)
{
    size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

} // namespace wavelod
