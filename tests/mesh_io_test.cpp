// Import and export: every format's features, round trips, and refusals of malformed files.
#include "fixtures.h"

#include "error.h"
#include "io/file.h"
#include "io/mesh_io.h"
#include "io/ply.h"
#include "mesh_report.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

using namespace wavelod;

namespace
{

std::string tempDir()
{
    return test::scratchDirectory("io-test");
}

std::string writeTemp(const std::string& name, const std::string& contents)
{
    std::string path = tempDir() + "/" + name;
    writeFileAtomic(path, contents);
    return path;
}

Mesh parse(const std::string& name, const std::string& contents, ImportReport* report = nullptr)
{
    return readMesh(writeTemp(name, contents), report);
}

bool sameMesh(const Mesh& a, const Mesh& b)
{
    return a.positions == b.positions && a.indices == b.indices;
}

// The message must name the file and say what is wrong.
void requireRefused(const std::string& name, const std::string& contents, const std::string& problem)
{
    std::string path = writeTemp(name, contents);
    try
    {
        readMesh(path);
        FAIL("accepted malformed " << name);
    }
    catch (const Error& e)
    {
        std::string message = e.what();
        CHECK_MESSAGE(message.find(path) != std::string::npos, message);
        CHECK_MESSAGE(message.find(problem) != std::string::npos, message);
        CHECK_MESSAGE(message.find('\n') == std::string::npos, message);
    }
}

std::string binaryPly(bool big_endian)
{
    // A quad (as one 4-gon) with double x, float y, short z and a uint-counted int list.
    std::string s = std::string("ply\nformat ") +
                    (big_endian ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 4\nproperty double x\nproperty float y\nproperty short z\n"
                    "element face 1\nproperty list uint int vertex_indices\nend_header\n";
    auto put = [&](const void* p, size_t n)
    {
        const char* c = static_cast<const char*>(p);
        for (size_t i = 0; i < n; ++i)
            s += big_endian ? c[n - 1 - i] : c[i];
    };
    const double xs[4] = {0, 1, 1, 0};
    const float ys[4] = {0, 0, 1, 1};
    for (int i = 0; i < 4; ++i)
    {
        int16_t z = int16_t(i == 2 ? -3 : 0);
        put(&xs[i], 8);
        put(&ys[i], 4);
        put(&z, 2);
    }
    uint32_t n = 4;
    put(&n, 4);
    for (int32_t i = 0; i < 4; ++i)
        put(&i, 4);
    return s;
}

} // namespace

TEST_CASE("obj: reads polygons, negative indices and v/t/n corners")
{
    ImportReport report;
    Mesh m = parse("poly.obj",
                   "# a quad and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
                   "f 1/1/1 2/1/1 3/1/1 4/1/1\nv 2 2 2\nf -5//1 -3//1 -1//1\nl 1 2\n",
                   &report);
    CHECK(m.positions.size() == 5);
    REQUIRE(m.triangleCount() == 3);
    CHECK(m.indices == std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 2, 4});
    CHECK(report.format == MeshFormat::Obj);
    CHECK(report.dropped_attributes.size() == 2);
    CHECK(report.warnings.size() == 1); // the line element
}

TEST_CASE("obj: refuses bad indices and coordinates")
{
    requireRefused("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "bad face index");
    requireRefused("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "refers to vertex 4");
    requireRefused("before.obj", "v 0 0 0\nf -1 -2 -3\n", "points before the first vertex");
    requireRefused("nan.obj", "v 0 nan 0\n", "not a finite number");
    requireRefused("short.obj", "v 0 0\n", "three numeric coordinates");
}

TEST_CASE("off: reads the CGAL dialect with comments, colours and polygons")
{
    ImportReport report;
    Mesh m = parse("colour.off",
                   "COFF\n# comment\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n"
                   "0 1 0 9 9 9 255\n4 0 1 2 3 0.5 0.5 0.5\n3 0 2 3\n",
                   &report);
    CHECK(m.positions.size() == 4);
    CHECK(m.triangleCount() == 3);
    CHECK(report.dropped_attributes == std::vector<std::string>{"colours"});

    Mesh inline_counts = parse("inline.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    CHECK(inline_counts.triangleCount() == 1);
}

TEST_CASE("off: refuses impossible counts before allocating")
{
    requireRefused("huge.off", "OFF\n353535235358 6 0\n0 0 0\n", "more than the file can hold");
    requireRefused("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "refers to vertex 3 of 3");
    requireRefused("binary.off", "OFF BINARY\n", "binary OFF is not supported");
    requireRefused("truncated.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", "more than the file can hold");
    requireRefused("noface.off", "OFF\n3 1 0\n0.0 0.0 0.0\n1.0 0.0 0.0\n0.0 1.0 0.0\n",
                   "face 0 needs a vertex count");
    requireRefused("shortvertex.off", "OFF\n3 1 0\n0.0 0.0 0.0\n1.0 0.0\n0.0 1.0 0.0 \n3 0 1 2\n",
                   "vertex 1 needs three numeric coordinates");
}

TEST_CASE("ply: ascii with mixed property types and extra elements")
{
    ImportReport report;
    Mesh m =
        parse("ascii.ply",
              "ply\nformat ascii 1.0\ncomment test\nelement vertex 3\nproperty float x\nproperty double y\n"
              "property int z\nproperty uchar red\nelement face 1\nproperty list uchar uint vertex_index\n"
              "element edge 1\nproperty int v1\nproperty int v2\nend_header\n"
              "0 0 0 1\n1 0 0 2\n0 1.5 7 3\n3 0 1 2\n0 1\n",
              &report);
    REQUIRE(m.positions.size() == 3);
    CHECK(m.positions[2] == glm::vec3(0, 1.5f, 7));
    CHECK(m.triangleCount() == 1);
    CHECK(report.warnings.size() == 1); // the edge element
}

TEST_CASE("ply: an element without properties is skipped, whatever count it announces")
{
    // Its rows hold nothing: none is read (reading 2^64 - 1 empty rows would never end).
    for (const char* format : {"ascii", "binary_little_endian"})
    {
        CAPTURE(format);
        std::string body = std::string("ply\nformat ") + format +
                           " 1.0\nelement nothing 18446744073709551615\nelement vertex 3\nproperty float x\n"
                           "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
                           "vertex_indices\nend_header\n";
        if (std::string(format) == "ascii")
            body += "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        else
        {
            for (float v : {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f})
                body.append(reinterpret_cast<const char*>(&v), sizeof(v));
            body += char(3);
            for (int32_t i : {0, 1, 2})
                body.append(reinterpret_cast<const char*>(&i), sizeof(i));
        }
        const Mesh m = parse("nothing.ply", body);
        CHECK(m.positions.size() == 3);
        CHECK(m.triangleCount() == 1);
    }
}

TEST_CASE("ply: unknown header lines are warned about one by one up to 16, then counted")
{
    // A header of a million junk lines held a 100-byte warning for each (a review).
    std::string text = "ply\nformat ascii 1.0\n";
    for (int i = 0; i < 1000; ++i)
        text += "junk\n";
    text +=
        "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    const PlyFile ply = parsePly(text, "junk.ply");
    REQUIRE(ply.warnings.size() == 17);
    CHECK(ply.warnings[0] == "junk.ply:3: ignored unknown header line starting 'junk'");
    CHECK(ply.warnings[16] == "junk.ply: ignored 984 more unknown header lines");
    CHECK(ply.element("face")->count == 1);
}

TEST_CASE("ply: a selection keeps only the wanted properties, and the others are still checked")
{
    // A scan's attributes and extra elements used to be held as doubles: eight bytes for every
    // value, several times the file.
    auto file = [](bool binary, const std::string& tail)
    {
        std::string text = std::string("ply\nformat ") + (binary ? "binary_little_endian" : "ascii") +
                           " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "property uchar red\nelement edge 2\nproperty int a\nproperty int b\n"
                           "element face 1\nproperty list uchar int vertex_indices\n"
                           "property list uchar float texcoord\nend_header\n";
        return text + tail;
    };
    std::string ascii = file(false, "0 0 0 7\n1 0 0 7\n0 1 0 7\n0 1\n1 2\n3 0 1 2 2 0.5 0.5\n");
    std::string binary = file(true, "");
    for (int v = 0; v < 3; ++v)
    {
        const float p[3] = {v == 1 ? 1.0f : 0.0f, v == 2 ? 1.0f : 0.0f, 0.0f};
        binary.append(reinterpret_cast<const char*>(p), 12);
        binary.push_back(7);
    }
    const int32_t edges[4] = {0, 1, 1, 2};
    binary.append(reinterpret_cast<const char*>(edges), 16);
    const int32_t face[3] = {0, 1, 2};
    const float uv[2] = {0.5f, 0.5f};
    binary.push_back(3);
    binary.append(reinterpret_cast<const char*>(face), 12);
    binary.push_back(2);
    binary.append(reinterpret_cast<const char*>(uv), 8);

    const PlySelection wanted{{"vertex.x", "vertex.y", "vertex.z", "face.vertex_indices"}};
    for (const std::string& data : {ascii, binary})
    {
        CAPTURE(data.size());
        const PlyFile all = parsePly(data, "all.ply");
        CHECK(all.element("edge")->property("b")->values == std::vector<double>{1, 2});
        CHECK(all.element("face")->property("texcoord")->values.size() == 2);
        const PlyFile some = parsePly(data, "some.ply", wanted);
        CHECK(some.element("vertex")->property("y")->values == std::vector<double>{0, 0, 1});
        CHECK(some.element("vertex")->property("y")->stored);
        CHECK(some.element("face")->property("vertex_indices")->values == std::vector<double>{0, 1, 2});
        CHECK(some.element("face")->property("vertex_indices")->offsets == std::vector<size_t>{0, 3});
        for (const char* name : {"red"})
        {
            CHECK(!some.element("vertex")->property(name)->stored);
            CHECK(some.element("vertex")->property(name)->values.empty());
        }
        CHECK(some.element("edge")->property("a")->values.empty());
        CHECK(some.element("face")->property("texcoord")->values.empty());
        CHECK(some.element("face")->property("texcoord")->offsets.empty());
        // The unwanted parts are still read: cut inside them (the last list, the edges), the file
        // is refused.
        const bool is_ascii = data == ascii;
        const size_t in_edges = is_ascii ? data.find("0 1\n1") + 5 : data.size() - 26;
        for (size_t cut : {data.size() - 4, in_edges})
            CHECK_THROWS_WITH_AS(parsePly(data.substr(0, cut), "cut.ply", wanted),
                                 doctest::Contains("cut.ply"), Error);
    }
    // Reading the body again into the same header replaces what the first read kept.
    PlyFile twice = parsePlyHeader(binary, "twice.ply");
    parsePlyBody(binary, "twice.ply", twice, wanted);
    parsePlyBody(binary, "twice.ply", twice);
    CHECK(twice.element("vertex")->property("x")->values == std::vector<double>{0, 1, 0});
    CHECK(twice.element("face")->property("vertex_indices")->offsets == std::vector<size_t>{0, 3});
    CHECK(twice.element("edge")->property("a")->values == std::vector<double>{0, 1});
    // A bad value in an unwanted property is still a bad file.
    std::string bad = ascii;
    bad.replace(bad.find("0 1\n1 2"), 3, "0 x");
    CHECK_THROWS_WITH_AS(parsePly(bad, "bad.ply", wanted),
                         doctest::Contains("bad value 'x' for property 'b'"), Error);
    // The mesh reader keeps positions and faces only, and reads the same mesh.
    ImportReport report;
    const Mesh mesh = parsePlyMesh(binary, "mesh.ply", report);
    CHECK(mesh.positions.size() == 3);
    CHECK(mesh.indices == std::vector<uint32_t>{0, 1, 2});
    CHECK(sameMesh(mesh, parse("ascii.ply", ascii)));
}

TEST_CASE("ply: binary little and big endian read the same mesh")
{
    Mesh le = parse("le.ply", binaryPly(false));
    Mesh be = parse("be.ply", binaryPly(true));
    REQUIRE(le.positions.size() == 4);
    CHECK(le.positions[2] == glm::vec3(1, 1, -3));
    CHECK(le.triangleCount() == 2);
    CHECK(sameMesh(le, be));
}

TEST_CASE("ply: refuses every truncation of a binary file")
{
    std::string full = binaryPly(false);
    size_t header = full.find("end_header\n") + 11;
    for (size_t length = 0; length < full.size(); ++length)
    {
        std::string path = writeTemp("cut.ply", full.substr(0, length));
        CHECK_THROWS_AS(readMesh(path), Error);
    }
    CHECK(header < full.size());
}

TEST_CASE("ply: refuses malformed headers and data")
{
    requireRefused("nomagic.ply", "plx\n", "not a PLY file");
    requireRefused("noformat.ply", "ply\nelement vertex 0\nend_header\n", "no format line");
    requireRefused("badtype.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n",
                   "unknown property type");
    requireRefused("huge.ply",
                   "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                   "property float y\nproperty float z\nend_header\n",
                   "file is truncated");
    requireRefused("index.ply",
                   "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                   "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                   "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n",
                   "refers to vertex 5 of 3");
    requireRefused("noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
                   "lacks scalar x, y and z");
    requireRefused("range.ply",
                   "ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar x\nproperty uchar y\n"
                   "property uchar z\nend_header\n1 2 300\n",
                   "bad value '300'");
    // Binary lists: the file ending inside one, and a negative length.
    const std::string binary_face =
        "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\n"
        "property list char int vertex_indices\nend_header\n";
    requireRefused("shortlist.ply", binary_face + std::string("\x03\x00\x00\x00\x00", 5),
                   "file ends inside list 'vertex_indices' of element 'face' row 0 (3 entries announced)");
    requireRefused("negativelist.ply", binary_face + std::string("\xff", 1),
                   "list 'vertex_indices' of element 'face' row 0 has a negative length");
}

TEST_CASE("gltf: reads strips, fans, sparse accessors and node transforms")
{
    // A unit quad in the xy plane written by our encoder reads back unchanged.
    Mesh quad;
    quad.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    quad.indices = {0, 1, 2, 2, 1, 3};
    std::string glb = encodeGltf(quad, true);
    Mesh round = parse("quad.glb", glb);
    CHECK(sameMesh(round, quad));

    // Hand-written glTF over one buffer: the quad's 4 positions, strip indices 0 1 2 3, fan
    // indices 0 1 3 2 (ubyte), and a sparse override of vertex 2. The strip's node is translated,
    // the fan's node mirrored (which must flip the winding back), and the sparse mesh's node is a
    // child of the mirrored one.
    std::string buffer;
    auto putFloat = [&](float f)
    {
        buffer.append(reinterpret_cast<const char*>(&f), 4);
    };
    for (const glm::vec3& p : quad.positions)
        putFloat(p.x), putFloat(p.y), putFloat(p.z);
    buffer += std::string("\x00\x01\x02\x03", 4);
    buffer += std::string("\x00\x01\x03\x02", 4); // fan order of the same quad
    buffer += std::string("\x02\x00\x00\x00", 4); // sparse index 2 (uint)
    putFloat(0), putFloat(2), putFloat(0);        // sparse value: vertex 2 moves to (0, 2, 0)
    static const char* kBase64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string b64;
    for (size_t i = 0; i < buffer.size(); i += 3)
    {
        uint32_t v = uint32_t(uint8_t(buffer[i])) << 16;
        if (i + 1 < buffer.size())
            v |= uint32_t(uint8_t(buffer[i + 1])) << 8;
        if (i + 2 < buffer.size())
            v |= uint32_t(uint8_t(buffer[i + 2]));
        b64 += kBase64[(v >> 18) & 63];
        b64 += kBase64[(v >> 12) & 63];
        b64 += i + 1 < buffer.size() ? kBase64[(v >> 6) & 63] : '=';
        b64 += i + 2 < buffer.size() ? kBase64[v & 63] : '=';
    }
    std::string json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],
      "nodes":[{"mesh":0,"translation":[10,0,0]},{"mesh":1,"scale":[-1,1,1],"children":[2]},{"mesh":2,"translation":[0,0,5]}],
      "buffers":[{"byteLength":)" +
                       std::to_string(buffer.size()) + R"(,"uri":"data:application/octet-stream;base64,)" +
                       b64 + R"("}],
      "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":4},
                     {"buffer":0,"byteOffset":52,"byteLength":4},{"buffer":0,"byteOffset":56,"byteLength":4},
                     {"buffer":0,"byteOffset":60,"byteLength":12}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                   {"bufferView":1,"componentType":5121,"count":4,"type":"SCALAR"},
                   {"bufferView":0,"componentType":5126,"count":4,"type":"VEC3",
                    "sparse":{"count":1,"indices":{"bufferView":3,"componentType":5125},"values":{"bufferView":4}}},
                   {"bufferView":2,"componentType":5121,"count":4,"type":"SCALAR"}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":5}]},
                {"primitives":[{"attributes":{"POSITION":0},"indices":3,"mode":6},{"attributes":{"POSITION":0},"mode":1}]},
                {"primitives":[{"attributes":{"POSITION":2,"NORMAL":0}}]}]})";
    ImportReport report;
    Mesh m = parse("hand.gltf", json, &report);
    CHECK(report.primitives == 3);
    CHECK(report.warnings.size() == 2); // the LINES primitive, and 4 list vertices (not a multiple of 3)
    CHECK(report.dropped_attributes == std::vector<std::string>{"normals"});
    MeshReport r = analyzeMesh(m);
    CHECK(r.misoriented_edges == 0);
    // strip: 2 triangles, fan: 2 triangles, plain list of 4 vertices without indices: 1 triangle
    CHECK(m.triangleCount() == 5);
    // The strip sits at x in [10, 11], the mirrored fan at x in [-1, 0]; the sparse vertex is at y = 2.
    CHECK(r.bounds.min.x == doctest::Approx(-1));
    CHECK(r.bounds.max.x == doctest::Approx(11));
    CHECK(r.bounds.max.y == doctest::Approx(2));
    // Every triangle of the strip and the mirrored fan faces +z, as the source quad does.
    for (size_t t = 0; t < 4; ++t)
    {
        glm::vec3 a = m.positions[m.indices[t * 3]], b = m.positions[m.indices[t * 3 + 1]],
                  c = m.positions[m.indices[t * 3 + 2]];
        CHECK(glm::cross(b - a, c - a).z > 0.0f);
    }
}

TEST_CASE("gltf: refuses out-of-range references with the file named")
{
    const std::string head =
        R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],)";
    requireRefused("view.gltf", head + R"("bufferViews":[{"buffer":0,"byteLength":12}],
                   "accessors":[{"bufferView":0,"componentType":5126,"count":2,"type":"VEC3"}],
                   "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]})",
                   "runs past the end of its buffer view");
    requireRefused("stride.gltf", head + R"("bufferViews":[{"buffer":0,"byteLength":12,"byteStride":4}],
                   "accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3"}],
                   "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]})",
                   "");
    requireRefused("type.gltf", head + R"("bufferViews":[{"buffer":0,"byteLength":12}],
                   "accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC2"}],
                   "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]})",
                   "has the wrong type");
    requireRefused("devzero.gltf",
                   R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"/dev/zero"}]})", "");
    requireRefused("empty.gltf", "", "");
    requireRefused("braces.gltf", "{}", "not a glTF file: no \"asset\" object");
    requireRefused(
        "datauri.gltf",
        R"({"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,@@@@",
                   "byteLength":3}]})",
        "data URI is not base64, or does not decode to its byteLength");
}

TEST_CASE("gltf: buffers are read from the file's folder and below, and messages stay short")
{
    // A buffer beside the folder the glTF is in, named through "..": refused, not read.
    const std::string dir = tempDir();
    std::filesystem::create_directories(dir + "/inner");
    writeFileAtomic(dir + "/outside.bin", std::string(12, '\0'));
    writeFileAtomic(dir + "/inner/inside.bin", std::string(12, '\0'));
    const std::string rest = R"(,"bufferViews":[{"buffer":0,"byteLength":12}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"mode":0}]}]})";
    requireRefused("inner/dotdot.gltf",
                   R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"../outside.bin"}])" +
                       rest,
                   "outside the glTF's folder");
    writeFileAtomic(dir + "/inner/ok.gltf",
                    R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"inside.bin"}])" + rest);
    CHECK_NOTHROW(readMesh(dir + "/inner/ok.gltf"));

    // A data URI one byte short of its byteLength: the parser's message quotes the URI, here
    // 40,000 characters of it; the message is cut.
    const std::string data(40000, 'A');
    const std::string text = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":30001,)"
                             R"("uri":"data:application/octet-stream;base64,)" +
                             data + R"("}]})";
    try
    {
        readMesh(writeTemp("long.gltf", text));
        FAIL("accepted a buffer shorter than its byteLength");
    }
    catch (const Error& e)
    {
        CHECK(std::string(e.what()).size() < 600);
    }
}

TEST_CASE("gltf: a GLB container of another version is refused")
{
    const std::string path = tempDir() + "/cube.glb";
    writeMesh(path, test::cube());
    std::string bytes = readFile(path);
    CHECK_NOTHROW(readMesh(path));
    for (char version : {'\1', '\3'})
    {
        bytes[4] = version;
        requireRefused("version.glb", bytes, "GLB container version " + std::to_string(int(version)));
    }
}

TEST_CASE("gltf: a GLB whose chunks run past its end is refused before the parser reads past it")
{
    // The parser's own test of the BIN chunk leaves out the chunk's 8-byte header: a BIN length that
    // reaches the end of the file from the chunk's header passed it, and it read 8 bytes too many
    // (AddressSanitizer, found by a fuzz).
    const std::string path = tempDir() + "/chunks.glb";
    writeMesh(path, test::cube());
    const std::string good = readFile(path);
    CHECK_NOTHROW(readMesh(path));
    auto u32 = [](const std::string& b, size_t at)
    {
        uint32_t x;
        std::memcpy(&x, b.data() + at, 4);
        return x;
    };
    auto set = [](std::string& b, size_t at, uint32_t x)
    {
        std::memcpy(&b[at], &x, 4);
    };
    const uint32_t json_end = 20 + u32(good, 12);
    REQUIRE(json_end + 8 < good.size());

    std::string bytes = good;
    set(bytes, json_end, u32(good, json_end) + 8); // the BIN chunk reaches the end from its header
    requireRefused("bin.glb", bytes, "second chunk of");
    bytes = good;
    set(bytes, 12, uint32_t(good.size()));
    requireRefused("json.glb", bytes, "JSON chunk of");
    bytes = good;
    set(bytes, 8, uint32_t(good.size() + 1));
    requireRefused("length.glb", bytes, "the file has " + std::to_string(good.size()));
    requireRefused("short.glb", good.substr(0, 19), "truncated");
    bytes = good;
    bytes[16] = 'X';
    requireRefused("type.glb", bytes, "first chunk is not JSON");
}

TEST_CASE("gltf: JSON nested thousands of levels deep is refused, not a stack overflow")
{
    // The parser converts "extras" recursively: 20,000 nested arrays in 40 KB overflowed the stack.
    const std::string deep = std::string(20000, '[') + std::string(20000, ']');
    requireRefused("deep.gltf", R"({"asset":{"version":"2.0"},"extras":)" + deep + "}",
                   "JSON nested deeper than 512 levels");
    // Brackets inside strings are text, escaped quotes included.
    const std::string text = R"({"asset":{"version":"2.0","generator":"\"[)" + std::string(5000, '[') +
                             R"("},"scenes":[],"extras":[[[1]]]})";
    try
    {
        readMesh(writeTemp("brackets.gltf", text)); // a file without meshes: refused or empty
    }
    catch (const Error& e)
    {
        CHECK(std::string(e.what()).find("nested deeper") == std::string::npos);
    }
}

TEST_CASE("gltf: a node named again and again is read once, with one warning")
{
    // 100,000 references to one child (and one back to the root) used to queue a matrix each and
    // warn 100,000 times: 25 MB of messages from a 400 KB file.
    std::string children;
    for (int i = 0; i < 100000; ++i)
        children += "1,";
    const std::string json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
      "nodes":[{"children":[)" +
                             children + R"(0]},{"mesh":0}],
      "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,)" +
                             std::string(48, 'A') + R"("}],
      "bufferViews":[{"buffer":0,"byteLength":36}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]})";
    ImportReport report;
    const Mesh m = parse("children.gltf", json, &report);
    CHECK(report.primitives == 1);
    CHECK(m.positions.size() <= 3);
    size_t node_warnings = 0;
    for (const std::string& w : report.warnings)
        if (w.find("a node already read") != std::string::npos)
        {
            ++node_warnings;
            CHECK(w.find("100000 references reach") != std::string::npos);
        }
    CHECK(node_warnings == 1);
}

TEST_CASE("gltf: zeros without data are capped over the whole file, however often an accessor is named")
{
    // An accessor without a buffer view is zeros but for its sparse values: a few hundred bytes can
    // name one of 600,000 elements from any number of primitives. One reading is taken, the second
    // goes past the file's allowance (2^20 such elements in all).
    const std::string accessor =
        R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],
           "bufferViews":[{"buffer":0,"byteLength":12},{"buffer":0,"byteLength":4}],
           "accessors":[{"componentType":5126,"count":600000,"type":"VEC3",
                         "sparse":{"count":1,"indices":{"bufferView":1,"componentType":5125},"values":{"bufferView":0}}}],)";
    const Mesh once =
        parse("zeros_once.gltf", accessor + R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]})");
    CHECK(once.triangleCount() == 200000);
    requireRefused(
        "zeros_twice.gltf",
        accessor +
            R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}},{"attributes":{"POSITION":0}}]}]})",
        "elements without data");
}

TEST_CASE("mesh io: the bunny round-trips through every format exactly")
{
    Mesh bunny = readMesh(test::bunnyPath());
    REQUIRE(bunny.triangleCount() > 60000);
    for (const char* ext : {".obj", ".ply", ".off", ".gltf", ".glb"})
    {
        CAPTURE(ext);
        std::string path = tempDir() + "/bunny" + ext;
        writeMesh(path, bunny);
        Mesh back = readMesh(path);
        CHECK(sameMesh(back, bunny));
        // Writing what was read gives the same bytes: the encoders are deterministic and lossless.
        std::string again = tempDir() + "/again" + ext;
        writeMesh(again, back);
        CHECK(readFile(again) == readFile(path));
    }
}

TEST_CASE("mesh io: welding merges duplicated positions and drops unused vertices")
{
    Mesh soup;
    // Two triangles of a quad as a soup, with -0 on one copy, and one unused vertex.
    soup.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-0.0f, 0, 0}, {1, 1, 0}, {0, 1, 0}, {5, 5, 5}};
    soup.indices = {0, 1, 2, 3, 4, 5};
    CHECK(weldByPosition(soup) == 3);
    CHECK(soup.positions.size() == 4);
    MeshReport r = analyzeMesh(soup);
    CHECK(r.boundary_edges == 4);
    CHECK(r.components == 1);
}

TEST_CASE("mesh io: a failed write leaves no file behind")
{
    std::string dir = tempDir() + "/no-such-dir";
    CHECK_THROWS_AS(writeMesh(dir + "/out.ply", test::cube()), Error);
    CHECK(!std::filesystem::exists(dir));

    // Overwriting keeps the old file until the new one is complete, and leaves no temporary.
    std::string path = tempDir() + "/cube.off";
    writeMesh(path, test::cube());
    writeMesh(path, test::cube(2.0f));
    size_t files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(tempDir()))
        files += entry.path().filename().string().find(".tmp") != std::string::npos;
    CHECK(files == 0);
    CHECK(computeBounds(readMesh(path)).max == glm::vec3(2, 2, 2));
    CHECK_THROWS_AS(writeMesh(tempDir() + "/cube.xyz", test::cube()), Error);

    // Several files at once: all or none. The last cannot be written, so the first two, new and
    // old, stay as they were.
    const std::string set = tempDir() + "/set";
    std::filesystem::create_directories(set);
    writeFileAtomic(set + "/old.txt", "old");
    CHECK_THROWS_WITH_AS(
        writeFilesAtomic(
            {{set + "/new.txt", "new"}, {set + "/old.txt", "replaced"}, {set + "/none/x.txt", "x"}}),
        doctest::Contains("none/x.txt"), Error);
    CHECK(!std::filesystem::exists(set + "/new.txt"));
    CHECK(readFile(set + "/old.txt") == "old");
    size_t left = 0;
    for (const auto& entry : std::filesystem::directory_iterator(set))
        left += entry.is_regular_file() ? 1 : 0;
    CHECK(left == 1);
    writeFilesAtomic({{set + "/new.txt", "new"}, {set + "/old.txt", "replaced"}});
    CHECK(readFile(set + "/new.txt") == "new");
    CHECK(readFile(set + "/old.txt") == "replaced");
}

TEST_CASE("mesh io: unknown extensions are sniffed, directories refused")
{
    Mesh m = parse("cube.data", encodePly(test::cube()));
    CHECK(m.triangleCount() == 12);
    requireRefused("text.txt", "hello", "unsupported file format");
    CHECK_THROWS_WITH_AS(readMesh(tempDir()), doctest::Contains("not a regular file"), Error);
    CHECK_THROWS_WITH_AS(readMesh(tempDir() + "/missing.obj"), doctest::Contains("No such file"), Error);
}
