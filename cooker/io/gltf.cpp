// glTF 2.0 import and export through tinygltf. tinygltf parses the JSON and loads the buffers; every
// index, offset, stride and count it hands back is checked here before a byte is read, because
// tinygltf does not promise to have checked them. Images are never decoded, and buffer URIs may
// only name regular files.
#include "mesh_io.h"

#include "../error.h"
#include "file.h"

#include <tiny_gltf.h>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>

#include <sys/stat.h>

#include <climits>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>

namespace wavelod
{

namespace
{

// An accessor without a buffer view is all zeros unless sparse values override some: this caps
// the zeros a file can ask for without holding data for them, over all the accessors it reads and
// all the times it reads them (any number of primitives and nodes may name the same accessor).
// Only positions and indices are read, and neither is sensibly all zeros: a million is plenty.
constexpr size_t kMaxDatalessElements = size_t(1) << 20;

// Elements read from accessors in all, each time an accessor is read (a mesh instanced by many
// nodes is read for each): a bound on what a small file can make the reader hold. 2^28 positions
// and indices allow about 80 million triangles, more than the cooker can work on.
constexpr size_t kMaxElementsRead = size_t(1) << 28;

bool fsFileExists(const std::string& path, void*)
{
    struct stat st;
    return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string fsExpandFilePath(const std::string& path, void*)
{
    return path;
}

// Whether `path` lies in the folder `base` or below it (symbolic links followed): a glTF names
// its buffers, and a hostile one could name /etc/passwd or ../../secret.
bool insideFolder(const std::string& path, const std::string& base)
{
    try
    {
        const std::filesystem::path folder = std::filesystem::weakly_canonical(base.empty() ? "." : base);
        const std::filesystem::path file = std::filesystem::weakly_canonical(path);
        const std::filesystem::path relative = file.lexically_relative(folder);
        return !relative.empty() && *relative.begin() != "..";
    }
    catch (const std::exception&)
    {
        return false;
    }
}

bool fsReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* base)
{
    if (base && !insideFolder(path, *static_cast<const std::string*>(base)))
    {
        if (err)
            *err += path + " lies outside the glTF's folder (its buffers are read from there and below)";
        return false;
    }
    try
    {
        std::string bytes = readFile(path);
        out->assign(bytes.begin(), bytes.end());
        return true;
    }
    catch (const Error& e)
    {
        if (err)
            *err += e.what();
        return false;
    }
}

bool fsWriteWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&, void*)
{
    if (err)
        *err += "writing is not allowed while importing";
    return false;
}

bool skipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
               void*)
{
    return true;
}

size_t componentSize(int component_type)
{
    switch (component_type)
    {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
        return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
        return 4;
    default:
        return 0; // INT and DOUBLE are not glTF 2.0 accessor types
    }
}

int componentCount(int type)
{
    switch (type)
    {
    case TINYGLTF_TYPE_SCALAR:
        return 1;
    case TINYGLTF_TYPE_VEC2:
        return 2;
    case TINYGLTF_TYPE_VEC3:
        return 3;
    case TINYGLTF_TYPE_VEC4:
        return 4;
    default:
        return 0;
    }
}

double readComponent(const unsigned char* p, int component_type, bool normalized)
{
    switch (component_type)
    {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    {
        int8_t v;
        std::memcpy(&v, p, 1);
        return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    {
        int16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
    {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    {
        uint32_t v;
        std::memcpy(&v, p, 4);
        return v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
    {
        float v;
        std::memcpy(&v, p, 4);
        return v;
    }
    }
    return 0.0;
}

class GltfReader
{
public:
    GltfReader(const tinygltf::Model& model, const std::string& path, ImportReport& report)
        : model_(model), path_(path), report_(report)
    {
    }

    Mesh read()
    {
        checkRequiredExtensions();
        Mesh mesh;
        if (model_.scenes.empty())
        {
            for (size_t m = 0; m < model_.meshes.size(); ++m)
                appendMesh(int(m), glm::dmat4(1.0), mesh);
            return mesh;
        }
        int scene = model_.defaultScene;
        if (scene < 0 || size_t(scene) >= model_.scenes.size())
        {
            if (scene >= 0)
                warn("default scene " + std::to_string(scene) + " does not exist; reading scene 0");
            scene = 0;
        }
        visited_.assign(model_.nodes.size(), false);
        for (int node : model_.scenes[size_t(scene)].nodes)
            visitNode(node, glm::dmat4(1.0), mesh);
        return mesh;
    }

private:
    [[noreturn]] void error(const std::string& message) const { fail(path_, message); }
    void warn(const std::string& message) { report_.warnings.push_back(path_ + ": " + message); }

    void checkRequiredExtensions()
    {
        static const char* kUnderstood[] = {
            "KHR_mesh_quantization",           "KHR_materials_unlit",
            "KHR_texture_transform",           "KHR_materials_pbrSpecularGlossiness",
            "KHR_materials_emissive_strength", "KHR_lights_punctual"};
        for (const std::string& ext : model_.extensionsRequired)
        {
            bool known = false;
            for (const char* k : kUnderstood)
                known = known || ext == k;
            if (!known)
                error("requires the unsupported extension " + ext);
        }
    }

    glm::dmat4 localTransform(const tinygltf::Node& node, int index) const
    {
        if (!node.matrix.empty())
        {
            if (node.matrix.size() != 16)
                error("node " + std::to_string(index) + " has a matrix of " +
                      std::to_string(node.matrix.size()) + " numbers");
            glm::dmat4 m;
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r)
                    m[c][r] = node.matrix[size_t(c * 4 + r)];
            return m;
        }
        if ((!node.translation.empty() && node.translation.size() != 3) ||
            (!node.rotation.empty() && node.rotation.size() != 4) ||
            (!node.scale.empty() && node.scale.size() != 3))
            error("node " + std::to_string(index) + " has a malformed translation, rotation or scale");
        glm::dmat4 m(1.0);
        if (!node.translation.empty())
            m[3] = glm::dvec4(node.translation[0], node.translation[1], node.translation[2], 1.0);
        if (!node.rotation.empty())
        {
            glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
            double len = glm::length(q);
            if (len > 0.0 && std::isfinite(len))
                m = m * glm::mat4_cast(q / len);
        }
        if (!node.scale.empty())
            m = m * glm::dmat4(glm::dvec4(node.scale[0], 0, 0, 0), glm::dvec4(0, node.scale[1], 0, 0),
                               glm::dvec4(0, 0, node.scale[2], 0), glm::dvec4(0, 0, 0, 1));
        return m;
    }

    void visitNode(int index, const glm::dmat4& parent, Mesh& mesh)
    {
        // Iterative depth-first walk: a hostile file may nest nodes deeper than the stack allows.
        // A node is marked when it is queued, so that a list naming one child 100,000 times queues
        // it once (each queued item holds a matrix) and costs one warning.
        struct Item
        {
            int node;
            glm::dmat4 parent;
        };
        size_t repeats = 0;
        auto queue = [&](std::vector<Item>& stack, int node, const glm::dmat4& transform)
        {
            if (node < 0 || size_t(node) >= model_.nodes.size())
                error("reference to node " + std::to_string(node) + " of " +
                      std::to_string(model_.nodes.size()));
            if (visited_[size_t(node)])
            {
                ++repeats;
                return;
            }
            visited_[size_t(node)] = true;
            stack.push_back({node, transform});
        };
        std::vector<Item> stack;
        queue(stack, index, parent);
        while (!stack.empty())
        {
            const Item item = stack.back();
            stack.pop_back();
            const tinygltf::Node& node = model_.nodes[size_t(item.node)];
            const glm::dmat4 world = item.parent * localTransform(node, item.node);
            if (node.mesh >= 0)
                appendMesh(node.mesh, world, mesh);
            for (auto it = node.children.rbegin(); it != node.children.rend(); ++it)
                queue(stack, *it, world);
        }
        if (repeats > 0)
            warn(std::to_string(repeats) + (repeats == 1 ? " reference reaches" : " references reach") +
                 " a node already read (a node may have one parent); each node is read once");
    }

    // Checked byte range of a buffer view.
    const unsigned char* viewData(int view_index, size_t& length) const
    {
        if (view_index < 0 || size_t(view_index) >= model_.bufferViews.size())
            error("reference to buffer view " + std::to_string(view_index) + " of " +
                  std::to_string(model_.bufferViews.size()));
        const tinygltf::BufferView& view = model_.bufferViews[size_t(view_index)];
        if (view.buffer < 0 || size_t(view.buffer) >= model_.buffers.size())
            error("buffer view " + std::to_string(view_index) + " refers to missing buffer " +
                  std::to_string(view.buffer));
        const std::vector<unsigned char>& data = model_.buffers[size_t(view.buffer)].data;
        if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
            error("buffer view " + std::to_string(view_index) + " (" + std::to_string(view.byteLength) +
                  " bytes at offset " + std::to_string(view.byteOffset) + ") lies outside its buffer of " +
                  std::to_string(data.size()) + " bytes");
        length = view.byteLength;
        return data.data() + view.byteOffset;
    }

    // Checks that `count` elements of `element_size` bytes, `stride` apart, starting at `offset`,
    // fit in `length` bytes.
    static bool fits(size_t offset, size_t count, size_t stride, size_t element_size, size_t length)
    {
        if (count == 0)
            return offset <= length;
        if (offset > length || element_size > length - offset)
            return false;
        return (count - 1) <= (length - offset - element_size) / stride;
    }

    // Reads an accessor into count * components doubles (dense part, then sparse substitution).
    std::vector<double> readAccessor(int index, int expected_components, const char* what)
    {
        if (index < 0 || size_t(index) >= model_.accessors.size())
            error(std::string(what) + " refers to accessor " + std::to_string(index) + " of " +
                  std::to_string(model_.accessors.size()));
        const tinygltf::Accessor& accessor = model_.accessors[size_t(index)];
        const std::string name = "accessor " + std::to_string(index) + " (" + what + ")";
        const int components = componentCount(accessor.type);
        const size_t component_size = componentSize(accessor.componentType);
        if (components != expected_components)
            error(name + " has the wrong type");
        if (component_size == 0)
            error(name + " has an unsupported component type " + std::to_string(accessor.componentType));
        const size_t element_size = component_size * size_t(components);
        if (accessor.count > kMaxElementsRead - elements_read_)
            error(name + ": more than " + std::to_string(kMaxElementsRead) +
                  " elements read from accessors in all (each instance of a mesh reads them again)");
        elements_read_ += accessor.count;

        std::vector<double> values;
        if (accessor.bufferView < 0)
        {
            if (!accessor.sparse.isSparse)
                error(name + " has neither a buffer view nor sparse values");
            if (accessor.count > kMaxDatalessElements - dataless_read_)
                error(name + " asks for " + std::to_string(accessor.count) +
                      " elements without data (at most " + std::to_string(kMaxDatalessElements) +
                      " in all the accessors read)");
            dataless_read_ += accessor.count;
            values.assign(accessor.count * size_t(components), 0.0);
        }
        else
        {
            size_t length;
            const unsigned char* data = viewData(accessor.bufferView, length);
            size_t stride = model_.bufferViews[size_t(accessor.bufferView)].byteStride;
            if (stride == 0)
                stride = element_size;
            if (stride < element_size)
                error(name + " has a byte stride smaller than its elements");
            if (!fits(accessor.byteOffset, accessor.count, stride, element_size, length))
                error(name + " (" + std::to_string(accessor.count) +
                      " elements) runs past the end of its buffer view");
            values.resize(accessor.count * size_t(components));
            for (size_t i = 0; i < accessor.count; ++i)
            {
                const unsigned char* p = data + accessor.byteOffset + i * stride;
                for (int c = 0; c < components; ++c)
                    values[i * size_t(components) + size_t(c)] = readComponent(
                        p + size_t(c) * component_size, accessor.componentType, accessor.normalized);
            }
        }

        if (accessor.sparse.isSparse)
        {
            const auto& sparse = accessor.sparse;
            if (sparse.count < 0 || size_t(sparse.count) > accessor.count)
                error(name + " has a bad sparse count");
            size_t count = size_t(sparse.count);
            size_t index_size = componentSize(sparse.indices.componentType);
            if (index_size == 0 || sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
                sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
                sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT)
                error(name + " has sparse indices of a non-integer type");
            size_t index_length, value_length;
            const unsigned char* index_data = viewData(sparse.indices.bufferView, index_length);
            const unsigned char* value_data = viewData(sparse.values.bufferView, value_length);
            if (sparse.indices.byteOffset < 0 || sparse.values.byteOffset < 0 ||
                !fits(size_t(sparse.indices.byteOffset), count, index_size, index_size, index_length) ||
                !fits(size_t(sparse.values.byteOffset), count, element_size, element_size, value_length))
                error(name + " has sparse data outside its buffer views");
            for (size_t i = 0; i < count; ++i)
            {
                double target = readComponent(index_data + size_t(sparse.indices.byteOffset) + i * index_size,
                                              sparse.indices.componentType, false);
                if (target >= double(accessor.count))
                    error(name + " has a sparse index out of range");
                const unsigned char* p = value_data + size_t(sparse.values.byteOffset) + i * element_size;
                for (int c = 0; c < components; ++c)
                    values[size_t(target) * size_t(components) + size_t(c)] = readComponent(
                        p + size_t(c) * component_size, accessor.componentType, accessor.normalized);
            }
        }
        return values;
    }

    void noteAttribute(const std::string& semantic)
    {
        std::string name;
        if (semantic == "NORMAL")
            name = "normals";
        else if (semantic == "TANGENT")
            name = "tangents";
        else if (semantic.rfind("TEXCOORD_", 0) == 0)
            name = "texture coordinates";
        else if (semantic.rfind("COLOR_", 0) == 0)
            name = "colours";
        else if (semantic.rfind("JOINTS_", 0) == 0 || semantic.rfind("WEIGHTS_", 0) == 0)
            name = "skinning";
        else
            name = semantic;
        for (const std::string& d : report_.dropped_attributes)
            if (d == name)
                return;
        report_.dropped_attributes.push_back(name);
    }

    void appendMesh(int mesh_index, const glm::dmat4& transform, Mesh& out)
    {
        if (mesh_index < 0 || size_t(mesh_index) >= model_.meshes.size())
            error("reference to mesh " + std::to_string(mesh_index) + " of " +
                  std::to_string(model_.meshes.size()));
        const tinygltf::Mesh& mesh = model_.meshes[size_t(mesh_index)];
        const bool flip = glm::determinant(glm::dmat3(transform)) < 0.0;

        for (size_t p = 0; p < mesh.primitives.size(); ++p)
        {
            const tinygltf::Primitive& primitive = mesh.primitives[p];
            const std::string name = "mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(p);
            int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
                mode != TINYGLTF_MODE_TRIANGLE_FAN)
            {
                warn("skipped " + name +
                     (mode <= TINYGLTF_MODE_LINE_STRIP ? " (points or lines)" : " (unknown mode)"));
                continue;
            }
            if (primitive.extensions.count("KHR_draco_mesh_compression"))
                error(name + " is Draco-compressed (KHR_draco_mesh_compression is not supported)");
            auto position = primitive.attributes.find("POSITION");
            if (position == primitive.attributes.end())
            {
                warn("skipped " + name + " (no POSITION attribute)");
                continue;
            }
            for (const auto& attribute : primitive.attributes)
                if (attribute.first != "POSITION")
                    noteAttribute(attribute.first);
            if (!primitive.targets.empty())
                noteAttribute("morph targets");

            std::vector<double> positions = readAccessor(position->second, 3, "POSITION");
            const size_t vertex_count = positions.size() / 3;
            if (out.positions.size() + vertex_count > UINT32_MAX)
                error("more than 2^32 vertices");

            std::vector<uint32_t> corners;
            if (primitive.indices >= 0)
            {
                std::vector<double> indices = readAccessor(primitive.indices, 1, "indices");
                const int type = model_.accessors[size_t(primitive.indices)].componentType;
                if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                    type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                    type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                    error(name + " has indices of a non-integer type");
                corners.reserve(indices.size());
                for (double index : indices)
                {
                    if (index >= double(vertex_count))
                        error(name + " has index " + std::to_string(uint64_t(index)) + " but " +
                              std::to_string(vertex_count) + " vertices");
                    corners.push_back(uint32_t(index));
                }
            }
            else
            {
                corners.resize(vertex_count);
                for (size_t i = 0; i < vertex_count; ++i)
                    corners[i] = uint32_t(i);
            }

            const uint32_t base = uint32_t(out.positions.size());
            for (size_t i = 0; i < vertex_count; ++i)
            {
                glm::dvec4 p4 =
                    transform * glm::dvec4(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], 1.0);
                out.positions.emplace_back(float(p4.x), float(p4.y), float(p4.z));
            }
            auto emit = [&](uint32_t a, uint32_t b, uint32_t c)
            {
                out.indices.push_back(base + a);
                out.indices.push_back(base + (flip ? c : b));
                out.indices.push_back(base + (flip ? b : c));
            };
            const size_t n = corners.size();
            if (mode == TINYGLTF_MODE_TRIANGLES)
            {
                if (n % 3 != 0)
                    warn(name + " has " + std::to_string(n) +
                         " indices, not a multiple of 3; the rest is ignored");
                for (size_t i = 0; i + 2 < n; i += 3)
                    emit(corners[i], corners[i + 1], corners[i + 2]);
            }
            else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP)
            {
                for (size_t i = 0; i + 2 < n; ++i)
                    if (i % 2 == 0)
                        emit(corners[i], corners[i + 1], corners[i + 2]);
                    else
                        emit(corners[i], corners[i + 2], corners[i + 1]);
            }
            else
            {
                for (size_t i = 1; i + 1 < n; ++i)
                    emit(corners[i], corners[i + 1], corners[0]);
            }
            ++report_.primitives;
        }
    }

    const tinygltf::Model& model_;
    const std::string& path_;
    ImportReport& report_;
    std::vector<bool> visited_;
    size_t elements_read_ = 0, dataless_read_ = 0; // against kMaxElementsRead, kMaxDatalessElements
};

std::string directoryOf(const std::string& path)
{
    size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

// The parser's message on one line, and short: it may quote the file, a data URI of megabytes
// included.
std::string oneLine(std::string text)
{
    constexpr size_t kLongest = 300;
    if (text.size() > kLongest)
        text = text.substr(0, kLongest) + "... (cut)";
    for (char& c : text)
        if (c == '\n' || c == '\r')
            c = ' ';
    while (!text.empty() && text.back() == ' ')
        text.pop_back();
    return text;
}

// The parser's words where they mislead: it calls any document under a few bytes ("{}", "[]")
// "too short", and a data URI that is not base64, or decodes to another size than its
// byteLength, "failed to decode".
std::string parserMessage(const std::string& err)
{
    if (err.find("JSON string too short") != std::string::npos)
        return "not a glTF file: no \"asset\" object";
    if (err.rfind("Failed to decode 'uri'", 0) == 0 && err.find("data:") != std::string::npos)
        return "a buffer's data URI is not base64, or does not decode to its byteLength (" + oneLine(err) +
               ")";
    return oneLine(err);
}

// JSON nested deeper than this is refused before the parser sees it: the parser's conversion of
// "extras" and "extensions" recurses once per level and overflowed the stack at 20,000 levels of
// arrays in a 40 KB file. Real glTF files nest a few levels deep.
constexpr int kMaxJsonDepth = 512;

// The deepest nesting of arrays and objects in `json`, outside strings (stops counting past limit).
int jsonDepth(std::string_view json, int limit)
{
    int depth = 0, deepest = 0;
    bool in_string = false;
    for (size_t i = 0; i < json.size() && deepest <= limit; ++i)
    {
        const char c = json[i];
        if (in_string)
        {
            if (c == '\\')
                ++i; // the escaped character
            else if (c == '"')
                in_string = false;
        }
        else if (c == '"')
            in_string = true;
        else if (c == '[' || c == '{')
            deepest = std::max(deepest, ++depth);
        else if ((c == ']' || c == '}') && depth > 0)
            --depth;
    }
    return deepest;
}

uint32_t readU32(std::string_view data, size_t offset)
{
    uint32_t x;
    std::memcpy(&x, data.data() + offset, 4); // little-endian, as the file
    return x;
}

// The GLB container's layout (glTF 2.0, "Binary glTF Layout"): a 12-byte header, the JSON chunk,
// then an optional BIN chunk, each chunk an 8-byte header (length, type) and its bytes. Checked
// here because the parser's own test of the BIN chunk forgets that chunk's header, and then reads
// up to 8 bytes past the end of the file. Returns the JSON chunk.
std::string_view glbJson(std::string_view data, const std::string& path)
{
    if (data.size() < 20)
        fail(path, "GLB file of " + std::to_string(data.size()) +
                       " bytes is truncated (a header and a chunk need 20)");
    const uint32_t version = readU32(data, 4), length = readU32(data, 8);
    if (version != 2)
        fail(path, "GLB container version " + std::to_string(version) + " is not supported (only 2)");
    if (length > data.size())
        fail(path, "GLB header says " + std::to_string(length) + " bytes, the file has " +
                       std::to_string(data.size()));
    const uint64_t json_length = readU32(data, 12);
    if (readU32(data, 16) != 0x4E4F534Au) // "JSON"
        fail(path, "GLB's first chunk is not JSON");
    const uint64_t json_end = 20 + json_length;
    if (json_end > length)
        fail(path,
             "GLB's JSON chunk of " + std::to_string(json_length) + " bytes runs past the container's end");
    if (json_end < length)
    {
        if (json_end + 8 > length)
            fail(path, "GLB has " + std::to_string(length - json_end) +
                           " bytes after its JSON chunk, too few for a chunk");
        const uint64_t bin_length = readU32(data, size_t(json_end));
        if (json_end + 8 + bin_length > length)
            fail(path, "GLB's second chunk of " + std::to_string(bin_length) +
                           " bytes runs past the container's end");
    }
    return data.substr(20, size_t(json_length));
}

} // namespace

Mesh parseGltf(std::string_view data, const std::string& path, ImportReport& report)
{
    if (data.size() > UINT_MAX)
        fail(path, "file too large for the glTF parser");

    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(skipImage, nullptr);
    const std::string base = directoryOf(path);
    tinygltf::FsCallbacks fs = {fsFileExists, fsExpandFilePath, fsReadWholeFile, fsWriteWholeFile,
                                const_cast<std::string*>(&base)};
    loader.SetFsCallbacks(fs);

    tinygltf::Model model;
    std::string err, warn;
    bool ok;
    const bool binary = data.size() >= 4 && std::memcmp(data.data(), "glTF", 4) == 0;
    if (jsonDepth(binary ? glbJson(data, path) : data, kMaxJsonDepth) > kMaxJsonDepth)
        fail(path, "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    if (binary)
        ok = loader.LoadBinaryFromMemory(&model, &err, &warn,
                                         reinterpret_cast<const unsigned char*>(data.data()),
                                         unsigned(data.size()), base);
    else
        ok = loader.LoadASCIIFromString(&model, &err, &warn, data.data(), unsigned(data.size()), base);
    if (!ok)
        fail(path, err.empty() ? "not a valid glTF 2.0 file" : parserMessage(err));
    if (!warn.empty())
        report.warnings.push_back(path + ": " + oneLine(warn));
    if (model.asset.version.empty() || model.asset.version[0] != '2')
        fail(path, "glTF version '" + model.asset.version + "' is not supported (only glTF 2.0)");

    return GltfReader(model, path, report).read();
}

std::string encodeGltf(const Mesh& mesh, bool binary)
{
    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "wavelod";

    const size_t position_bytes = mesh.positions.size() * sizeof(glm::vec3);
    const size_t index_bytes = mesh.indices.size() * sizeof(uint32_t);
    tinygltf::Buffer buffer;
    buffer.data.resize(position_bytes + index_bytes);
    if (position_bytes)
        std::memcpy(buffer.data.data(), mesh.positions.data(), position_bytes);
    if (index_bytes)
        std::memcpy(buffer.data.data() + position_bytes, mesh.indices.data(), index_bytes);
    model.buffers.push_back(std::move(buffer));

    tinygltf::BufferView positions_view;
    positions_view.buffer = 0;
    positions_view.byteLength = position_bytes;
    positions_view.target = TINYGLTF_TARGET_ARRAY_BUFFER;
    tinygltf::BufferView indices_view;
    indices_view.buffer = 0;
    indices_view.byteOffset = position_bytes;
    indices_view.byteLength = index_bytes;
    indices_view.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
    model.bufferViews = {positions_view, indices_view};

    Bounds bounds;
    for (const glm::vec3& p : mesh.positions)
        bounds.extend(p);
    tinygltf::Accessor positions;
    positions.bufferView = 0;
    positions.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    positions.type = TINYGLTF_TYPE_VEC3;
    positions.count = mesh.positions.size();
    positions.minValues = {bounds.min.x, bounds.min.y, bounds.min.z};
    positions.maxValues = {bounds.max.x, bounds.max.y, bounds.max.z};
    tinygltf::Accessor indices;
    indices.bufferView = 1;
    indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    indices.type = TINYGLTF_TYPE_SCALAR;
    indices.count = mesh.indices.size();
    model.accessors = {positions, indices};

    tinygltf::Primitive primitive;
    primitive.attributes["POSITION"] = 0;
    primitive.indices = 1;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    tinygltf::Mesh gltf_mesh;
    gltf_mesh.primitives.push_back(primitive);
    model.meshes.push_back(gltf_mesh);

    tinygltf::Node node;
    node.mesh = 0;
    model.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    model.scenes.push_back(scene);
    model.defaultScene = 0;

    std::ostringstream stream;
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, stream, !binary, binary))
        throw Error("glTF serialisation failed");
    return stream.str();
}

} // namespace wavelod
