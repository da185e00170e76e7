#pragma once
// Flat JSON objects: {"key": value, ...} with double, integer, string and bool values, the
// format of every program's summary.json, read and written through nlohmann-json (Debian's
// nlohmann-json3-dev; target grainflow::app). Written atomically; doubles with shortest
// round-trip precision (read back bit-for-bit); NaN and infinity are refused (JSON has no such
// numbers).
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
#include <nlohmann/json.hpp>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace grainflow::io {

/// A value of a flat JSON object.
using JsonValue = std::variant<bool, std::int64_t, std::uint64_t, double, std::string>;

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
        nlohmann::ordered_json j = nlohmann::ordered_json::object();
        for (const auto& [k, v] : entries_) std::visit([&, key = &k](const auto& x) { j[*key] = x; }, v);
        return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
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
        // ordered_json keeps the file's key order; the callback sees a repeated key, which the
        // parser itself would silently overwrite.
        using Json = nlohmann::ordered_json;
        std::vector<std::string> seen;
        std::string repeated;
        auto watch = [&](int depth, Json::parse_event_t event, Json& parsed) {
            if (event == Json::parse_event_t::key && depth == 1) {
                auto k = parsed.get<std::string>();
                if (repeated.empty() && std::find(seen.begin(), seen.end(), k) != seen.end()) repeated = k;
                seen.push_back(std::move(k));
            }
            return true;
        };
        Json doc;
        try {
            doc = Json::parse(text, watch);
        } catch (const Json::parse_error& e) {
            grainflow::detail::fail("{}: {} (a flat JSON object of numbers, strings and booleans is expected)",
                                    j.source_, e.what());
        }
        if (!doc.is_object())
            grainflow::detail::fail("{}: the text is not a JSON object {{...}} (a flat JSON object of numbers, strings "
                                    "and booleans is expected)",
                                    j.source_);
        if (!repeated.empty()) grainflow::detail::fail("{}: the key \"{}\" appears twice", j.source_, repeated);
        for (const auto& [key, v] : doc.items()) {
            JsonValue value;
            if (v.is_boolean()) value = v.get<bool>();
            else if (v.is_number_unsigned()) value = fits_signed(v.get<std::uint64_t>())
                                                         ? JsonValue(static_cast<std::int64_t>(v.get<std::uint64_t>()))
                                                         : JsonValue(v.get<std::uint64_t>());
            else if (v.is_number_integer()) value = v.get<std::int64_t>();
            else if (v.is_number_float()) value = v.get<double>();
            else if (v.is_string()) value = v.get<std::string>();
            else
                grainflow::detail::fail("{}: the value of \"{}\" is {}: {} are not read (a flat JSON object of numbers, "
                                        "strings and booleans is expected)",
                                        j.source_, key, v.type_name(),
                                        v.is_null() ? "null values" : "nested objects and arrays");
            j.entries_.emplace_back(key, std::move(value));
        }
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

    static bool fits_signed(std::uint64_t u) {
        return u <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    }

    std::string source_;
    std::vector<std::pair<std::string, JsonValue>> entries_;
};

}  // namespace grainflow::io
