// Command-line parsing for the wavelod tool: positional arguments and --options, with the set of
// accepted options declared by each command so that a typo is an error, not a silent default.
#pragma once

#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace wavelod::cli
{

// A mistake on the command line: the tool prints the message and the command's usage, exit 2.
class UsageError : public std::runtime_error
{
public:
    explicit UsageError(const std::string& message) : std::runtime_error(message) {}
};

class Args
{
public:
    // flags take no value (--json); options take one (--samples N or --samples=N).
    Args(const std::vector<std::string>& argv, const std::set<std::string>& flags,
         const std::set<std::string>& options);

    const std::vector<std::string>& positional() const { return positional_; }
    bool flag(const std::string& name) const { return flags_.count(name) != 0; }
    bool has(const std::string& name) const { return options_.count(name) != 0; }
    std::string option(const std::string& name, const std::string& fallback = "") const;
    size_t sizeOption(const std::string& name, size_t fallback, size_t min, size_t max) const;
    // A number in [min, max], or in (min, max] when above_min (for options where 0 would mean
    // "no limit" to the library but a person writing 0 means "none at all").
    double doubleOption(const std::string& name, double fallback, double min, double max,
                        bool above_min = false) const;

    void expectPositional(size_t count, const char* what) const;

private:
    void set(const std::string& name, const std::string& value);

    std::vector<std::string> positional_;
    std::set<std::string> flags_;
    std::map<std::string, std::string> options_;
};

} // namespace wavelod::cli
