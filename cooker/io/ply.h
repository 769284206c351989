// A general PLY reader (Turk's polygon file format): any elements and properties, ASCII or binary
// of either byte order, every scalar type, list properties of any length. Values are held as
// double, which is exact for every PLY type. Mesh import and the range-grid reader build on it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace wavelod
{

enum class PlyType : uint8_t
{
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Float32,
    Float64,
};

size_t plyTypeSize(PlyType type);

struct PlyProperty
{
    std::string name;
    PlyType type = PlyType::Float32; // the value type (of the items, for a list)
    bool is_list = false;
    PlyType count_type = PlyType::UInt8; // lists only

    std::vector<double> values;  // scalar: one per element row; list: all items, row after row
    std::vector<size_t> offsets; // lists only: row r's items are values[offsets[r] .. offsets[r+1])
};

struct PlyElement
{
    std::string name;
    size_t count = 0;
    std::vector<PlyProperty> properties;

    const PlyProperty* property(std::string_view name) const;
};

enum class PlyFormat
{
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
};

struct PlyFile
{
    PlyFormat format = PlyFormat::Ascii;
    std::vector<std::string> comments;
    std::vector<std::string> obj_info; // "obj_info" header lines without the keyword
    std::vector<PlyElement> elements;
    std::vector<std::string> warnings; // header lines that were not understood and were skipped

    const PlyElement* element(std::string_view name) const;
};

// Parses a whole PLY file. Throws Error("<path>: <problem>") for malformed headers, truncated or
// trailing-garbage-free data that does not match the header, and counts the file cannot hold.
PlyFile parsePly(std::string_view data, const std::string& path);
// The header alone (no values read): for a reader that must check the counts before the body's
// arrays are sized by them.
PlyFile parsePlyHeader(std::string_view data, const std::string& path);

} // namespace wavelod
