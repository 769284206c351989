// A minimal streaming JSON writer for the CLI's --json output (objects, arrays, numbers, strings,
// booleans, null), so that pipelines get one well-formed document per command.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace wavelod
{

class JsonWriter
{
public:
    JsonWriter& beginObject() { return open('{'); }
    JsonWriter& endObject() { return close('}'); }
    JsonWriter& beginArray() { return open('['); }
    JsonWriter& endArray() { return close(']'); }

    JsonWriter& key(std::string_view name)
    {
        separate();
        string(name);
        out_ += ':';
        after_key_ = true;
        return *this;
    }

    JsonWriter& value(std::string_view s)
    {
        separate();
        string(s);
        return *this;
    }
    JsonWriter& value(const char* s) { return value(std::string_view(s)); }
    JsonWriter& value(bool b)
    {
        separate();
        out_ += b ? "true" : "false";
        return *this;
    }
    JsonWriter& value(double d)
    {
        separate();
        if (!std::isfinite(d)) // JSON has no infinity: +inf PSNR of identical meshes is written as null
        {
            out_ += "null";
            return *this;
        }
        char buffer[32];
        std::snprintf(buffer, sizeof(buffer), "%.9g", d);
        out_ += buffer;
        return *this;
    }
    template <typename T, typename = std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>>>
    JsonWriter& value(T i)
    {
        separate();
        out_ += std::to_string(i);
        return *this;
    }
    JsonWriter& null()
    {
        separate();
        out_ += "null";
        return *this;
    }

    template <typename T> JsonWriter& field(std::string_view name, const T& v) { return key(name).value(v); }

    // [x, y, z] of anything with float members x, y, z (glm::vec3).
    template <typename V> JsonWriter& triple(const V& v)
    {
        return beginArray().value(double(v.x)).value(double(v.y)).value(double(v.z)).endArray();
    }

    const std::string& str() const { return out_; }

private:
    JsonWriter& open(char c)
    {
        separate();
        out_ += c;
        first_.push_back(true);
        return *this;
    }
    JsonWriter& close(char c)
    {
        out_ += c;
        first_.pop_back();
        return *this;
    }
    void separate()
    {
        if (after_key_)
        {
            after_key_ = false;
            return;
        }
        if (!first_.empty())
        {
            if (!first_.back())
                out_ += ',';
            first_.back() = false;
        }
    }
    void string(std::string_view s)
    {
        out_ += '"';
        for (char c : s)
        {
            unsigned char u = static_cast<unsigned char>(c);
            if (c == '"' || c == '\\')
            {
                out_ += '\\';
                out_ += c;
            }
            else if (u < 0x20)
            {
                char buffer[8];
                std::snprintf(buffer, sizeof(buffer), "\\u%04x", u);
                out_ += buffer;
            }
            else
                out_ += c;
        }
        out_ += '"';
    }

    std::string out_;
    std::vector<bool> first_;
    bool after_key_ = false;
};

} // namespace wavelod
