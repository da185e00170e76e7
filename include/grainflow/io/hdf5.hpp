#pragma once
// Small RAII wrappers over the HDF5 C API (1.10): files, groups, datasets, dataspaces, scalar
// attributes. Every failure becomes a grainflow::error naming the file, the object and HDF5's own
// reason; HDF5's automatic printing of its error stack is switched off.
//
//   auto f = io::h5::File::create("out/particles.h5");           // truncates
//   auto g = f.create_group("snapshot_000000");
//   g.write("radius", std::span<const double>(radius));           // 1-D
//   g.write("position", std::span<const double>(xyz), {n, 3});    // 2-D, row-major
//   g.write_vec3("velocity", p.velocity);                         // n x 3 from std::vector<Vec3>
//   g.set_attribute("time", 0.5);
//   auto r = io::h5::File::open("out/particles.h5");             // read-only
//   std::vector<double> x = r.open_group("snapshot_000000").read<double>("radius");
//   double t = r.open_group("snapshot_000000").attribute<double>("time");
//
// Element types: double, float, int32, uint32, int64, uint64, uint8. Reading checks that the
// stored type is exactly the requested one (no silent narrowing of a checkpoint).
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <hdf5.h>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace grainflow::io::h5 {

using Dims = std::vector<hsize_t>;

namespace detail {

/// Switches off HDF5's printing of its error stack (once per process); errors are reported
/// through grainflow::error instead.
inline void silence_hdf5() {
    static const bool done = [] {
        H5open();
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        return true;
    }();
    (void)done;
}

/// HDF5's reason for the last failure: the most specific and the outermost message of the
/// current error stack (then cleared).
inline std::string hdf5_reason() {
    std::vector<std::string> msgs;
    H5Ewalk2(
        H5E_DEFAULT, H5E_WALK_UPWARD,
        [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
            auto* v = static_cast<std::vector<std::string>*>(data);
            if (e && e->desc && *e->desc) v->emplace_back(e->desc);
            return 0;
        },
        &msgs);
    H5Eclear2(H5E_DEFAULT);
    if (msgs.empty()) return "no reason given by HDF5";
    if (msgs.size() == 1 || msgs.front() == msgs.back()) return msgs.front();
    return msgs.front() + "; " + msgs.back();
}

[[noreturn]] inline void h5_fail(std::string_view what, std::string_view file) {
    grainflow::detail::fail("HDF5: cannot {} in file '{}': {}", what, file, hdf5_reason());
}

template <class T>
struct type_of;
#define GRAINFLOW_H5_TYPE(T, MEM, FILE, NAME)                  \
    template <>                                                \
    struct type_of<T> {                                        \
        static hid_t memory() { return MEM; }                  \
        static hid_t file() { return FILE; }                   \
        static constexpr const char* name = NAME;              \
    };
GRAINFLOW_H5_TYPE(double, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, "float64")
GRAINFLOW_H5_TYPE(float, H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, "float32")
GRAINFLOW_H5_TYPE(std::int32_t, H5T_NATIVE_INT32, H5T_STD_I32LE, "int32")
GRAINFLOW_H5_TYPE(std::uint32_t, H5T_NATIVE_UINT32, H5T_STD_U32LE, "uint32")
GRAINFLOW_H5_TYPE(std::int64_t, H5T_NATIVE_INT64, H5T_STD_I64LE, "int64")
GRAINFLOW_H5_TYPE(std::uint64_t, H5T_NATIVE_UINT64, H5T_STD_U64LE, "uint64")
GRAINFLOW_H5_TYPE(std::uint8_t, H5T_NATIVE_UINT8, H5T_STD_U8LE, "uint8")
#undef GRAINFLOW_H5_TYPE

template <class T>
concept Element = requires { type_of<T>::name; };

/// A name for a stored type, for messages.
inline std::string describe_type(hid_t t) {
    switch (H5Tget_class(t)) {
        case H5T_FLOAT: return fmt::format("float{}", 8 * H5Tget_size(t));
        case H5T_INTEGER:
            return fmt::format("{}int{}", H5Tget_sign(t) == H5T_SGN_NONE ? "u" : "", 8 * H5Tget_size(t));
        case H5T_STRING: return "string";
        default: return "another HDF5 type";
    }
}

/// True when stored type `t` is exactly element type T.
template <class T>
bool same_type(hid_t t) {
    const H5T_class_t c = H5Tget_class(t);
    if (H5Tget_size(t) != sizeof(T)) return false;
    if constexpr (std::is_floating_point_v<T>) return c == H5T_FLOAT;
    else return c == H5T_INTEGER && ((H5Tget_sign(t) == H5T_SGN_NONE) == std::is_unsigned_v<T>);
}

}  // namespace detail

/// Owner of one HDF5 identifier; closes it with the matching H5?close.
class Handle {
public:
    using Closer = herr_t (*)(hid_t);
    Handle() = default;
    Handle(hid_t id, Closer close) : id_(id), close_(close) {}
    Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), close_(o.close_) {}
    Handle& operator=(Handle&& o) noexcept {
        if (this != &o) {
            reset();
            id_ = std::exchange(o.id_, H5I_INVALID_HID);
            close_ = o.close_;
        }
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    ~Handle() { reset(); }
    hid_t get() const { return id_; }
    bool valid() const { return id_ >= 0; }
    void reset() {
        if (id_ >= 0 && close_) close_(id_);
        id_ = H5I_INVALID_HID;
    }
    /// Gives up ownership without closing.
    hid_t release() { return std::exchange(id_, H5I_INVALID_HID); }

private:
    hid_t id_ = H5I_INVALID_HID;
    Closer close_ = nullptr;
};

/// A simple dataspace (scalar when dims is empty).
class Dataspace {
public:
    explicit Dataspace(const Dims& dims) {
        detail::silence_hdf5();
        const hid_t id = dims.empty() ? H5Screate(H5S_SCALAR)
                                      : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
        if (id < 0) detail::h5_fail("create a dataspace", "(none)");
        h_ = Handle(id, H5Sclose);
    }
    Dataspace(Handle h) : h_(std::move(h)) {}
    hid_t id() const { return h_.get(); }
    Dims dims() const {
        const int n = H5Sget_simple_extent_ndims(id());
        Dims d(n > 0 ? static_cast<std::size_t>(n) : 0);
        if (n > 0) H5Sget_simple_extent_dims(id(), d.data(), nullptr);
        return d;
    }
    static hsize_t count(const Dims& d) {
        hsize_t n = 1;
        for (auto x : d) n *= x;
        return n;
    }

private:
    Handle h_;
};

/// Common part of files, groups and datasets: an identifier, its file name and its path, and
/// scalar attributes.
class Object {
public:
    hid_t id() const { return h_.get(); }
    const std::string& file_name() const { return file_; }
    const std::string& path() const { return path_; }

    bool has_attribute(std::string_view name) const {
        const htri_t r = H5Aexists(id(), std::string(name).c_str());
        if (r < 0) fail(fmt::format("look up attribute '{}' of '{}'", name, path_));
        return r > 0;
    }

    template <detail::Element T>
    void set_attribute(std::string_view name, T value) {
        remove_attribute_if_present(name);
        Dataspace space(Dims{});
        Handle a(H5Acreate2(id(), std::string(name).c_str(), detail::type_of<T>::file(), space.id(), H5P_DEFAULT,
                            H5P_DEFAULT),
                 H5Aclose);
        if (!a.valid() || H5Awrite(a.get(), detail::type_of<T>::memory(), &value) < 0)
            fail(fmt::format("write attribute '{}' of '{}'", name, path_));
    }
    void set_attribute(std::string_view name, std::string_view value) {
        remove_attribute_if_present(name);
        Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
        H5Tset_size(t.get(), std::max<std::size_t>(1, value.size()));
        H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
        Dataspace space(Dims{});
        Handle a(H5Acreate2(id(), std::string(name).c_str(), t.get(), space.id(), H5P_DEFAULT, H5P_DEFAULT),
                 H5Aclose);
        std::string buf(value);
        if (buf.empty()) buf.push_back('\0');
        if (!a.valid() || H5Awrite(a.get(), t.get(), buf.data()) < 0)
            fail(fmt::format("write attribute '{}' of '{}'", name, path_));
    }
    void set_attribute(std::string_view name, const char* value) { set_attribute(name, std::string_view(value)); }
    void set_attribute(std::string_view name, const std::string& value) {
        set_attribute(name, std::string_view(value));
    }

    /// A scalar attribute; T is one of the element types or std::string.
    template <class T>
    T attribute(std::string_view name) const {
        if (!has_attribute(name))
            grainflow::detail::fail("HDF5: '{}' in file '{}' has no attribute '{}'", path_, file_, name);
        Handle a(H5Aopen(id(), std::string(name).c_str(), H5P_DEFAULT), H5Aclose);
        if (!a.valid()) fail(fmt::format("open attribute '{}' of '{}'", name, path_));
        Handle t(H5Aget_type(a.get()), H5Tclose);
        if constexpr (std::is_same_v<T, std::string>) {
            if (H5Tget_class(t.get()) != H5T_STRING || H5Tis_variable_str(t.get()) > 0)
                type_mismatch(name, "a fixed-length string", t.get());
            std::string s(H5Tget_size(t.get()), '\0');
            if (H5Aread(a.get(), t.get(), s.data()) < 0) fail(fmt::format("read attribute '{}'", name));
            s.resize(std::strlen(s.c_str()));
            return s;
        } else {
            if (!detail::same_type<T>(t.get())) type_mismatch(name, detail::type_of<T>::name, t.get());
            T v{};
            if (H5Aread(a.get(), detail::type_of<T>::memory(), &v) < 0)
                fail(fmt::format("read attribute '{}' of '{}'", name, path_));
            return v;
        }
    }

protected:
    Object() = default;
    Object(Handle h, std::string file, std::string path) : h_(std::move(h)), file_(std::move(file)), path_(std::move(path)) {}
    [[noreturn]] void fail(std::string_view what) const { detail::h5_fail(what, file_); }
    [[noreturn]] void type_mismatch(std::string_view name, std::string_view wanted, hid_t t) const {
        grainflow::detail::fail("HDF5: '{}' in '{}' of file '{}' holds {} but {} was asked for", name, path_, file_,
                                detail::describe_type(t), wanted);
    }
    std::string child_path(std::string_view name) const {
        std::string p = path_ == "/" ? std::string() : path_;
        p += '/';
        p += name;
        return p;
    }
    void remove_attribute_if_present(std::string_view name) {
        if (has_attribute(name) && H5Adelete(id(), std::string(name).c_str()) < 0)
            fail(fmt::format("replace attribute '{}' of '{}'", name, path_));
    }

    Handle h_;
    std::string file_;
    std::string path_;
};

class Dataset : public Object {
public:
    Dataset(Handle h, std::string file, std::string path) : Object(std::move(h), std::move(file), std::move(path)) {}

    Dims dims() const {
        Dataspace s(Handle(H5Dget_space(id()), H5Sclose));
        if (s.id() < 0) fail(fmt::format("get the shape of dataset '{}'", path_));
        return s.dims();
    }
    std::string type_name() const {
        Handle t(H5Dget_type(id()), H5Tclose);
        return detail::describe_type(t.get());
    }

    template <detail::Element T>
    std::vector<T> read() const {
        Handle t(H5Dget_type(id()), H5Tclose);
        if (!t.valid()) fail(fmt::format("get the type of dataset '{}'", path_));
        if (!detail::same_type<T>(t.get()))
            grainflow::detail::fail("HDF5: dataset '{}' in file '{}' holds {} but {} was asked for", path_, file_,
                                    detail::describe_type(t.get()), detail::type_of<T>::name);
        std::vector<T> v(Dataspace::count(dims()));
        if (!v.empty() && H5Dread(id(), detail::type_of<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
            fail(fmt::format("read dataset '{}'", path_));
        return v;
    }
};

class Group : public Object {
public:
    Group(Handle h, std::string file, std::string path) : Object(std::move(h), std::move(file), std::move(path)) {}

    /// True when a link `name` (group or dataset) exists here.
    bool exists(std::string_view name) const {
        const htri_t r = H5Lexists(id(), std::string(name).c_str(), H5P_DEFAULT);
        if (r < 0) fail(fmt::format("look up '{}' in '{}'", name, path_));
        return r > 0;
    }
    bool is_group(std::string_view name) const {
        if (!exists(name)) return false;
        H5O_info_t info;
        if (H5Oget_info_by_name(id(), std::string(name).c_str(), &info, H5P_DEFAULT) < 0)
            fail(fmt::format("inspect '{}' in '{}'", name, path_));
        return info.type == H5O_TYPE_GROUP;
    }

    Group create_group(std::string_view name) {
        Handle g(H5Gcreate2(id(), std::string(name).c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
        if (!g.valid()) fail(fmt::format("create group '{}'", child_path(name)));
        return {std::move(g), file_, child_path(name)};
    }
    Group open_group(std::string_view name) const {
        if (!exists(name))
            grainflow::detail::fail("HDF5: file '{}' has no group '{}'", file_, child_path(name));
        Handle g(H5Gopen2(id(), std::string(name).c_str(), H5P_DEFAULT), H5Gclose);
        if (!g.valid()) fail(fmt::format("open group '{}'", child_path(name)));
        return {std::move(g), file_, child_path(name)};
    }
    /// Opens the group, creating it when absent.
    Group require_group(std::string_view name) { return exists(name) ? open_group(name) : create_group(name); }

    /// Names of the links in this group, in name order.
    std::vector<std::string> children() const {
        std::vector<std::string> names;
        auto cb = [](hid_t, const char* n, const H5L_info_t*, void* data) -> herr_t {
            static_cast<std::vector<std::string>*>(data)->emplace_back(n);
            return 0;
        };
        hsize_t idx = 0;
        if (H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, &idx, cb, &names) < 0)
            fail(fmt::format("list group '{}'", path_));
        return names;
    }
    /// Unlinks `name` (a group or dataset); the file does not shrink.
    void remove(std::string_view name) {
        if (H5Ldelete(id(), std::string(name).c_str(), H5P_DEFAULT) < 0)
            fail(fmt::format("remove '{}'", child_path(name)));
    }

    /// Writes `data` with shape `dims` (row-major; default: 1-D of data.size()). An existing
    /// dataset of that name is replaced.
    template <detail::Element T>
    Dataset write(std::string_view name, std::span<const T> data, Dims dims = {}) {
        if (dims.empty()) dims = {data.size()};
        if (Dataspace::count(dims) != data.size())
            grainflow::detail::fail("HDF5: dataset '{}' in file '{}': {} values do not fill the shape given",
                                    child_path(name), file_, data.size());
        if (exists(name)) remove(name);
        Dataspace space(dims);
        Handle d(H5Dcreate2(id(), std::string(name).c_str(), detail::type_of<T>::file(), space.id(), H5P_DEFAULT,
                            H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose);
        if (!d.valid()) fail(fmt::format("create dataset '{}'", child_path(name)));
        if (!data.empty() &&
            H5Dwrite(d.get(), detail::type_of<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
            fail(fmt::format("write dataset '{}'", child_path(name)));
        return {std::move(d), file_, child_path(name)};
    }
    template <detail::Element T>
    Dataset write(std::string_view name, const std::vector<T>& data, Dims dims = {}) {
        return write(name, std::span<const T>(data), std::move(dims));
    }
    /// An n x 3 dataset from 3-vectors.
    Dataset write_vec3(std::string_view name, std::span<const Vec3> v) {
        static_assert(sizeof(Vec3) == 3 * sizeof(double));
        return write(name, std::span<const double>(v.empty() ? nullptr : v.data()->data(), 3 * v.size()),
                     {v.size(), 3});
    }

    Dataset open_dataset(std::string_view name) const {
        if (!exists(name))
            grainflow::detail::fail("HDF5: file '{}' has no dataset '{}'", file_, child_path(name));
        Handle d(H5Dopen2(id(), std::string(name).c_str(), H5P_DEFAULT), H5Dclose);
        if (!d.valid()) fail(fmt::format("open dataset '{}'", child_path(name)));
        return {std::move(d), file_, child_path(name)};
    }
    template <detail::Element T>
    std::vector<T> read(std::string_view name) const {
        return open_dataset(name).read<T>();
    }
    /// Reads an n x 3 dataset into 3-vectors.
    std::vector<Vec3> read_vec3(std::string_view name) const {
        auto d = open_dataset(name);
        const Dims dims = d.dims();
        if (dims.size() != 2 || dims[1] != 3)
            grainflow::detail::fail("HDF5: dataset '{}' in file '{}' is not an n x 3 array", d.path(), file_);
        const auto flat = d.read<double>();
        std::vector<Vec3> v(dims[0]);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
        return v;
    }
    Dims dims(std::string_view name) const { return open_dataset(name).dims(); }
};

/// An HDF5 file; also its root group "/".
class File : public Group {
public:
    enum class Access { read_only, read_write };

    /// Creates (truncates) `path`.
    static File create(const std::filesystem::path& path, bool file_locking = true) {
        detail::silence_hdf5();
        Handle fapl = access_list(file_locking);
        const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
        if (id < 0) detail::h5_fail("create the file", path.string());
        return File(Handle(id, H5Fclose), path.string());
    }
    /// Opens an existing file.
    static File open(const std::filesystem::path& path, Access access = Access::read_only, bool file_locking = true) {
        detail::silence_hdf5();
        if (!std::filesystem::exists(path)) grainflow::detail::fail("HDF5: file '{}' does not exist", path.string());
        Handle fapl = access_list(file_locking);
        const hid_t id =
            H5Fopen(path.c_str(), access == Access::read_only ? H5F_ACC_RDONLY : H5F_ACC_RDWR, fapl.get());
        if (id < 0)
            detail::h5_fail(access == Access::read_only ? "open the file" : "open the file for writing", path.string());
        return File(Handle(id, H5Fclose), path.string());
    }
    static bool is_hdf5(const std::filesystem::path& path) {
        detail::silence_hdf5();
        if (!std::filesystem::exists(path)) return false;
        const htri_t r = H5Fis_hdf5(path.c_str());
        H5Eclear2(H5E_DEFAULT);
        return r > 0;
    }

    void flush() {
        if (H5Fflush(id(), H5F_SCOPE_GLOBAL) < 0) fail("flush");
    }
    /// Closes the file now (also done by the destructor, which cannot report errors).
    void close() {
        const hid_t id = h_.release();
        if (id >= 0 && H5Fclose(id) < 0) fail("close (write out) the file");
    }

private:
    File(Handle h, std::string file) : Group(std::move(h), file, "/") {}
    static Handle access_list(bool file_locking) {
        Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
        // Closing the file closes everything still open in it, so data is on disk at close().
        H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
#if H5_VERSION_GE(1, 10, 7)
        if (!file_locking) H5Pset_file_locking(fapl.get(), false, true);
#else
        (void)file_locking;
#endif
        return fapl;
    }
};

}  // namespace grainflow::io::h5
