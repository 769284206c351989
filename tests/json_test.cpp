// The JSON writer that every --json output goes through: strings always make valid JSON text.
#include "json.h"

#include <doctest/doctest.h>

#include <string>

using namespace wavelod;

namespace
{

std::string quoted(const std::string& s)
{
    JsonWriter j;
    j.beginArray().value(s).endArray();
    const std::string& out = j.str();
    return out.substr(1, out.size() - 2); // without the brackets
}

} // namespace

TEST_CASE("json: strings are escaped, and bytes that are not UTF-8 become U+FFFD")
{
    CHECK(quoted("plain.obj") == "\"plain.obj\"");
    CHECK(quoted("a\"b\\c") == "\"a\\\"b\\\\c\"");
    CHECK(quoted(std::string("tab\there\n", 9)) == "\"tab\\u0009here\\u000a\"");
    // Well-formed UTF-8 passes through: 2, 3 and 4 bytes.
    CHECK(quoted("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x90\x87") ==
          "\"caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x90\x87\"");
    // A Latin-1 file name (as the CLI review made: "bad\xff\xfe.obj"), a lone continuation byte,
    // a truncated sequence, an overlong form and a surrogate: one U+FFFD per byte that is not part
    // of a well-formed sequence.
    const std::string r = "\xef\xbf\xbd";
    CHECK(quoted("bad\xff\xfe.obj") == "\"bad" + r + r + ".obj\"");
    CHECK(quoted("\x80x") == "\"" + r + "x\"");
    CHECK(quoted("\xe2\x82") == "\"" + r + r + "\"");
    CHECK(quoted("\xc0\xaf") == "\"" + r + r + "\"");
    CHECK(quoted("\xed\xa0\x80") == "\"" + r + r + r + "\"");
}
