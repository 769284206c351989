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
    bool stored = false;         // values (and offsets) were kept: see PlySelection
};

struct PlyElement
{
    std::string name;
    size_t count = 0;
    std::vector<PlyProperty> properties;

    const PlyProperty* property(std::string_view name) const;
};

// The scalar x, y and z properties of a vertex element; false when one is missing or a list.
bool scalarPositions(const PlyElement& vertex, const PlyProperty* xyz[3]);

enum class PlyFormat
{
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
};

struct PlyFile
{
    PlyFormat format = PlyFormat::Ascii;
    size_t body_offset = 0; // where the data after the header starts
    std::vector<std::string> comments;
    std::vector<std::string> obj_info; // "obj_info" header lines without the keyword
    std::vector<PlyElement> elements;
    std::vector<std::string> warnings; // header lines that were not understood and were skipped

    const PlyElement* element(std::string_view name) const;
};

// The properties a reader keeps, as "element.property" names: the others are read and checked
// like the rest, but not stored (their `values` stay empty), so that a file's other elements and
// attributes cost no memory. Empty: every property is kept.
struct PlySelection
{
    std::vector<std::string> properties;

    bool keeps(std::string_view element, std::string_view property) const;
};

// Parses a whole PLY file. Throws Error("<path>: <problem>") for malformed headers, truncated or
// trailing-garbage-free data that does not match the header, and counts the file cannot hold.
PlyFile parsePly(std::string_view data, const std::string& path, const PlySelection& selection = {});
// The header alone (no values read): for a reader that must check the counts before the body's
// arrays are sized by them, and then read the body into the same PlyFile (data is the whole file;
// a second read replaces what the first kept).
PlyFile parsePlyHeader(std::string_view data, const std::string& path);
void parsePlyBody(std::string_view data, const std::string& path, PlyFile& file,
                  const PlySelection& selection = {});

} // namespace wavelod
