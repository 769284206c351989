#include "range_image.h"

#include "bvh.h"
#include "error.h"
#include "io/file.h"
#include "io/ply.h"
#include "io/text.h"
#include "parallel.h"
#include "random.h"

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/mat3x3.hpp>

#include <cmath>
#include <cstring>

namespace wavelod
{

size_t RangeImage::validCount() const
{
    size_t n = 0;
    for (uint8_t v : valid)
        n += v != 0;
    return n;
}

// ---- range-grid PLY ----

RangeImage parseRangeGrid(std::string_view data, const std::string& path)
{
    // The header first: its cell count sizes the body's arrays (the PLY reader's list offsets
    // take 8 bytes a cell, the image 17, against 1 byte in a binary file), so it is checked
    // before the body is read. The body keeps only what the image is made of.
    RangeImage image;
    PlyFile ply = parsePlyHeader(data, path);
    bool have_cols = false, have_rows = false;
    for (const std::string& info : ply.obj_info)
    {
        std::string_view line = info;
        std::string_view key = takeToken(line);
        uint64_t value = 0;
        if (key == "num_cols" || key == "num_rows")
        {
            if (!parseNumber(takeToken(line), value) || value == 0 || value > (1u << 16))
                fail(path, "bad obj_info " + std::string(key));
            (key == "num_cols" ? image.cols : image.rows) = uint32_t(value);
            (key == "num_cols" ? have_cols : have_rows) = true;
        }
    }
    if (!have_cols || !have_rows)
        fail(path, "not a range grid (no obj_info num_cols / num_rows)");
    // Pointers into the header's elements: reading the body fills them in place.
    const PlyElement* vertex = ply.element("vertex");
    const PlyElement* grid = ply.element("range_grid");
    if (!vertex || !grid)
        fail(path, "not a range grid (needs vertex and range_grid elements)");
    const PlyProperty* xyz[3];
    if (!scalarPositions(*vertex, xyz))
        fail(path, "range grid vertices lack scalar x, y and z");
    const PlyProperty* cells = grid->property("vertex_indices");
    if (!cells || !cells->is_list)
        fail(path, "range_grid lacks its vertex_indices list");
    if (cells->type == PlyType::Float32 || cells->type == PlyType::Float64)
        fail(path, "range_grid vertex_indices must have an integer type");
    const uint64_t cell_count = uint64_t(image.rows) * image.cols; // 2^32 at most: not in a 32-bit size_t
    if (cell_count > kMaxRangeGridCells)
        fail(path, "range grid of " + std::to_string(image.rows) + " x " + std::to_string(image.cols) +
                       " cells has more than the " + std::to_string(kMaxRangeGridCells) +
                       " (8192 x 8192) a range grid may have");
    if (grid->count != cell_count)
        fail(path, "range_grid has " + std::to_string(grid->count) + " cells, not rows x cols = " +
                       std::to_string(image.rows) + " x " + std::to_string(image.cols));

    parsePlyBody(data, path, ply,
                 {{"vertex.x", "vertex.y", "vertex.z", "vertex.confidence", "range_grid.vertex_indices"}});
    const PlyProperty *x = xyz[0], *y = xyz[1], *z = xyz[2];
    const PlyProperty* confidence = vertex->property("confidence");
    const size_t count = grid->count;
    image.points.assign(count, glm::vec3(0.0f));
    image.valid.assign(count, 0);
    if (confidence && !confidence->is_list)
        image.confidence.assign(count, 0.0f);
    for (size_t cell = 0; cell < count; ++cell)
    {
        size_t begin = cells->offsets[cell], end = cells->offsets[cell + 1];
        if (end == begin)
            continue;
        if (end - begin > 1)
            fail(path, "range_grid cell " + std::to_string(cell) + " lists " + std::to_string(end - begin) +
                           " points (at most one)");
        const double index = cells->values[begin]; // an integer: the list's type is integral
        if (index < 0 || index >= double(vertex->count))
            fail(path, "range_grid cell " + std::to_string(cell) + " refers to vertex " +
                           std::to_string(int64_t(index)) + " of " + std::to_string(vertex->count));
        size_t v = size_t(index);
        glm::vec3 p(float(x->values[v]), float(y->values[v]), float(z->values[v]));
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            fail(path, "range grid vertex " + std::to_string(v) + " is not a finite point");
        image.points[cell] = p;
        image.valid[cell] = 1;
        if (!image.confidence.empty())
        {
            // A weight of the integration: infinity or NaN would swamp or poison every voxel near it.
            const float c = float(confidence->values[v]);
            if (!std::isfinite(c))
                fail(path, "range grid vertex " + std::to_string(v) +
                               " has a confidence that is not a finite number");
            image.confidence[cell] = c;
        }
    }
    return image;
}

RangeImage readRangeGrid(const std::string& path)
{
    return parseRangeGrid(readFile(path), path);
}

std::string encodeRangeGrid(const RangeImage& image, bool binary)
{
    const size_t count = size_t(image.rows) * image.cols;
    const bool has_confidence = !image.confidence.empty();
    size_t valid = image.validCount();
    std::string out = std::string("ply\nformat ") + (binary ? "binary_little_endian" : "ascii") +
                      " 1.0\ncomment written by wavelod\nobj_info num_cols " + std::to_string(image.cols) +
                      "\nobj_info num_rows " + std::to_string(image.rows) + "\nelement vertex " +
                      std::to_string(valid) + "\nproperty float x\nproperty float y\nproperty float z\n" +
                      (has_confidence ? "property float confidence\n" : "") + "element range_grid " +
                      std::to_string(count) + "\nproperty list uchar int vertex_indices\nend_header\n";
    char buffer[160];
    for (size_t i = 0; i < count; ++i)
    {
        if (!image.valid[i])
            continue;
        const glm::vec3& p = image.points[i];
        if (binary)
        {
            float values[4] = {p.x, p.y, p.z, has_confidence ? image.confidence[i] : 0.0f};
            out.append(reinterpret_cast<const char*>(values), has_confidence ? 16 : 12);
        }
        else
        {
            int n = has_confidence ? std::snprintf(buffer, sizeof(buffer), "%.9g %.9g %.9g %.9g\n", p.x, p.y,
                                                   p.z, image.confidence[i])
                                   : std::snprintf(buffer, sizeof(buffer), "%.9g %.9g %.9g\n", p.x, p.y, p.z);
            out.append(buffer, size_t(n));
        }
    }
    int32_t next = 0;
    for (size_t i = 0; i < count; ++i)
    {
        if (binary)
        {
            out += char(image.valid[i] ? 1 : 0);
            if (image.valid[i])
            {
                out.append(reinterpret_cast<const char*>(&next), 4);
                ++next;
            }
        }
        else if (image.valid[i])
            out += "1 " + std::to_string(next++) + "\n";
        else
            out += "0\n";
    }
    return out;
}

// ---- .conf ----

namespace
{

Pose parsePose(std::string_view& line, const std::string& where)
{
    float v[7];
    for (float& x : v)
        if (!parseNumber(takeToken(line), x) || !std::isfinite(x))
            fail(where, "a pose needs seven numbers: tx ty tz qi qj qk qr");
    // Normalised in double: in float the length of (1e20, 0, 0, 1) overflows and the quaternion
    // came out as zero, and a small one such as (0, 0, 0, 1e-20) underflowed to "zero".
    const glm::dquat q(v[6], v[3], v[4], v[5]);
    const double len = glm::length(q);
    if (!(len > 0.0))
        fail(where, "the pose's quaternion is zero");
    Pose pose;
    pose.translation = glm::vec3(v[0], v[1], v[2]);
    pose.rotation = glm::quat(q / len);
    return pose;
}

std::string formatPose(const Pose& p)
{
    char buffer[256];
    std::snprintf(buffer, sizeof(buffer), "%.9g %.9g %.9g %.9g %.9g %.9g %.9g", p.translation.x,
                  p.translation.y, p.translation.z, p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w);
    return buffer;
}

std::string directoryOf(const std::string& path)
{
    size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

} // namespace

ScanSet readScanConf(const std::string& path)
{
    std::string text = readFile(path);
    TextCursor cursor(text);
    ScanSet scans;
    std::vector<FileIdentity> identities; // per entry of scans.files
    const std::string dir = directoryOf(path);
    while (!cursor.atEnd())
    {
        const std::string where = path + ":" + std::to_string(cursor.line());
        std::string_view line = cursor.nextLine();
        std::string_view keyword = takeToken(line);
        if (keyword.empty() || keyword.front() == '#')
            continue;
        // Nothing may follow a pose: a line with more numbers is not the line its writer meant.
        auto expectEnd = [&](std::string_view rest)
        {
            const std::string_view extra = takeToken(rest);
            if (!extra.empty() && extra.front() != '#')
                fail(where, "unexpected '" + std::string(extra.substr(0, 32)) + "' after the pose");
        };
        if (keyword == "camera")
        {
            scans.camera = parsePose(line, where);
            scans.has_camera = true;
            expectEnd(line);
        }
        else if (keyword == "bmesh")
        {
            std::string file(takeToken(line));
            if (file.empty())
                fail(where, "bmesh needs a file name");
            if (file.find('\0') != std::string::npos)
                fail(where, "the bmesh file name holds a NUL byte");
            Pose pose = parsePose(line, where);
            expectEnd(line);
            const std::string grid_path = file.front() == '/' ? file : dir + "/" + file;
            // The same file twice is not two scans, and a .conf of many lines naming one big grid
            // would hold a copy per line (50 lines naming a 1 MB grid took 716 MB).
            const FileIdentity identity = fileIdentity(grid_path);
            for (size_t i = 0; i < scans.files.size(); ++i)
                if (scans.files[i] == file || identity == identities[i])
                    fail(where, scans.files[i] == file ? "'" + file + "' is listed twice"
                                                       : "'" + file + "' is the same file as '" +
                                                             scans.files[i] + "', listed before");
            RangeImage image;
            try
            {
                image = readRangeGrid(grid_path);
            }
            catch (const Error& e)
            {
                throw Error(where + ": " + e.what()); // which line of the .conf named it
            }
            image.pose = pose;
            identities.push_back(identity);
            scans.files.push_back(file);
            scans.images.push_back(std::move(image));
        }
        else
            fail(where, "unknown .conf line '" + std::string(keyword.substr(0, 32)) +
                            "' (expected camera or bmesh)");
    }
    if (scans.images.empty())
        fail(path, "the .conf lists no range images (bmesh lines)");
    return scans;
}

std::string writeScanSet(const std::string& dir, const std::string& name, const ScanSet& scans)
{
    // All the files or none: a failure half way (a full disk) must not leave new scans beside an
    // old .conf that lists them with old poses.
    std::string conf;
    if (scans.has_camera)
        conf += "camera " + formatPose(scans.camera) + "\n";
    std::vector<std::pair<std::string, std::string>> files;
    for (size_t i = 0; i < scans.images.size(); ++i)
    {
        files.push_back({dir + "/" + scans.files[i], encodeRangeGrid(scans.images[i], true)});
        conf += "bmesh " + scans.files[i] + " " + formatPose(scans.images[i].pose) + "\n";
    }
    const std::string path = dir + "/" + name + ".conf";
    files.push_back({path, conf});
    writeFilesAtomic(files);
    return path;
}

// ---- the virtual scanner ----

std::vector<ScanView> paperViews()
{
    return {{"front", 0, 0}, {"left90", -90, 0}, {"right45", 45, 0}};
}

std::vector<ScanView> ringViews(int count)
{
    std::vector<ScanView> views;
    for (int i = 0; i < count; ++i)
        views.push_back(
            {"ring" + std::to_string(i), 360.0f * float(i) / float(count), i % 2 ? -25.0f : 25.0f});
    return views;
}

std::vector<ScanView> parseViews(const std::string& list)
{
    std::vector<ScanView> views;
    size_t start = 0;
    while (start <= list.size())
    {
        size_t comma = list.find(',', start);
        std::string name = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        start = comma == std::string::npos ? list.size() + 1 : comma + 1;
        if (name.empty())
            throw Error("an empty view name in '" + list.substr(0, 64) + "'");
        for (const ScanView& v : views)
            if (v.name == name)
                throw Error("view '" + name + "' is listed twice (its scan would count twice)");
        auto angle = [&](const char* prefix, float& out)
        {
            size_t n = std::strlen(prefix);
            return name.compare(0, n, prefix) == 0 && parseNumber(std::string_view(name).substr(n), out);
        };
        float a = 0;
        if (name == "front")
            views.push_back({name, 0, 0});
        else if (name == "back")
            views.push_back({name, 180, 0});
        else if (name == "top")
            views.push_back({name, 0, 90});
        else if (name == "bottom")
            views.push_back({name, 0, -90});
        else if (angle("left", a))
            views.push_back({name, -a, 0});
        else if (angle("right", a))
            views.push_back({name, a, 0});
        else if (angle("up", a))
            views.push_back({name, 0, a});
        else if (angle("down", a))
            views.push_back({name, 0, -a});
        else
            throw Error("unknown view '" + name +
                        "' (front, back, top, bottom, leftDEG, rightDEG, upDEG, downDEG)");
    }
    if (views.empty())
        throw Error("no views given");
    return views;
}

namespace
{

// In (0, 1): the logarithm of the Box-Muller transform needs it above zero.
double unit(uint64_t bits)
{
    return unitDouble(bits) + 0.5 / 9007199254740992.0;
}

// The scanner's rotation: local -z looks at the object, local +y is as close to world +y as the
// view allows (world -z for views from straight above or below).
glm::quat viewRotation(const glm::vec3& back) // back: unit vector from the object to the scanner
{
    glm::vec3 up =
        std::fabs(back.y) > 0.999f ? glm::vec3(0, 0, back.y > 0 ? -1.0f : 1.0f) : glm::vec3(0, 1, 0);
    glm::vec3 x = glm::normalize(glm::cross(up, back));
    glm::vec3 y = glm::cross(back, x);
    return glm::quat_cast(glm::mat3(x, y, back));
}

} // namespace

ScanSet scanMesh(const Mesh& mesh, const std::vector<ScanView>& views, const ScanOptions& options)
{
    if (mesh.triangleCount() == 0)
        throw Error("the mesh has no triangles to scan");
    if (options.width == 0 || options.height == 0)
        throw Error("the scan resolution must be at least 1 x 1");
    const Bounds bounds = computeBounds(mesh);
    const glm::vec3 centre = (bounds.min + bounds.max) * 0.5f;
    const float radius = std::max(float(bounds.diagonal()) * 0.5f, 1e-30f);
    const float distance = std::max(options.distance, 1.01f) * radius;
    const float tan_half =
        std::tan(std::asin(radius / distance)); // the bounding sphere fills the smaller side
    const float aspect = float(options.width) / float(options.height);
    const float tan_x = aspect >= 1.0f ? tan_half * aspect : tan_half;
    const float tan_y = aspect >= 1.0f ? tan_half : tan_half / aspect;
    TriangleBvh bvh(mesh);

    ScanSet scans;
    for (size_t view_index = 0; view_index < views.size(); ++view_index)
    {
        const ScanView& view = views[view_index];
        const float az = glm::radians(view.azimuth), el = glm::radians(view.elevation);
        const glm::vec3 back(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
        RangeImage image;
        image.cols = options.width;
        image.rows = options.height;
        image.pose.rotation = viewRotation(back);
        image.pose.translation = centre + back * distance;
        const size_t count = size_t(image.rows) * image.cols;
        image.points.assign(count, glm::vec3(0.0f));
        image.valid.assign(count, 0);

        auto scanRows = [&](uint32_t first_row, uint32_t step) { // rows first_row, first_row + step, ...
            for (uint32_t r = first_row; r < image.rows; r += step)
                for (uint32_t c = 0; c < image.cols; ++c)
                {
                    const size_t i = image.index(r, c);
                    const glm::vec3 local = glm::normalize(
                        glm::vec3((2.0f * (float(c) + 0.5f) / float(image.cols) - 1.0f) * tan_x,
                                  (1.0f - 2.0f * (float(r) + 0.5f) / float(image.rows)) * tan_y, -1.0f));
                    const glm::vec3 direction = image.pose.rotation * local;
                    TriangleBvh::RayHit hit = bvh.raycast(image.pose.translation, direction);
                    if (hit.triangle == UINT32_MAX)
                        continue;
                    uint64_t h = splitmix64(options.seed ^ (uint64_t(view_index) << 40) ^ uint64_t(i));
                    if (options.dropout > 0.0f && unit(h) < double(options.dropout))
                        continue;
                    float t = hit.t;
                    if (options.noise > 0.0f)
                    {
                        // Box-Muller from two more hashed uniforms.
                        double u1 = unit(splitmix64(h)), u2 = unit(splitmix64(h + 1));
                        t += options.noise *
                             float(std::sqrt(-2.0 * std::log(u1)) * std::cos(glm::two_pi<double>() * u2));
                    }
                    image.points[i] = local * t;
                    image.valid[i] = 1;
                }
        };
        runParts(threadCount(0, image.rows), scanRows);

        scans.files.push_back(view.name + ".ply");
        scans.images.push_back(std::move(image));
    }
    return scans;
}

} // namespace wavelod
