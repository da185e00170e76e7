#pragma once
// Flat JSON objects: {"key": value, ...} with double, integer, string and bool values, the
// format of every program's summary.json. Written atomically; doubles with shortest round-trip
// precision (read back bit-for-bit); NaN and infinity are refused (JSON has no such numbers).
//
//   io::SummaryJson s;
//   s.set("particles", std::uint64_t{45102});
//   s.set("bed_height_m", 0.2931);
//   s.set("drag", "di_felice");
//   s.write("out/summary.json");
//
//   auto r = io::FlatJson::read("out/summary.json");
//   double h = r.number("bed_height_m");   std::int64_t n = r.integer("particles");
#include <grainflow/core/error.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <charconv>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace grainflow::io {

/// A value of a flat JSON object.
using JsonValue = std::variant<bool, std::int64_t, std::uint64_t, double, std::string>;

namespace detail {
inline void append_json_string(std::string& out, std::string_view s) {
    out += '"';
    for (unsigned char c : s) {
        switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\r': out += "\\r"; break;
            case '\t': out += "\\t"; break;
            case '\b': out += "\\b"; break;
            case '\f': out += "\\f"; break;
            default:
                if (c < 0x20) out += fmt::format("\\u{:04x}", c);
                else out += static_cast<char>(c);
        }
    }
    out += '"';
}

/// Shortest text that reads back to the same double, always with a '.' or an exponent so a
/// reader keeps it a floating-point number.
inline std::string format_double(double v) {
    char buf[64];
    auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
    std::string t = ec == std::errc() ? std::string(buf, p) : fmt::format("{}", v);
    if (t.find_first_of(".eE") == std::string::npos) t += ".0";
    return t;
}
}  // namespace detail

/// Writer of a flat JSON object. Keys keep their first insertion order; setting a key again
/// replaces its value.
class SummaryJson {
public:
    void set(std::string_view key, double v) {
        if (!std::isfinite(v))
            grainflow::detail::fail(
                "summary value '{}' = {} is not finite: JSON has no NaN or infinity. The quantity was not "
                "computed correctly; check the run (or leave the key out)",
                key, v);
        put(key, v);
    }
    void set(std::string_view key, float v) { set(key, static_cast<double>(v)); }
    template <std::signed_integral T>
    void set(std::string_view key, T v) { put(key, static_cast<std::int64_t>(v)); }
    template <std::unsigned_integral T>
        requires(!std::same_as<T, bool>)
    void set(std::string_view key, T v) { put(key, static_cast<std::uint64_t>(v)); }
    void set(std::string_view key, bool v) { put(key, v); }
    void set(std::string_view key, std::string_view v) { put(key, std::string(v)); }
    void set(std::string_view key, const char* v) { put(key, std::string(v)); }
    void set(std::string_view key, const std::string& v) { put(key, v); }

    bool contains(std::string_view key) const { return find(key) != nullptr; }
    const std::vector<std::pair<std::string, JsonValue>>& entries() const { return entries_; }
    std::size_t size() const { return entries_.size(); }

    /// The object as text, one key per line.
    std::string str() const {
        std::string out = "{";
        for (std::size_t i = 0; i < entries_.size(); ++i) {
            out += i ? ",\n  " : "\n  ";
            detail::append_json_string(out, entries_[i].first);
            out += ": ";
            std::visit(
                [&](const auto& v) {
                    using T = std::decay_t<decltype(v)>;
                    if constexpr (std::is_same_v<T, bool>) out += v ? "true" : "false";
                    else if constexpr (std::is_same_v<T, double>) out += detail::format_double(v);
                    else if constexpr (std::is_same_v<T, std::string>) detail::append_json_string(out, v);
                    else out += fmt::format("{}", v);
                },
                entries_[i].second);
        }
        out += entries_.empty() ? "}\n" : "\n}\n";
        return out;
    }

    /// Writes the object to `path` atomically (temporary + rename).
    void write(const std::filesystem::path& path) const { write_file_atomically(path, str()); }

private:
    const JsonValue* find(std::string_view key) const {
        for (const auto& [k, v] : entries_)
            if (k == key) return &v;
        return nullptr;
    }
    void put(std::string_view key, JsonValue v) {
        for (auto& [k, old] : entries_)
            if (k == key) {
                old = std::move(v);
                return;
            }
        entries_.emplace_back(std::string(key), std::move(v));
    }
    std::vector<std::pair<std::string, JsonValue>> entries_;
};

/// Reader of a flat JSON object (no nesting, no arrays, no null). Numbers without '.', 'e' or
/// 'E' are integers (signed if they fit, else unsigned, else double); the others are doubles.
class FlatJson {
public:
    static FlatJson parse(std::string_view text, std::string source = "JSON text") {
        FlatJson j;
        j.source_ = std::move(source);
        Parser p{text, j.source_};
        p.skip_ws();
        p.expect('{');
        p.skip_ws();
        if (p.peek() == '}') {
            ++p.pos;
        } else {
            while (true) {
                p.skip_ws();
                std::string key = p.string();
                if (j.find(key)) p.fail(fmt::format("key \"{}\" appears twice", key));
                p.skip_ws();
                p.expect(':');
                p.skip_ws();
                j.entries_.emplace_back(std::move(key), p.value());
                p.skip_ws();
                const char c = p.next();
                if (c == '}') break;
                if (c != ',') p.fail(fmt::format("expected ',' or '}}' after a value, found '{}'", c), -1);
            }
        }
        p.skip_ws();
        if (p.pos != text.size()) p.fail("unexpected text after the closing '}'");
        return j;
    }
    static FlatJson read(const std::filesystem::path& path) { return parse(read_file(path), path.string()); }

    bool contains(std::string_view key) const { return find(key) != nullptr; }
    const JsonValue& at(std::string_view key) const {
        if (auto* v = find(key)) return *v;
        grainflow::detail::fail("{}: no key \"{}\"", source_, key);
    }
    /// Any numeric value as a double.
    double number(std::string_view key) const {
        const JsonValue& v = at(key);
        if (auto* d = std::get_if<double>(&v)) return *d;
        if (auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
        if (auto* u = std::get_if<std::uint64_t>(&v)) return static_cast<double>(*u);
        wrong(key, "a number");
    }
    std::int64_t integer(std::string_view key) const {
        const JsonValue& v = at(key);
        if (auto* i = std::get_if<std::int64_t>(&v)) return *i;
        wrong(key, "an integer");
    }
    std::uint64_t unsigned_integer(std::string_view key) const {
        const JsonValue& v = at(key);
        if (auto* u = std::get_if<std::uint64_t>(&v)) return *u;
        if (auto* i = std::get_if<std::int64_t>(&v); i && *i >= 0) return static_cast<std::uint64_t>(*i);
        wrong(key, "a non-negative integer");
    }
    const std::string& string(std::string_view key) const {
        if (auto* s = std::get_if<std::string>(&at(key))) return *s;
        wrong(key, "a string");
    }
    bool boolean(std::string_view key) const {
        if (auto* b = std::get_if<bool>(&at(key))) return *b;
        wrong(key, "true or false");
    }
    const std::vector<std::pair<std::string, JsonValue>>& entries() const { return entries_; }
    std::size_t size() const { return entries_.size(); }

private:
    [[noreturn]] void wrong(std::string_view key, std::string_view what) const {
        grainflow::detail::fail("{}: the value of \"{}\" is not {}", source_, key, what);
    }
    const JsonValue* find(std::string_view key) const {
        for (const auto& [k, v] : entries_)
            if (k == key) return &v;
        return nullptr;
    }

    struct Parser {
        std::string_view t;
        const std::string& source;
        std::size_t pos = 0;

        [[noreturn]] void fail(const std::string& what, int shift = 0) const {
            const std::size_t at = std::min(t.size(), static_cast<std::size_t>(std::max<long>(0, long(pos) + shift)));
            std::size_t line = 1, col = 1;
            for (std::size_t i = 0; i < at; ++i) {
                if (t[i] == '\n') {
                    ++line;
                    col = 1;
                } else {
                    ++col;
                }
            }
            grainflow::detail::fail("{}: line {}, column {}: {} (a flat JSON object of numbers, strings and "
                                    "booleans is expected)",
                                    source, line, col, what);
        }
        char peek() const { return pos < t.size() ? t[pos] : '\0'; }
        char next() {
            if (pos >= t.size()) fail("unexpected end of the text");
            return t[pos++];
        }
        void skip_ws() {
            while (pos < t.size() && (t[pos] == ' ' || t[pos] == '\n' || t[pos] == '\r' || t[pos] == '\t')) ++pos;
        }
        void expect(char c) {
            if (peek() != c) fail(fmt::format("expected '{}'", c));
            ++pos;
        }
        static void append_utf8(std::string& out, std::uint32_t cp) {
            if (cp < 0x80) {
                out += static_cast<char>(cp);
            } else if (cp < 0x800) {
                out += static_cast<char>(0xC0 | (cp >> 6));
                out += static_cast<char>(0x80 | (cp & 0x3F));
            } else if (cp < 0x10000) {
                out += static_cast<char>(0xE0 | (cp >> 12));
                out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
                out += static_cast<char>(0x80 | (cp & 0x3F));
            } else {
                out += static_cast<char>(0xF0 | (cp >> 18));
                out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
                out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
                out += static_cast<char>(0x80 | (cp & 0x3F));
            }
        }
        std::uint32_t hex4() {
            std::uint32_t v = 0;
            for (int k = 0; k < 4; ++k) {
                const char c = next();
                v <<= 4;
                if (c >= '0' && c <= '9') v |= std::uint32_t(c - '0');
                else if (c >= 'a' && c <= 'f') v |= std::uint32_t(c - 'a' + 10);
                else if (c >= 'A' && c <= 'F') v |= std::uint32_t(c - 'A' + 10);
                else fail("bad \\u escape", -1);
            }
            return v;
        }
        std::string string() {
            if (peek() != '"') fail("expected a string in double quotes");
            ++pos;
            std::string out;
            while (true) {
                const char c = next();
                if (c == '"') return out;
                if (static_cast<unsigned char>(c) < 0x20) fail("control character inside a string", -1);
                if (c != '\\') {
                    out += c;
                    continue;
                }
                const char e = next();
                switch (e) {
                    case '"': out += '"'; break;
                    case '\\': out += '\\'; break;
                    case '/': out += '/'; break;
                    case 'b': out += '\b'; break;
                    case 'f': out += '\f'; break;
                    case 'n': out += '\n'; break;
                    case 'r': out += '\r'; break;
                    case 't': out += '\t'; break;
                    case 'u': {
                        std::uint32_t cp = hex4();
                        if (cp >= 0xD800 && cp < 0xDC00 && peek() == '\\') {
                            pos += 2;
                            const std::uint32_t lo = hex4();
                            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
                        }
                        append_utf8(out, cp);
                        break;
                    }
                    default: fail(fmt::format("unknown escape '\\{}'", e), -1);
                }
            }
        }
        JsonValue value() {
            const char c = peek();
            if (c == '"') return string();
            if (t.substr(pos, 4) == "true") {
                pos += 4;
                return true;
            }
            if (t.substr(pos, 5) == "false") {
                pos += 5;
                return false;
            }
            if (c == '{' || c == '[') fail("nested objects and arrays are not supported in a flat JSON file");
            if (t.substr(pos, 4) == "null") fail("null values are not supported");
            const std::size_t start = pos;
            while (pos < t.size() && std::string_view("+-0123456789.eE").find(t[pos]) != std::string_view::npos)
                ++pos;
            const std::string_view num = t.substr(start, pos - start);
            if (num.empty()) fail("expected a value (number, string, true or false)");
            const char* b = num.data();
            const char* e = num.data() + num.size();
            if (num.find_first_of(".eE") == std::string_view::npos) {
                std::int64_t i = 0;
                if (auto [p, ec] = std::from_chars(b, e, i); ec == std::errc() && p == e) return i;
                std::uint64_t u = 0;
                if (auto [p, ec] = std::from_chars(b, e, u); ec == std::errc() && p == e) return u;
            }
            double d = 0.0;
            if (auto [p, ec] = std::from_chars(b, e, d); ec == std::errc() && p == e) return d;
            pos = start;
            fail(fmt::format("'{}' is not a number", num));
        }
    };

    std::string source_;
    std::vector<std::pair<std::string, JsonValue>> entries_;
};

}  // namespace grainflow::io
