#include "ply.h"

#include "../error.h"
#include "mesh_io.h"
#include "text.h"

#include <cmath>
#include <cstring>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the PLY reader and writer assume a little-endian host"
#endif

namespace wavelod
{

size_t plyTypeSize(PlyType type)
{
    switch (type)
    {
    case PlyType::Int8:
    case PlyType::UInt8:
        return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
        return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
        return 4;
    case PlyType::Float64:
        return 8;
    }
    return 0;
}

const PlyProperty* PlyElement::property(std::string_view property_name) const
{
    for (const PlyProperty& p : properties)
        if (p.name == property_name)
            return &p;
    return nullptr;
}

bool scalarPositions(const PlyElement& vertex, const PlyProperty* xyz[3])
{
    const char* names[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k)
    {
        xyz[k] = vertex.property(names[k]);
        if (!xyz[k] || xyz[k]->is_list)
            return false;
    }
    return true;
}

const PlyElement* PlyFile::element(std::string_view element_name) const
{
    for (const PlyElement& e : elements)
        if (e.name == element_name)
            return &e;
    return nullptr;
}

namespace
{

bool parseType(std::string_view name, PlyType& type)
{
    static const struct
    {
        const char* name;
        PlyType type;
    } kTypes[] = {
        {"char", PlyType::Int8},       {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
        {"uint8", PlyType::UInt8},     {"short", PlyType::Int16},     {"int16", PlyType::Int16},
        {"ushort", PlyType::UInt16},   {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
        {"int32", PlyType::Int32},     {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
        {"float", PlyType::Float32},   {"float32", PlyType::Float32}, {"double", PlyType::Float64},
        {"float64", PlyType::Float64},
    };
    for (const auto& t : kTypes)
        if (name == t.name)
        {
            type = t.type;
            return true;
        }
    return false;
}

class BinaryReader
{
public:
    BinaryReader(std::string_view data, bool big_endian) : data_(data), big_endian_(big_endian) {}

    size_t remaining() const { return data_.size() - pos_; }
    void skip(size_t bytes) { pos_ += bytes; } // caller has checked that they remain

    // Caller has checked that plyTypeSize(type) bytes remain.
    double read(PlyType type)
    {
        unsigned char bytes[8];
        size_t size = plyTypeSize(type);
        std::memcpy(bytes, data_.data() + pos_, size);
        pos_ += size;
        if (big_endian_)
            for (size_t i = 0; i < size / 2; ++i)
                std::swap(bytes[i], bytes[size - 1 - i]);
        switch (type)
        {
        case PlyType::Int8:
            return double(int8_t(bytes[0]));
        case PlyType::UInt8:
            return double(bytes[0]);
        case PlyType::Int16:
            return double(load<int16_t>(bytes));
        case PlyType::UInt16:
            return double(load<uint16_t>(bytes));
        case PlyType::Int32:
            return double(load<int32_t>(bytes));
        case PlyType::UInt32:
            return double(load<uint32_t>(bytes));
        case PlyType::Float32:
            return double(load<float>(bytes));
        case PlyType::Float64:
            return load<double>(bytes);
        }
        return 0.0;
    }

private:
    template <typename T> static T load(const unsigned char* bytes)
    {
        T value;
        std::memcpy(&value, bytes, sizeof(T));
        return value;
    }

    std::string_view data_;
    size_t pos_ = 0;
    bool big_endian_;
};

bool isIntegral(PlyType type)
{
    return type != PlyType::Float32 && type != PlyType::Float64;
}

// Whole-token ASCII value of the given type; integers must be integers in range.
bool parseAsciiValue(std::string_view token, PlyType type, double& value)
{
    if (!isIntegral(type))
    {
        // Doubles keep float64 exact; float32 properties are rounded as a binary file would store them.
        if (!parseNumber(token, value))
            return false;
        if (type == PlyType::Float32)
            value = double(float(value));
        return true;
    }
    int64_t integer;
    if (!parseNumber(token, integer))
        return false;
    static const int64_t kMin[] = {INT8_MIN, 0, INT16_MIN, 0, INT32_MIN, 0};
    static const int64_t kMax[] = {INT8_MAX, UINT8_MAX, INT16_MAX, UINT16_MAX, INT32_MAX, UINT32_MAX};
    size_t t = size_t(type);
    if (integer < kMin[t] || integer > kMax[t])
        return false;
    value = double(integer);
    return true;
}

void parseHeader(TextCursor& cursor, const std::string& path, PlyFile& file)
{
    bool have_format = false;
    // Warned about one by one up to this many, then counted: a header of millions of junk lines
    // held a warning of about 100 bytes for each 2-byte line (a review).
    constexpr size_t kWarnedLines = 16;
    size_t ignored_lines = 0;
    for (;;)
    {
        if (cursor.atEnd())
            fail(path, "PLY header has no end_header line");
        size_t line_number = cursor.line();
        std::string_view line = cursor.nextLine();
        auto where = [&]()
        {
            return path + ":" + std::to_string(line_number);
        };
        std::string_view keyword = takeToken(line);

        if (keyword == "end_header")
            break;
        if (keyword.empty())
            continue;
        if (keyword == "comment")
            file.comments.emplace_back(trimmed(line));
        else if (keyword == "obj_info")
            file.obj_info.emplace_back(trimmed(line));
        else if (keyword == "format")
        {
            std::string_view name = takeToken(line), version = takeToken(line);
            if (name == "ascii")
                file.format = PlyFormat::Ascii;
            else if (name == "binary_little_endian")
                file.format = PlyFormat::BinaryLittleEndian;
            else if (name == "binary_big_endian")
                file.format = PlyFormat::BinaryBigEndian;
            else
                fail(where(), "unknown PLY format '" + std::string(name) + "'");
            if (version != "1.0")
                fail(where(), "unsupported PLY version '" + std::string(version) + "'");
            have_format = true;
        }
        else if (keyword == "element")
        {
            PlyElement element;
            element.name = std::string(takeToken(line));
            uint64_t count;
            if (element.name.empty() || !parseNumber(takeToken(line), count))
                fail(where(), "element needs a name and a count");
            element.count = size_t(count);
            file.elements.push_back(std::move(element));
        }
        else if (keyword == "property")
        {
            if (file.elements.empty())
                fail(where(), "property before any element");
            PlyProperty property;
            std::string_view type = takeToken(line);
            if (type == "list")
            {
                property.is_list = true;
                if (!parseType(takeToken(line), property.count_type) || !isIntegral(property.count_type))
                    fail(where(), "list count must have an integer type");
                type = takeToken(line);
            }
            if (!parseType(type, property.type))
                fail(where(), "unknown property type '" + std::string(type) + "'");
            property.name = std::string(takeToken(line));
            if (property.name.empty())
                fail(where(), "property has no name");
            file.elements.back().properties.push_back(std::move(property));
        }
        // Some exporters write bare text lines into the header; they carry no structure.
        else if (++ignored_lines <= kWarnedLines)
            file.warnings.push_back(where() + ": ignored unknown header line starting '" +
                                    std::string(keyword.substr(0, 32)) + "'");
    }
    if (ignored_lines > kWarnedLines)
        file.warnings.push_back(path + ": ignored " + std::to_string(ignored_lines - kWarnedLines) +
                                " more unknown header lines");
    if (!have_format)
        fail(path, "PLY header has no format line");
}

// The fewest bytes a row of the element can take, used to refuse counts the data cannot hold.
size_t minimumRowBytes(const PlyElement& element, bool binary)
{
    size_t bytes = 0;
    for (const PlyProperty& p : element.properties)
        bytes += binary ? plyTypeSize(p.is_list ? p.count_type : p.type) : 2; // ASCII: a digit and a space
    return bytes;
}

// Room for an element's values (its count was checked against the file's size). A list's items
// are reserved for no more than the bytes left could hold: a row's length may be 0, so the
// count alone does not back three items a row (16 MB of empty range-grid cells reserved 400 MB).
void prepareStorage(PlyElement& element, size_t bytes_left, bool binary)
{
    for (PlyProperty& p : element.properties)
    {
        if (!p.stored)
            continue;
        const size_t item_bytes = binary ? plyTypeSize(p.type) : 2; // ASCII: a digit and a space
        p.values.reserve(p.is_list ? std::min(element.count * 3, bytes_left / item_bytes) : element.count);
        if (p.is_list)
        {
            p.offsets.reserve(element.count + 1);
            p.offsets.push_back(0);
        }
    }
}

// The magic line and the header; returns where the body starts.
size_t parseMagicAndHeader(std::string_view data, const std::string& path, PlyFile& file)
{
    if (data.substr(0, 3) != "ply" || (data.size() > 3 && data[3] != '\n' && data[3] != '\r'))
        fail(path, "not a PLY file (missing the 'ply' magic line)");
    TextCursor cursor(data);
    cursor.nextLine();
    parseHeader(cursor, path, file);
    return cursor.offset();
}

} // namespace

bool PlySelection::keeps(std::string_view element, std::string_view property) const
{
    if (properties.empty())
        return true;
    for (const std::string& name : properties)
        if (name.size() == element.size() + 1 + property.size() &&
            name.compare(0, element.size(), element) == 0 && name[element.size()] == '.' &&
            name.compare(element.size() + 1, property.size(), property) == 0)
            return true;
    return false;
}

PlyFile parsePlyHeader(std::string_view data, const std::string& path)
{
    PlyFile file;
    file.body_offset = parseMagicAndHeader(data, path, file);
    return file;
}

PlyFile parsePly(std::string_view data, const std::string& path, const PlySelection& selection)
{
    PlyFile file = parsePlyHeader(data, path);
    parsePlyBody(data, path, file, selection);
    return file;
}

void parsePlyBody(std::string_view data, const std::string& path, PlyFile& file,
                  const PlySelection& selection)
{
    const bool binary = file.format != PlyFormat::Ascii;
    std::string_view body = data.substr(std::min(file.body_offset, data.size()));
    for (PlyElement& element : file.elements)
        for (PlyProperty& p : element.properties)
        {
            p.stored = selection.keeps(element.name, p.name);
            p.values.clear(); // a second read of the body replaces the first
            p.offsets.clear();
        }

    uint64_t needed = 0;
    for (const PlyElement& element : file.elements)
    {
        size_t row = minimumRowBytes(element, binary);
        if ((row && element.count > (body.size() + 1) / row) ||
            needed + uint64_t(element.count) * row > body.size() + 1)
            fail(path, "file is truncated: element '" + element.name + "' announces " +
                           std::to_string(element.count) + " rows of at least " + std::to_string(row) +
                           " bytes, but " +
                           std::to_string(body.size() - std::min<uint64_t>(needed, body.size())) +
                           " bytes remain");
        needed += uint64_t(element.count) * row;
    }

    if (binary)
    {
        BinaryReader reader(body, file.format == PlyFormat::BinaryBigEndian);
        for (PlyElement& element : file.elements)
        {
            prepareStorage(element, reader.remaining(), true);
            if (element.properties.empty())
                continue; // its rows hold nothing, however many the header announces
            // Nothing stored and rows of one size: the element is stepped over at once.
            bool skipped_whole = true;
            for (const PlyProperty& p : element.properties)
                skipped_whole = skipped_whole && !p.stored && !p.is_list;
            if (skipped_whole)
            {
                const size_t row = minimumRowBytes(element, true); // the exact size: scalars only
                if (element.count > reader.remaining() / row)
                    fail(path, "file ends inside element '" + element.name + "'");
                reader.skip(element.count * row);
                continue;
            }
            for (size_t r = 0; r < element.count; ++r)
                for (PlyProperty& p : element.properties)
                {
                    if (!p.is_list)
                    {
                        if (reader.remaining() < plyTypeSize(p.type))
                            fail(path, "file ends inside element '" + element.name + "'");
                        if (p.stored)
                            p.values.push_back(reader.read(p.type));
                        else
                            reader.skip(plyTypeSize(p.type));
                        continue;
                    }
                    if (reader.remaining() < plyTypeSize(p.count_type))
                        fail(path, "file ends inside element '" + element.name + "'");
                    double n = reader.read(p.count_type);
                    if (n < 0)
                        fail(path, "list '" + p.name + "' of element '" + element.name + "' row " +
                                       std::to_string(r) + " has a negative length");
                    if (n * double(plyTypeSize(p.type)) > double(reader.remaining()))
                        fail(path, "file ends inside list '" + p.name + "' of element '" + element.name +
                                       "' row " + std::to_string(r) + " (" + std::to_string(size_t(n)) +
                                       " entries announced)");
                    if (!p.stored)
                    {
                        reader.skip(size_t(n) * plyTypeSize(p.type));
                        continue;
                    }
                    for (size_t k = 0; k < size_t(n); ++k)
                        p.values.push_back(reader.read(p.type));
                    p.offsets.push_back(p.values.size());
                }
        }
        // Trailing bytes after the last element are tolerated (some writers pad), as other readers do.
        return;
    }

    std::string_view rest = body;
    auto next =
        [&](const PlyElement& element, const PlyProperty& property, size_t row, double& value, PlyType type)
    {
        std::string_view token = takeToken(rest);
        if (token.empty())
            fail(path, "file ends inside element '" + element.name + "' (row " + std::to_string(row) + ")");
        if (!parseAsciiValue(token, type, value))
            fail(path, "bad value '" + std::string(token.substr(0, 32)) + "' for property '" + property.name +
                           "' of element '" + element.name + "' row " + std::to_string(row));
    };
    for (PlyElement& element : file.elements)
    {
        prepareStorage(element, rest.size(), false);
        if (element.properties.empty())
            continue; // its rows hold nothing, however many the header announces
        for (size_t r = 0; r < element.count; ++r)
            for (PlyProperty& p : element.properties)
            {
                double value;
                if (!p.is_list)
                {
                    next(element, p, r, value, p.type);
                    if (p.stored)
                        p.values.push_back(value);
                    continue;
                }
                double n;
                next(element, p, r, n, p.count_type);
                if (n < 0 || n > double(rest.size()))
                    fail(path, "list '" + p.name + "' of element '" + element.name + "' has a bad length");
                for (size_t k = 0; k < size_t(n); ++k)
                {
                    next(element, p, r, value, p.type);
                    if (p.stored)
                        p.values.push_back(value);
                }
                if (p.stored)
                    p.offsets.push_back(p.values.size());
            }
    }
}

// ---- the mesh view of a PLY file ----

Mesh parsePlyMesh(std::string_view data, const std::string& path, ImportReport& report)
{
    // Positions and faces only: a scan's per-vertex attributes and other elements would otherwise
    // be held as doubles, several times the file's size.
    PlyFile file = parsePly(
        data, path, {{"vertex.x", "vertex.y", "vertex.z", "face.vertex_indices", "face.vertex_index"}});
    report.warnings.insert(report.warnings.end(), file.warnings.begin(), file.warnings.end());

    const PlyElement* vertex = file.element("vertex");
    if (!vertex)
        fail(path, "PLY file has no vertex element");
    const PlyProperty* xyz[3];
    if (!scalarPositions(*vertex, xyz))
        fail(path, "PLY vertex element lacks scalar x, y and z properties");
    const PlyProperty *x = xyz[0], *y = xyz[1], *z = xyz[2];

    Mesh mesh;
    mesh.positions.resize(vertex->count);
    for (size_t i = 0; i < vertex->count; ++i)
    {
        mesh.positions[i] = glm::vec3(float(x->values[i]), float(y->values[i]), float(z->values[i]));
        if (!std::isfinite(mesh.positions[i].x) || !std::isfinite(mesh.positions[i].y) ||
            !std::isfinite(mesh.positions[i].z))
            fail(path, "vertex " + std::to_string(i) + " is not a finite point");
    }
    if (vertex->property("nx"))
        report.dropped_attributes.push_back("normals");
    if (vertex->property("red") || vertex->property("r"))
        report.dropped_attributes.push_back("colours");
    if (vertex->property("u") || vertex->property("s") || vertex->property("texture_u"))
        report.dropped_attributes.push_back("texture coordinates");

    if (const PlyElement* face = file.element("face"))
    {
        const PlyProperty* list = face->property("vertex_indices");
        if (!list)
            list = face->property("vertex_index");
        if (!list || !list->is_list)
            fail(path, "PLY face element lacks a vertex_indices list");
        if (!isIntegral(list->type))
            fail(path, "PLY face indices must have an integer type");

        size_t small_faces = 0;
        mesh.indices.reserve(face->count * 3);
        for (size_t f = 0; f < face->count; ++f)
        {
            size_t begin = list->offsets[f], end = list->offsets[f + 1];
            for (size_t k = begin; k < end; ++k)
                if (list->values[k] < 0 || list->values[k] >= double(vertex->count))
                    fail(path, "face " + std::to_string(f) + " refers to vertex " +
                                   std::to_string(int64_t(list->values[k])) + " of " +
                                   std::to_string(vertex->count));
            if (end - begin < 3)
            {
                ++small_faces;
                continue;
            }
            for (size_t k = begin + 1; k + 1 < end; ++k)
            {
                mesh.indices.push_back(uint32_t(list->values[begin]));
                mesh.indices.push_back(uint32_t(list->values[k]));
                mesh.indices.push_back(uint32_t(list->values[k + 1]));
            }
        }
        if (small_faces)
            report.warnings.push_back(path + ": skipped " + std::to_string(small_faces) +
                                      " face(s) with fewer than three vertices");
    }
    for (const PlyElement& element : file.elements)
        if (element.name != "vertex" && element.name != "face" && element.count > 0)
            report.warnings.push_back(path + ": ignored PLY element '" + element.name + "' (" +
                                      std::to_string(element.count) + " rows)");
    return mesh;
}

std::string encodePly(const Mesh& mesh)
{
    std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by wavelod\nelement vertex " +
                      std::to_string(mesh.positions.size()) +
                      "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                      std::to_string(mesh.triangleCount()) +
                      "\nproperty list uchar int vertex_indices\nend_header\n";
    size_t header = out.size();
    out.resize(header + mesh.positions.size() * 12 + mesh.triangleCount() * 13);
    char* p = &out[header];
    static_assert(sizeof(glm::vec3) == 12, "positions are three packed floats");
    if (!mesh.positions.empty())
        std::memcpy(p, mesh.positions.data(), mesh.positions.size() * 12); // x86 and ARM are little endian
    p += mesh.positions.size() * 12;
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
    {
        *p++ = 3;
        std::memcpy(p, &mesh.indices[i], 12);
        p += 12;
    }
    return out;
}

} // namespace wavelod
