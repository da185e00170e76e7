#pragma once
// Checkpoints: the `visit_state` lists of the model's objects (core/state.hpp) written to and
// read from HDF5, bit for bit. A checkpoint file is written to a temporary and renamed, so a run
// that dies while writing leaves the previous checkpoint as it was.
//
//   io::write_checkpoint(dir / "checkpoint.h5", [&](io::StateWriter& w) { model.visit_state(w); });
//   io::read_checkpoint(path, [&](io::StateReader& r) { model.visit_state(r); model.after_restore(); });
#include <grainflow/core/error.hpp>
#include <grainflow/core/state.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/hdf5.hpp>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace grainflow::io {

namespace detail {
template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};

/// Storage type of an arithmetic T (bool as uint8).
template <class T>
using stored_t = std::conditional_t<std::is_same_v<T, bool>, std::uint8_t, T>;

/// The group holding a '/'-separated name (empty: `root` itself) and the name's last part.
inline std::pair<std::optional<h5::Group>, std::string> split_path(const h5::Group& root, std::string_view name,
                                                                    bool create) {
    std::optional<h5::Group> g;
    std::size_t pos = 0;
    for (std::size_t slash; (slash = name.find('/', pos)) != std::string_view::npos; pos = slash + 1) {
        const std::string part(name.substr(pos, slash - pos));
        h5::Group& parent = g ? *g : const_cast<h5::Group&>(root);
        h5::Group next = create ? parent.require_group(part) : parent.open_group(part);
        g.emplace(std::move(next));
    }
    return {std::move(g), std::string(name.substr(pos))};
}
}  // namespace detail

/// Writes each visited member under its name (a visitor for `visit_state`).
class StateWriter {
public:
    explicit StateWriter(h5::Group& root) : root_(root) {}

    template <class T>
    void operator()(std::string_view name, const T& x) {
        auto [g, leaf] = detail::split_path(root_, name, true);
        put(g ? *g : root_, leaf, x);
    }

private:
    template <class T>
    static void put(h5::Group& g, const std::string& leaf, const T& x) {
        if constexpr (std::is_arithmetic_v<T>) {
            g.set_attribute(leaf, static_cast<detail::stored_t<T>>(x));
        } else if constexpr (std::is_same_v<T, std::string>) {
            g.set_attribute(leaf, std::string_view(x));
        } else if constexpr (detail::is_vector<T>::value) {
            using E = typename T::value_type;
            if constexpr (std::is_arithmetic_v<E> && !std::is_same_v<E, bool>) {
                g.write(leaf, std::span<const E>(x.data(), x.size()));
            } else if constexpr (std::is_same_v<E, Vec3>) {
                g.write_vec3(leaf, x);
            } else if constexpr (detail::is_vector<E>::value) {
                // Ragged: the rows concatenated, and offsets (rows + 1).
                h5::Group sub = g.require_group(leaf);
                E flat;
                std::vector<std::uint64_t> offsets{0};
                for (const auto& row : x) {
                    flat.insert(flat.end(), row.begin(), row.end());
                    offsets.push_back(flat.size());
                }
                put(sub, "data", flat);
                sub.write("offsets", offsets);
            } else {
                static_assert(state::Bytewise<E>, "a state vector must hold numbers, Vec3 or plain records");
                std::vector<std::uint8_t> bytes(x.size() * sizeof(E));
                if (!x.empty()) std::memcpy(bytes.data(), x.data(), bytes.size());
                g.write(leaf, std::span<const std::uint8_t>(bytes), {x.size(), sizeof(E)});
            }
        } else {
            static_assert(state::Bytewise<T>, "a state member must be a number, a string, a vector or a plain record");
            std::vector<std::uint8_t> bytes(sizeof(T));
            std::memcpy(bytes.data(), &x, sizeof(T));
            g.write(leaf, std::span<const std::uint8_t>(bytes), {1, sizeof(T)});
        }
    }

    h5::Group& root_;
};

/// Reads each visited member from its name, replacing the member's value (sizes come from the
/// file). A missing entry or another type or record size is an error that names the entry.
class StateReader {
public:
    StateReader(const h5::Group& root, std::string file) : root_(root), file_(std::move(file)) {}

    template <class T>
    void operator()(std::string_view name, T& x) {
        auto [g, leaf] = open(name);
        get(g ? *g : root_, leaf, x, name);
    }

    /// Whether the checkpoint holds `name` (a path from its root): a program that gained a piece of
    /// state after a checkpoint was written asks before it visits it.
    bool has(std::string_view name) const {
        try {
            const auto [g, leaf] = detail::split_path(root_, name, false);
            const h5::Group& at = g ? *g : root_;
            return at.exists(leaf) || at.has_attribute(leaf);
        } catch (const error&) {
            return false;
        }
    }

private:
    std::pair<std::optional<h5::Group>, std::string> open(std::string_view name) const {
        try {
            return detail::split_path(root_, name, false);
        } catch (const error&) {
            missing(name);
        }
    }
    [[noreturn]] void missing(std::string_view name) const {
        grainflow::detail::fail("checkpoint '{}' has no '{}': it was written by another model or version of the "
                                "program; restart from a checkpoint of the same run",
                                file_, name);
    }
    template <class T>
    void get(const h5::Group& g, const std::string& leaf, T& x, std::string_view name) const {
        if constexpr (std::is_arithmetic_v<T>) {
            if (!g.has_attribute(leaf)) missing(name);
            x = static_cast<T>(g.attribute<detail::stored_t<T>>(leaf));
        } else if constexpr (std::is_same_v<T, std::string>) {
            if (!g.has_attribute(leaf)) missing(name);
            x = g.attribute<std::string>(leaf);
        } else {
            if (!g.exists(leaf)) missing(name);
            if constexpr (detail::is_vector<T>::value) {
                using E = typename T::value_type;
                if constexpr (std::is_arithmetic_v<E> && !std::is_same_v<E, bool>) {
                    const auto v = g.read<E>(leaf);
                    x.assign(v.begin(), v.end());
                } else if constexpr (std::is_same_v<E, Vec3>) {
                    const auto v = g.read_vec3(leaf);
                    x.assign(v.begin(), v.end());
                } else if constexpr (detail::is_vector<E>::value) {
                    const h5::Group sub = g.open_group(leaf);
                    E flat;
                    get(sub, "data", flat, name);
                    const auto offsets = sub.read<std::uint64_t>("offsets");
                    if (offsets.empty() || offsets.back() != flat.size())
                        grainflow::detail::fail("checkpoint '{}': '{}' has offsets that do not match its data", file_, name);
                    x.assign(offsets.size() - 1, E{});
                    for (std::size_t r = 0; r + 1 < offsets.size(); ++r)
                        x[r].assign(flat.begin() + static_cast<std::ptrdiff_t>(offsets[r]),
                                    flat.begin() + static_cast<std::ptrdiff_t>(offsets[r + 1]));
                } else {
                    const auto bytes = read_records(g, leaf, sizeof(E), name);
                    x.resize(bytes.size() / sizeof(E));
                    if (!bytes.empty()) std::memcpy(static_cast<void*>(x.data()), bytes.data(), bytes.size());
                }
            } else {
                const auto bytes = read_records(g, leaf, sizeof(T), name);
                if (bytes.size() != sizeof(T))
                    grainflow::detail::fail("checkpoint '{}': '{}' holds {} records, one was expected", file_, name,
                                            bytes.size() / sizeof(T));
                std::memcpy(static_cast<void*>(&x), bytes.data(), sizeof(T));
            }
        }
    }
    std::vector<std::uint8_t> read_records(const h5::Group& g, const std::string& leaf, std::size_t size,
                                           std::string_view name) const {
        const auto dims = g.dims(leaf);
        if (dims.size() != 2 || dims[1] != size)
            grainflow::detail::fail("checkpoint '{}': '{}' holds records of {} bytes, this program expects {}: the "
                                    "checkpoint was written by another model or build",
                                    file_, name, dims.size() == 2 ? dims[1] : 0, size);
        return g.read<std::uint8_t>(leaf);
    }

    const h5::Group& root_;
    std::string file_;
};

/// What every checkpoint file says about itself, checked on reading.
inline constexpr std::string_view checkpoint_format = "grainflow checkpoint 1";

/// Writes a checkpoint: `fill(StateWriter&)` visits the state. The file appears under `path`
/// only once complete (temporary + rename); on any error `path` keeps its previous content.
template <class F>
void write_checkpoint(const std::filesystem::path& path, F&& fill) {
    write_atomically(path, [&](const std::filesystem::path& tmp) {
        h5::File file = h5::File::create(tmp, false);
        file.set_attribute("format", checkpoint_format);
        StateWriter w(file);
        fill(w);
        file.close();
    });
}

/// Reads a checkpoint: `read(StateReader&)` visits the state to restore.
template <class F>
void read_checkpoint(const std::filesystem::path& path, F&& read) {
    if (!h5::File::is_hdf5(path))
        grainflow::detail::fail("--restart {}: {}; give the checkpoint.h5 a run wrote with --checkpoint-every",
                                path.string(), std::filesystem::exists(path) ? "not an HDF5 file" : "no such file");
    h5::File file = h5::File::open(path, h5::File::Access::read_only, false);
    if (!file.has_attribute("format") || file.attribute<std::string>("format") != checkpoint_format)
        grainflow::detail::fail("{} is not a grainflow checkpoint (format '{}' expected)", path.string(),
                                checkpoint_format);
    StateReader r(file, path.string());
    read(r);
}

}  // namespace grainflow::io
