// A cursor over the text of an ASCII mesh file (OBJ, OFF, ASCII PLY): line by line, with numbers
// parsed by std::from_chars (locale independent, no allocation). Every function reports failure
// instead of reading past the end.
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace wavelod
{

class TextCursor
{
public:
    explicit TextCursor(std::string_view text) : text_(text) {}

    bool atEnd() const { return pos_ >= text_.size(); }
    size_t line() const { return line_; } // 1-based number of the line the cursor is on
    size_t remaining() const { return text_.size() - pos_; }

    // Returns the next line without its terminator ("\n", "\r\n" or "\r") and moves past it.
    std::string_view nextLine()
    {
        size_t start = pos_;
        while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r')
            ++pos_;
        std::string_view result = text_.substr(start, pos_ - start);
        if (pos_ < text_.size())
        {
            if (text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n')
                ++pos_;
            ++pos_;
        }
        ++line_;
        return result;
    }

    size_t offset() const { return pos_; }

private:
    std::string_view text_;
    size_t pos_ = 0;
    size_t line_ = 1;
};

inline bool isSpace(char c)
{
    return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == '\r' || c == '\n';
}

// Removes the first whitespace-separated token of `line` and returns it ("" when none is left).
inline std::string_view takeToken(std::string_view& line)
{
    size_t i = 0;
    while (i < line.size() && isSpace(line[i]))
        ++i;
    size_t start = i;
    while (i < line.size() && !isSpace(line[i]))
        ++i;
    std::string_view token = line.substr(start, i - start);
    line.remove_prefix(i);
    return token;
}

inline std::string_view trimmed(std::string_view s)
{
    while (!s.empty() && isSpace(s.front()))
        s.remove_prefix(1);
    while (!s.empty() && isSpace(s.back()))
        s.remove_suffix(1);
    return s;
}

// Parses a whole token as a number; false when the token is empty, has trailing characters or is
// out of range. A leading '+' is accepted (from_chars does not).
template <typename T> bool parseNumber(std::string_view token, T& value)
{
    if (!token.empty() && token.front() == '+')
        token.remove_prefix(1);
    if (token.empty())
        return false;
    auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    return ec == std::errc() && ptr == token.data() + token.size();
}

} // namespace wavelod
