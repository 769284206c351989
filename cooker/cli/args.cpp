#include "args.h"
#include "commands.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace wavelod::cli
{

Args::Args(const std::vector<std::string>& argv, const std::set<std::string>& flags,
           const std::set<std::string>& options)
{
    bool only_positional = false;
    for (size_t i = 0; i < argv.size(); ++i)
    {
        const std::string& arg = argv[i];
        // Single-letter options: -o OUT.
        if (!only_positional && arg.size() == 2 && arg[0] == '-' && arg[1] != '-' &&
            options.count(arg.substr(1)))
        {
            if (i + 1 >= argv.size())
                throw UsageError(arg + " needs a value");
            set(arg.substr(1), argv[++i]);
            continue;
        }
        if (only_positional || arg.size() < 2 || arg.compare(0, 2, "--") != 0)
        {
            if (!only_positional && arg.size() >= 2 && arg[0] == '-' && arg != "-")
                throw UsageError("unknown option '" + arg + "'");
            positional_.push_back(arg);
            continue;
        }
        if (arg == "--")
        {
            only_positional = true;
            continue;
        }
        std::string name = arg.substr(2), value;
        size_t eq = name.find('=');
        bool inline_value = eq != std::string::npos;
        if (inline_value)
        {
            value = name.substr(eq + 1);
            name = name.substr(0, eq);
        }
        if (flags.count(name))
        {
            if (inline_value)
                throw UsageError("--" + name + " takes no value");
            flags_.insert(name);
        }
        else if (options.count(name))
        {
            if (!inline_value)
            {
                if (i + 1 >= argv.size())
                    throw UsageError("--" + name + " needs a value");
                value = argv[++i];
            }
            set(name, value);
        }
        else
            throw UsageError("unknown option '--" + name + "'");
    }
}

// An option given twice is a mistake, not an override ("-o a.obj -o b.obj"); -o and --output
// are one option.
void Args::set(const std::string& name, const std::string& value)
{
    const bool output = name == "o" || name == "output";
    if (options_.count(name) || (output && (options_.count("o") || options_.count("output"))))
        throw UsageError("--" + name + " is given twice");
    options_[name] = value;
}

std::string Args::option(const std::string& name, const std::string& fallback) const
{
    auto it = options_.find(name);
    return it == options_.end() ? fallback : it->second;
}

size_t Args::sizeOption(const std::string& name, size_t fallback, size_t min, size_t max) const
{
    auto it = options_.find(name);
    if (it == options_.end())
        return fallback;
    const std::string& s = it->second;
    unsigned long long value = 0;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (ec != std::errc() || ptr != s.data() + s.size() || value < min || value > max)
        throw UsageError("--" + name + " must be an integer from " + std::to_string(min) + " to " +
                         std::to_string(max) + ", not '" + s + "'");
    return size_t(value);
}

double Args::doubleOption(const std::string& name, double fallback, double min, double max,
                          bool above_min) const
{
    auto it = options_.find(name);
    if (it == options_.end())
        return fallback;
    const std::string& s = it->second;
    double value = 0;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    const bool low = above_min ? !(value > min) : value < min;
    if (ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(value) || low || value > max)
        throw UsageError("--" + name + " must be a number " + (above_min ? "above " : "from ") +
                         formatNumber(min) + (above_min ? " and at most " : " to ") + formatNumber(max) +
                         ", not '" + s + "'");
    return value;
}

void Args::expectPositional(size_t count, const char* what) const
{
    if (positional_.size() != count)
        throw UsageError(std::string("expected ") + what);
}

} // namespace wavelod::cli
