// Errors of the cooker: one exception type whose message is a complete, one-line sentence that
// names the file and the problem ("bunny.ply: face 12 refers to vertex 900 of 800"). The CLI
// prints it as it is; nothing else in the cooker throws for bad input.
#pragma once

#include <stdexcept>
#include <string>

namespace wavelod
{

class Error : public std::runtime_error
{
public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws Error("<context>: <message>").
[[noreturn]] inline void fail(const std::string& context, const std::string& message)
{
    throw Error(context.empty() ? message : context + ": " + message);
}

// Runs f; an Error it throws comes back prefixed with the context ("bunny.obj: ...").
template <typename F> auto withContext(const std::string& context, F&& f) -> decltype(f())
{
    try
    {
        return f();
    }
    catch (const Error& e)
    {
        fail(context, e.what());
    }
}

} // namespace wavelod
