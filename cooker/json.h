// A minimal streaming JSON writer for the CLI's --json output (objects, arrays, numbers, strings,
// booleans, null), so that pipelines get one well-formed document per command.
#pragma once

#include <cmath>
#include <cstdint>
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
    // JSON text is Unicode: bytes that are not UTF-8 (a file name in Latin-1) become U+FFFD, one
    // per byte, so the document always parses.
    void string(std::string_view s)
    {
        out_ += '"';
        for (size_t i = 0; i < s.size();)
        {
            const unsigned char u = static_cast<unsigned char>(s[i]);
            if (u == '"' || u == '\\')
            {
                out_ += '\\';
                out_ += char(u);
                ++i;
            }
            else if (u < 0x20)
            {
                char buffer[8];
                std::snprintf(buffer, sizeof(buffer), "\\u%04x", u);
                out_ += buffer;
                ++i;
            }
            else if (u < 0x80)
            {
                out_ += char(u);
                ++i;
            }
            else
            {
                const size_t length = utf8Length(s.substr(i));
                if (length == 0)
                {
                    out_ += "\xef\xbf\xbd"; // U+FFFD
                    ++i;
                }
                else
                {
                    out_.append(s.substr(i, length));
                    i += length;
                }
            }
        }
        out_ += '"';
    }

    // The length of the well-formed UTF-8 sequence s starts with (its first byte 0x80 or above),
    // or 0 when it is not one: no overlong forms, surrogates or code points past U+10FFFF.
    static size_t utf8Length(std::string_view s)
    {
        const unsigned char b0 = static_cast<unsigned char>(s[0]);
        size_t n;
        uint32_t low; // the smallest code point of that length
        uint32_t cp;
        if (b0 >= 0xC2 && b0 <= 0xDF)
            n = 2, low = 0x80, cp = b0 & 0x1F;
        else if (b0 >= 0xE0 && b0 <= 0xEF)
            n = 3, low = 0x800, cp = b0 & 0x0F;
        else if (b0 >= 0xF0 && b0 <= 0xF4)
            n = 4, low = 0x10000, cp = b0 & 0x07;
        else
            return 0;
        if (s.size() < n)
            return 0;
        for (size_t k = 1; k < n; ++k)
        {
            const unsigned char b = static_cast<unsigned char>(s[k]);
            if ((b & 0xC0) != 0x80)
                return 0;
            cp = (cp << 6) | (b & 0x3F);
        }
        if (cp < low || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
            return 0;
        return n;
    }

    std::string out_;
    std::vector<bool> first_;
    bool after_key_ = false;
};

} // namespace wavelod
