#include "kickgas/h5io.hpp"

#include <algorithm>
#include <memory>
#include <utility>

namespace kickgas::h5 {

namespace {

// Switches off HDF5's automatic printing of the error stack for one call; restores it after.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

herr_t collect_error(unsigned n, const H5E_error2_t* e, void* out) {
  auto& messages = *static_cast<std::vector<std::string>*>(out);
  if (n < 2 && e->desc != nullptr) messages.emplace_back(e->desc);  // the two innermost
  return 0;
}

// The innermost messages of the current error stack (read before the next API call clears it).
std::string error_stack() {
  std::vector<std::string> messages;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_error, &messages);
  std::string out;
  for (const auto& m : messages) out += (out.empty() ? "" : "; ") + m;
  return out.empty() ? "HDF5 error" : out;
}

// Runs an HDF5 call with printing off; a negative result (failure) throws with the stack.
template <class F>
auto checked(const std::string& what, F&& call) {
  QuietErrors quiet;
  const auto result = call();
  if (result < 0) throw Error(what + ": " + error_stack());
  return result;
}

template <class T>
struct TypeOf;
template <>
struct TypeOf<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t memory() { return H5T_NATIVE_DOUBLE; }
};
template <>
struct TypeOf<std::int64_t> {
  static hid_t file() { return H5T_STD_I64LE; }
  static hid_t memory() { return H5T_NATIVE_INT64; }
};
template <>
struct TypeOf<std::uint64_t> {
  static hid_t file() { return H5T_STD_U64LE; }
  static hid_t memory() { return H5T_NATIVE_UINT64; }
};
template <>
struct TypeOf<std::int32_t> {
  static hid_t file() { return H5T_STD_I32LE; }
  static hid_t memory() { return H5T_NATIVE_INT32; }
};

// UTF-8 variable-length string type (the same in the file and in memory).
Handle string_type() {
  Handle t(checked("H5Tcopy", [] { return H5Tcopy(H5T_C_S1); }), H5Tclose);
  checked("H5Tset_size", [&] { return H5Tset_size(t.id(), H5T_VARIABLE); });
  checked("H5Tset_cset", [&] { return H5Tset_cset(t.id(), H5T_CSET_UTF8); });
  return t;
}

std::vector<hsize_t> extent(hid_t space, const std::string& what) {
  const int rank = checked("H5Sget_simple_extent_ndims " + what, [&] { return H5Sget_simple_extent_ndims(space); });
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) checked("H5Sget_simple_extent_dims " + what, [&] { return H5Sget_simple_extent_dims(space, dims.data(), nullptr); });
  return dims;
}

hsize_t product(const std::vector<hsize_t>& dims) {
  hsize_t n = 1;
  for (auto d : dims) n *= d;
  return n;
}

// Reads a string-valued attribute or dataset element set, variable- or fixed-length, as
// std::strings. read(mem_type, buffer) performs the H5Aread / H5Dread.
template <class Read>
std::vector<std::string> read_string_values(hid_t file_type, hsize_t n, const std::string& what, Read&& read) {
  if (H5Tget_class(file_type) != H5T_STRING) throw Error(what + ": not a string");
  std::vector<std::string> out;
  out.reserve(n);
  const htri_t variable = checked("H5Tis_variable_str " + what, [&] { return H5Tis_variable_str(file_type); });
  if (variable > 0) {
    Handle mem = string_type();
    std::vector<char*> ptrs(n, nullptr);
    checked("read " + what, [&] { return read(mem.id(), static_cast<void*>(ptrs.data())); });
    for (char* p : ptrs) {
      out.emplace_back(p ? p : "");
      if (p) H5free_memory(p);
    }
  } else {
    const std::size_t size = H5Tget_size(file_type);
    Handle mem(checked("H5Tcopy", [&] { return H5Tcopy(file_type); }), H5Tclose);
    std::vector<char> buffer(n * size + 1, '\0');
    checked("read " + what, [&] { return read(mem.id(), static_cast<void*>(buffer.data())); });
    for (hsize_t k = 0; k < n; ++k) {
      const char* p = buffer.data() + k * size;
      out.emplace_back(p, std::find(p, p + size, '\0'));
    }
  }
  return out;
}

// A transfer list with a small type-conversion buffer, for variable-length strings: the default
// 1 MiB buffer is allocated and cleared on every such write or read, which costs more than the
// strings themselves.
Handle string_transfer() {
  Handle x(checked("H5Pcreate(transfer)", [] { return H5Pcreate(H5P_DATASET_XFER); }), H5Pclose);
  checked("H5Pset_buffer", [&] { return H5Pset_buffer(x.id(), 64 * 1024, nullptr, nullptr); });
  return x;
}

std::string no_collective_causes(std::uint32_t cause) {
  struct Named {
    std::uint32_t bit;
    const char* text;
  };
  static constexpr Named names[] = {
      {H5D_MPIO_SET_INDEPENDENT, "independent transfer requested"},
      {H5D_MPIO_DATATYPE_CONVERSION, "datatype conversion"},
      {H5D_MPIO_DATA_TRANSFORMS, "data transform"},
      {H5D_MPIO_MPI_OPT_TYPES_ENV_VAR_DISABLED, "MPI derived types disabled"},
      {H5D_MPIO_NOT_SIMPLE_OR_SCALAR_DATASPACES, "dataspace not simple or scalar"},
      {H5D_MPIO_NOT_CONTIGUOUS_OR_CHUNKED_DATASET, "layout neither contiguous nor chunked"},
      {H5D_MPIO_PARALLEL_FILTERED_WRITES_DISABLED, "parallel filtered writes disabled"},
      {H5D_MPIO_ERROR_WHILE_CHECKING_COLLECTIVE_POSSIBLE, "error while checking whether collective is possible"},
  };
  std::string out;
  for (const auto& n : names)
    if (cause & n.bit) out += (out.empty() ? "" : ", ") + std::string(n.text);
  return out.empty() ? "no cause reported" : out;
}

}  // namespace

// ---------------------------------------------------------------------------------------- Handle

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    if (valid()) {
      QuietErrors quiet;
      closer_(id_);
    }
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

Handle::~Handle() {
  if (valid()) {
    QuietErrors quiet;
    closer_(id_);
  }
}

void Handle::close(const std::string& what) {
  if (!valid()) return;
  const hid_t id = std::exchange(id_, H5I_INVALID_HID);
  checked("close " + what, [&] { return closer_(id); });
}

// ---------------------------------------------------------------------------------- PropertyList

PropertyList::PropertyList(hid_t id) : handle_(id, H5Pclose) {}

PropertyList PropertyList::file_access_mpio(MPI_Comm comm) {
  PropertyList p(checked("H5Pcreate(file access)", [] { return H5Pcreate(H5P_FILE_ACCESS); }));
  checked("H5Pset_fapl_mpio", [&] { return H5Pset_fapl_mpio(p.id(), comm, MPI_INFO_NULL); });
  checked("H5Pset_all_coll_metadata_ops", [&] { return H5Pset_all_coll_metadata_ops(p.id(), true); });
  checked("H5Pset_coll_metadata_write", [&] { return H5Pset_coll_metadata_write(p.id(), true); });
  return p;
}

PropertyList PropertyList::transfer_collective() {
  PropertyList p(checked("H5Pcreate(transfer)", [] { return H5Pcreate(H5P_DATASET_XFER); }));
  checked("H5Pset_dxpl_mpio", [&] { return H5Pset_dxpl_mpio(p.id(), H5FD_MPIO_COLLECTIVE); });
  return p;
}

// ------------------------------------------------------------------------------------- Dataspace

Dataspace::Dataspace(hid_t id) : handle_(id, H5Sclose) {}

Dataspace Dataspace::scalar() {
  return Dataspace(checked("H5Screate(scalar)", [] { return H5Screate(H5S_SCALAR); }));
}

Dataspace Dataspace::simple(const std::vector<hsize_t>& dims) {
  return Dataspace(checked("H5Screate_simple", [&] {
    return H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  }));
}

std::vector<hsize_t> Dataspace::dims() const { return extent(id(), "dataspace"); }

hsize_t Dataspace::elements() const { return product(dims()); }

hssize_t Dataspace::selected() const {
  return checked("H5Sget_select_npoints", [&] { return H5Sget_select_npoints(id()); });
}

void Dataspace::select_none() { checked("H5Sselect_none", [&] { return H5Sselect_none(id()); }); }

void Dataspace::select_rows(std::span<const hsize_t> rows) {
  if (rows.empty()) {
    select_none();
    return;
  }
  const auto d = dims();
  if (d.empty() || d.size() > 2) throw Error("select_rows: the dataspace is not 1D or 2D");
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (rows[k] >= d[0] || (k > 0 && rows[k] <= rows[k - 1]))
      throw Error("select_rows: row " + std::to_string(rows[k]) + " out of range or out of order (rows " +
                  std::to_string(d[0]) + ")");
  const bool two = d.size() == 2;
  const hsize_t cols = two ? d[1] : 1;
  auto select = [&](H5S_seloper_t op, hsize_t first, hsize_t count, hsize_t stride, hsize_t block) {
    const hsize_t start[2] = {first, 0}, strides[2] = {stride, 1}, counts[2] = {count, 1},
                  blocks[2] = {block, cols};
    checked("H5Sselect_hyperslab", [&] { return H5Sselect_hyperslab(id(), op, start, strides, counts, blocks); });
  };
  const hsize_t step = rows.size() > 1 ? rows[1] - rows[0] : 1;
  bool even = true;
  for (std::size_t k = 1; k < rows.size() && even; ++k) even = rows[k] - rows[k - 1] == step;
  if (even && step == 1) {
    select(H5S_SELECT_SET, rows[0], 1, 1, rows.size());
  } else if (even) {
    select(H5S_SELECT_SET, rows[0], rows.size(), step, 1);
  } else {
    bool first = true;
    for (std::size_t k = 0; k < rows.size();) {
      std::size_t e = k + 1;
      while (e < rows.size() && rows[e] == rows[e - 1] + 1) ++e;
      select(first ? H5S_SELECT_SET : H5S_SELECT_OR, rows[k], 1, 1, e - k);
      first = false;
      k = e;
    }
  }
}

// -------------------------------------------------------------------------------------- Transfer

Transfer::Transfer() : plist_(PropertyList::transfer_collective()) {}

void Transfer::record(const std::string& what) {
  H5D_mpio_actual_io_mode_t mode = H5D_MPIO_NO_COLLECTIVE;
  checked("H5Pget_mpio_actual_io_mode " + what, [&] { return H5Pget_mpio_actual_io_mode(id(), &mode); });
  ++transfers_;
  if (mode == H5D_MPIO_CONTIGUOUS_COLLECTIVE || mode == H5D_MPIO_CHUNK_COLLECTIVE) return;
  ++noncollective_;
  std::uint32_t local = 0, global = 0;
  checked("H5Pget_mpio_no_collective_cause " + what,
          [&] { return H5Pget_mpio_no_collective_cause(id(), &local, &global); });
  cause_ = what + ": " + no_collective_causes(local | global);
}

// ---------------------------------------------------------------------------------------- Object

namespace {

Handle open_or_create_attribute(hid_t obj, const std::string& name, hid_t file_type, const Dataspace& space,
                                const std::string& what) {
  const htri_t exists = checked("H5Aexists " + what, [&] { return H5Aexists(obj, name.c_str()); });
  if (exists > 0) checked("H5Adelete " + what, [&] { return H5Adelete(obj, name.c_str()); });
  return Handle(checked("H5Acreate2 " + what, [&] {
                  return H5Acreate2(obj, name.c_str(), file_type, space.id(), H5P_DEFAULT, H5P_DEFAULT);
                }),
                H5Aclose);
}

template <class T>
void write_numeric_attribute(hid_t obj, const std::string& name, const std::vector<hsize_t>* dims, const T* data,
                             const std::string& what) {
  const Dataspace space = dims ? Dataspace::simple(*dims) : Dataspace::scalar();
  Handle a = open_or_create_attribute(obj, name, TypeOf<T>::file(), space, what);
  checked("H5Awrite " + what, [&] { return H5Awrite(a.id(), TypeOf<T>::memory(), data); });
  a.close(what);
}

void write_string_attribute(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                            bool scalar, const std::string& what) {
  const Handle type = string_type();
  const Dataspace space = scalar ? Dataspace::scalar() : Dataspace::simple({values.size()});
  Handle a = open_or_create_attribute(obj, name, type.id(), space, what);
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  checked("H5Awrite " + what, [&] { return H5Awrite(a.id(), type.id(), ptrs.data()); });
  a.close(what);
}

struct OpenAttribute {
  Handle attr, type, space;
  hsize_t elements = 0;
};

OpenAttribute open_attribute(hid_t obj, const std::string& name, const std::string& what) {
  OpenAttribute o;
  o.attr = Handle(checked("H5Aopen " + what, [&] { return H5Aopen(obj, name.c_str(), H5P_DEFAULT); }), H5Aclose);
  o.type = Handle(checked("H5Aget_type " + what, [&] { return H5Aget_type(o.attr.id()); }), H5Tclose);
  o.space = Handle(checked("H5Aget_space " + what, [&] { return H5Aget_space(o.attr.id()); }), H5Sclose);
  o.elements = product(extent(o.space.id(), what));
  return o;
}

template <class T>
std::vector<T> read_numeric_attribute(hid_t obj, const std::string& name, const std::string& what) {
  const OpenAttribute a = open_attribute(obj, name, what);
  const H5T_class_t cls = H5Tget_class(a.type.id());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) throw Error(what + ": not a number");
  std::vector<T> out(a.elements);
  checked("H5Aread " + what, [&] { return H5Aread(a.attr.id(), TypeOf<T>::memory(), out.data()); });
  return out;
}

std::vector<std::string> read_string_attribute(hid_t obj, const std::string& name, const std::string& what) {
  const OpenAttribute a = open_attribute(obj, name, what);
  return read_string_values(a.type.id(), a.elements, what,
                            [&](hid_t mem, void* buf) { return H5Aread(a.attr.id(), mem, buf); });
}

template <class T>
T scalar_of(std::vector<T> v, const std::string& what) {
  if (v.size() != 1) throw Error(what + ": expected one value, found " + std::to_string(v.size()));
  return v[0];
}

herr_t collect_attribute_name(hid_t, const char* name, const H5A_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}

herr_t collect_link_name(hid_t, const char* name, const H5L_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}

}  // namespace

template <>
void Object::write_attribute<std::string>(const std::string& name, const std::string& value) const {
  write_string_attribute(id(), name, {value}, true, path_ + "@" + name);
}
template <>
void Object::write_attribute<std::vector<std::string>>(const std::string& name,
                                                       const std::vector<std::string>& value) const {
  write_string_attribute(id(), name, value, false, path_ + "@" + name);
}
template <>
void Object::write_attribute<std::vector<std::int32_t>>(const std::string& name,
                                                        const std::vector<std::int32_t>& value) const {
  const std::vector<hsize_t> dims{value.size()};
  write_numeric_attribute(id(), name, &dims, value.data(), path_ + "@" + name);
}
template <class T>
void Object::write_attribute(const std::string& name, const T& value) const {
  write_numeric_attribute<T>(id(), name, nullptr, &value, path_ + "@" + name);
}
template void Object::write_attribute<double>(const std::string&, const double&) const;
template void Object::write_attribute<std::int64_t>(const std::string&, const std::int64_t&) const;
template void Object::write_attribute<std::uint64_t>(const std::string&, const std::uint64_t&) const;

template <>
std::string Object::read_attribute<std::string>(const std::string& name) const {
  const std::string what = path_ + "@" + name;
  return scalar_of(read_string_attribute(id(), name, what), what);
}
template <>
std::vector<std::string> Object::read_attribute<std::vector<std::string>>(const std::string& name) const {
  return read_string_attribute(id(), name, path_ + "@" + name);
}
template <>
std::vector<std::int32_t> Object::read_attribute<std::vector<std::int32_t>>(const std::string& name) const {
  return read_numeric_attribute<std::int32_t>(id(), name, path_ + "@" + name);
}
template <class T>
T Object::read_attribute(const std::string& name) const {
  const std::string what = path_ + "@" + name;
  return scalar_of(read_numeric_attribute<T>(id(), name, what), what);
}
template double Object::read_attribute<double>(const std::string&) const;
template std::int64_t Object::read_attribute<std::int64_t>(const std::string&) const;
template std::uint64_t Object::read_attribute<std::uint64_t>(const std::string&) const;

bool Object::has_attribute(const std::string& name) const {
  return checked("H5Aexists " + path_ + "@" + name, [&] { return H5Aexists(id(), name.c_str()); }) > 0;
}

std::vector<std::string> Object::attribute_names() const {
  std::vector<std::string> names;
  hsize_t idx = 0;
  checked("H5Aiterate2 " + path_,
          [&] { return H5Aiterate2(id(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attribute_name, &names); });
  return names;
}

bool Object::attribute_is_string(const std::string& name) const {
  const OpenAttribute a = open_attribute(id(), name, path_ + "@" + name);
  return H5Tget_class(a.type.id()) == H5T_STRING;
}

// --------------------------------------------------------------------------------------- Dataset

std::vector<hsize_t> Dataset::dims() const {
  const Dataspace space(checked("H5Dget_space " + path_, [&] { return H5Dget_space(id()); }));
  return space.dims();
}

template <class T>
void Dataset::write_selection(const Dataspace& file_space, hsize_t elements, const T* data, hid_t dxpl,
                              Transfer* xfer) const {
  Dataspace mem = Dataspace::simple({std::max<hsize_t>(elements, 1)});
  if (elements == 0) mem.select_none();
  const T dummy{};
  checked("H5Dwrite " + path_, [&] {
    return H5Dwrite(id(), TypeOf<T>::memory(), mem.id(), file_space.id(), dxpl, elements ? data : &dummy);
  });
  if (xfer) xfer->record(path_);
}

template <class T>
void Dataset::write_rows(std::span<const hsize_t> rows, std::span<const T> data, Transfer& xfer) const {
  Dataspace space(checked("H5Dget_space " + path_, [&] { return H5Dget_space(id()); }));
  const auto d = space.dims();
  const hsize_t row_length = d.size() == 2 ? d[1] : 1;
  if (data.size() != rows.size() * row_length)
    throw Error("write_rows " + path_ + ": " + std::to_string(data.size()) + " values for " +
                std::to_string(rows.size()) + " rows of " + std::to_string(row_length));
  space.select_rows(rows);
  write_selection(space, data.size(), data.data(), xfer.id(), &xfer);
}

template <class T>
void Dataset::write_all(std::span<const T> data, Transfer& xfer) const {
  Dataspace space(checked("H5Dget_space " + path_, [&] { return H5Dget_space(id()); }));
  if (data.size() != space.elements())
    throw Error("write_all " + path_ + ": " + std::to_string(data.size()) + " values for " +
                std::to_string(space.elements()) + " elements");
  write_selection(space, data.size(), data.data(), xfer.id(), &xfer);
}

template <class T>
void Dataset::write_none(Transfer& xfer) const {
  Dataspace space(checked("H5Dget_space " + path_, [&] { return H5Dget_space(id()); }));
  space.select_none();
  write_selection<T>(space, 0, nullptr, xfer.id(), &xfer);
}

template <class T>
void Dataset::write(std::span<const T> data) const {
  const Dataspace space(checked("H5Dget_space " + path_, [&] { return H5Dget_space(id()); }));
  if (data.size() != space.elements())
    throw Error("write " + path_ + ": " + std::to_string(data.size()) + " values for " +
                std::to_string(space.elements()) + " elements");
  write_selection(space, data.size(), data.data(), H5P_DEFAULT, nullptr);
}

template <class T>
std::vector<T> Dataset::read() const {
  const Handle type(checked("H5Dget_type " + path_, [&] { return H5Dget_type(id()); }), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.id());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) throw Error(path_ + ": not a numeric dataset");
  std::vector<T> out(product(dims()));
  if (out.empty()) return out;
  checked("H5Dread " + path_,
          [&] { return H5Dread(id(), TypeOf<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()); });
  return out;
}

void Dataset::write_strings(const std::vector<std::string>& values) const {
  const Handle type = string_type();
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  if (ptrs.size() != product(dims()))
    throw Error("write_strings " + path_ + ": " + std::to_string(ptrs.size()) + " values for " +
                std::to_string(product(dims())) + " elements");
  if (ptrs.empty()) return;
  const Handle xfer = string_transfer();
  checked("H5Dwrite " + path_, [&] { return H5Dwrite(id(), type.id(), H5S_ALL, H5S_ALL, xfer.id(), ptrs.data()); });
}

std::vector<std::string> Dataset::read_strings() const {
  const Handle type(checked("H5Dget_type " + path_, [&] { return H5Dget_type(id()); }), H5Tclose);
  const hsize_t n = product(dims());
  if (n == 0) return {};
  const Handle xfer = string_transfer();
  return read_string_values(type.id(), n, path_, [&](hid_t mem, void* buf) {
    return H5Dread(id(), mem, H5S_ALL, H5S_ALL, xfer.id(), buf);
  });
}

#define KICKGAS_H5_DATASET_TYPE(T)                                                                  \
  template void Dataset::write_rows<T>(std::span<const hsize_t>, std::span<const T>, Transfer&) const; \
  template void Dataset::write_all<T>(std::span<const T>, Transfer&) const;                       \
  template void Dataset::write_none<T>(Transfer&) const;                                          \
  template void Dataset::write<T>(std::span<const T>) const;                                      \
  template std::vector<T> Dataset::read<T>() const;
KICKGAS_H5_DATASET_TYPE(double)
KICKGAS_H5_DATASET_TYPE(std::int64_t)
KICKGAS_H5_DATASET_TYPE(std::uint64_t)
#undef KICKGAS_H5_DATASET_TYPE

// ------------------------------------------------------------------------------------------ Node

std::string Node::child_path(const std::string& name) const {
  return (path_.empty() || path_ == "/") ? "/" + name : path_ + "/" + name;
}

Group Node::create_group(const std::string& name) const {
  const std::string p = child_path(name);
  return Group(Handle(checked("H5Gcreate2 " + p,
                              [&] { return H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT); }),
                      H5Gclose),
               p);
}

Group Node::open_group(const std::string& name) const {
  const std::string p = child_path(name);
  return Group(Handle(checked("H5Gopen2 " + p, [&] { return H5Gopen2(id(), name.c_str(), H5P_DEFAULT); }), H5Gclose), p);
}

template <class T>
Dataset Node::create_dataset(const std::string& name, const std::vector<hsize_t>& dims) const {
  const std::string p = child_path(name);
  const Dataspace space = Dataspace::simple(dims);
  return Dataset(Handle(checked("H5Dcreate2 " + p,
                                [&] {
                                  return H5Dcreate2(id(), name.c_str(), TypeOf<T>::file(), space.id(), H5P_DEFAULT,
                                                    H5P_DEFAULT, H5P_DEFAULT);
                                }),
                        H5Dclose),
                 p);
}
template Dataset Node::create_dataset<double>(const std::string&, const std::vector<hsize_t>&) const;
template Dataset Node::create_dataset<std::int64_t>(const std::string&, const std::vector<hsize_t>&) const;
template Dataset Node::create_dataset<std::uint64_t>(const std::string&, const std::vector<hsize_t>&) const;

Dataset Node::create_string_dataset(const std::string& name, hsize_t n) const {
  const std::string p = child_path(name);
  const Dataspace space = Dataspace::simple({n});
  const Handle type = string_type();
  return Dataset(Handle(checked("H5Dcreate2 " + p,
                                [&] {
                                  return H5Dcreate2(id(), name.c_str(), type.id(), space.id(), H5P_DEFAULT,
                                                    H5P_DEFAULT, H5P_DEFAULT);
                                }),
                        H5Dclose),
                 p);
}

Dataset Node::open_dataset(const std::string& name) const {
  const std::string p = child_path(name);
  return Dataset(Handle(checked("H5Dopen2 " + p, [&] { return H5Dopen2(id(), name.c_str(), H5P_DEFAULT); }), H5Dclose), p);
}

bool Node::has(const std::string& name) const {
  return checked("H5Lexists " + child_path(name), [&] { return H5Lexists(id(), name.c_str(), H5P_DEFAULT); }) > 0;
}

bool Node::has_group(const std::string& name) const {
  if (!has(name)) return false;
  const Handle o(checked("H5Oopen " + child_path(name), [&] { return H5Oopen(id(), name.c_str(), H5P_DEFAULT); }),
                 H5Oclose);
  return H5Iget_type(o.id()) == H5I_GROUP;
}

std::vector<std::string> Node::children() const {
  std::vector<std::string> names;
  hsize_t idx = 0;
  checked("H5Literate " + path_,
          [&] { return H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_link_name, &names); });
  return names;
}

// ------------------------------------------------------------------------------------------ File

File File::create(const std::string& path, MPI_Comm comm) {
  const PropertyList fapl = PropertyList::file_access_mpio(comm);
  return File(Handle(checked("create " + path + " (MPI-IO)",
                             [&] { return H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id()); }),
                     H5Fclose),
              "/");
}

File File::create(const std::string& path) {
  return File(Handle(checked("create " + path,
                             [&] { return H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT); }),
                     H5Fclose),
              "/");
}

File File::open_read_only(const std::string& path) {
  return File(Handle(checked("open " + path, [&] { return H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT); }),
                     H5Fclose),
              "/");
}

File File::open_read_only(const std::string& path, MPI_Comm comm) {
  const PropertyList fapl = PropertyList::file_access_mpio(comm);
  return File(Handle(checked("open " + path + " (MPI-IO)",
                             [&] { return H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.id()); }),
                     H5Fclose),
              "/");
}

File File::open_read_write(const std::string& path) {
  return File(Handle(checked("open " + path, [&] { return H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT); }),
                     H5Fclose),
              "/");
}

void File::close() { handle_.close("file"); }

}  // namespace kickgas::h5
