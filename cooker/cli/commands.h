// The subcommands of the wavelod tool. Each takes its arguments (after the command name) and
// returns the process exit code; bad input throws Error (exit 1), a bad command line UsageError
// (exit 2).
#pragma once

#include <string>
#include <vector>

namespace wavelod
{
class JsonWriter;
struct DecimateOptions;
struct RegularMeshReport;
struct CookReport;
struct Mesh;
} // namespace wavelod

namespace wavelod::cli
{

struct Command
{
    const char* name;
    const char* summary;
    const char* usage; // the full --help text
    int (*run)(const std::vector<std::string>& args);
};

int runInfo(const std::vector<std::string>& args);
int runConvert(const std::vector<std::string>& args);
int runCompare(const std::vector<std::string>& args);
int runBase(const std::vector<std::string>& args);
int runScan(const std::vector<std::string>& args);
int runMeshFromScans(const std::vector<std::string>& args);
int runRemesh(const std::vector<std::string>& args);
int runCook(const std::vector<std::string>& args);
int runExtract(const std::vector<std::string>& args);

// `info` on a .wlod asset.
int assetInfo(const std::string& path, bool json);

extern const Command kCommands[];
extern const size_t kCommandCount;

// Prints an import's warnings to stderr, one line each.
void printWarnings(const std::vector<std::string>& warnings);
// For the commands that need a surface: one error, before the reader's warnings.
void requireTriangles(const std::string& path, const Mesh& mesh);

// A number as a person writes it: 0.5, 1e-07, 1e+30 (%g).
std::string formatNumber(double x);

// Says on stderr when fewer levels than `asked` were made (the cap on the finest level's
// triangles cut them); 0 asked for means automatic.
void noteLevelsCut(size_t made, int asked, size_t max_triangles);

class Args;

// The base size from --base-triangles N (1 to max_triangles) or --base-ratio R; neither gives the
// cook's default, 1% of the input at most kMaxDefaultBaseTriangles (a ratio given is not capped).
void readBaseTarget(const Args& args, size_t max_triangles, DecimateOptions& options);

// Says on stderr when the regular mesh's check found a level farther from the input than the one
// before (RegularMeshReport::level_rms): with automatic levels that level was left out, with
// --levels it was kept as asked.
void noteLevelsAwayFromInput(const RegularMeshReport& report);

// The check's figures as a JSON field: {"level_rms": [...], "dropped_level": N}.
void levelCheckJson(JsonWriter& j, const RegularMeshReport& report);
// After a cook: a note when the base grew to follow the input (CookOptions::fidelity), a warning
// when even the closest cook is farther than the target.
void noteBaseGrowth(const CookReport& report);

// A one-line progress display on stderr ("base: 42%"), shown only when stderr is a terminal.
class Progress
{
public:
    explicit Progress(const char* stage);
    ~Progress(); // clears the line
    void operator()(double fraction);

private:
    const char* stage_;
    int shown_ = -1;
    bool terminal_;
};

class Args;
// The mesh output path of -o/--output; a UsageError when it is missing or has no known extension.
std::string meshOutputPath(const Args& args);

} // namespace wavelod::cli
