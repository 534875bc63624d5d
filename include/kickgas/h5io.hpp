#pragma once
// Typed RAII wrappers over the HDF5 C API, serial and MPI-IO (in the spirit of HighFive).
//
// Every HDF5 handle is owned by exactly one object and closed by its destructor. A failed call
// throws h5::Error, whose message names the operation and the object and carries the innermost
// messages of the HDF5 error stack; the library's own printing of the error stack is switched
// off for the duration of each call, so nothing is printed behind the caller's back.
//
// Parallel files (File::create(path, comm), File::open_read_only(path, comm)) are shared by all
// ranks of the communicator. Creating a group, dataset or attribute, writing an attribute and
// closing the file are collective: every rank makes the same calls in the same order with the
// same arguments. Raw data goes through a Transfer (H5FD_MPIO_COLLECTIVE): each rank selects the
// rows it owns, possibly none, and after each write the Transfer asks HDF5 how the write was
// really done (H5Pget_mpio_actual_io_mode) and counts the writes that were not collective.
//
// Types: double, std::int64_t, std::uint64_t, std::int32_t (little-endian in the file) and
// UTF-8 variable-length strings, which h5py reads as str.
#include <hdf5.h>
#include <mpi.h>

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace kickgas::h5 {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Owns one hid_t and closes it with the matching H5?close. Move-only.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  ~Handle();

  hid_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closes now and reports a failure (the destructor closes silently).
  void close(const std::string& what);

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

class PropertyList {
 public:
  // File access through MPI-IO on comm, with collective metadata reads and writes.
  static PropertyList file_access_mpio(MPI_Comm comm);
  // Raw-data transfer with H5FD_MPIO_COLLECTIVE.
  static PropertyList transfer_collective();
  hid_t id() const { return handle_.id(); }

 private:
  explicit PropertyList(hid_t id);
  Handle handle_;
};

class Dataspace {
 public:
  static Dataspace scalar();
  static Dataspace simple(const std::vector<hsize_t>& dims);
  explicit Dataspace(hid_t id);  // takes ownership

  std::vector<hsize_t> dims() const;
  hsize_t elements() const;        // of the extent
  hssize_t selected() const;       // elements in the selection
  void select_none();
  // Whole rows (indices along dimension 0, sorted ascending, no repeats) of a 1D or 2D space:
  // one strided hyperslab when the rows are evenly spaced, else the union of runs of rows.
  void select_rows(std::span<const hsize_t> rows);
  hid_t id() const { return handle_.id(); }

 private:
  Handle handle_;
};

// A collective raw-data transfer and its record of how each write was actually done.
class Transfer {
 public:
  Transfer();
  hid_t id() const { return plist_.id(); }
  // Reads H5Pget_mpio_actual_io_mode after a write (called by Dataset); counts it as
  // non-collective unless HDF5 reports a collective contiguous or collective chunked transfer.
  void record(const std::string& what);
  std::uint64_t transfers() const { return transfers_; }
  std::uint64_t noncollective() const { return noncollective_; }
  // Why the last non-collective transfer was not collective (H5Pget_mpio_no_collective_cause).
  const std::string& noncollective_cause() const { return cause_; }

 private:
  PropertyList plist_;
  std::uint64_t transfers_ = 0, noncollective_ = 0;
  std::string cause_;
};

// Anything that carries attributes: a file (its root group), a group, a dataset.
// T is one of std::string, double, std::int64_t, std::uint64_t, std::vector<std::int32_t>,
// std::vector<std::string>; a scalar T is a scalar attribute, a vector a 1D one.
class Object {
 public:
  template <class T>
  void write_attribute(const std::string& name, const T& value) const;
  template <class T>
  T read_attribute(const std::string& name) const;
  bool has_attribute(const std::string& name) const;
  std::vector<std::string> attribute_names() const;  // in name order
  bool attribute_is_string(const std::string& name) const;
  hid_t id() const { return handle_.id(); }
  const std::string& path() const { return path_; }  // for messages

 protected:
  Object() = default;
  Object(Handle h, std::string path) : handle_(std::move(h)), path_(std::move(path)) {}
  Handle handle_;
  std::string path_;
};

class Dataset : public Object {
 public:
  std::vector<hsize_t> dims() const;

  // Collective writes: every rank of the file's communicator calls one of them.
  // Rows `rows` (sorted ascending) of a 1D or 2D dataset, from `data` (rows.size() x row length,
  // row-major). A rank with no rows takes part with an empty selection.
  template <class T>
  void write_rows(std::span<const hsize_t> rows, std::span<const T> data, Transfer& xfer) const;
  // The whole dataset from this rank, or nothing from this rank (the others write).
  template <class T>
  void write_all(std::span<const T> data, Transfer& xfer) const;
  template <class T>
  void write_none(Transfer& xfer) const;

  // Serial whole-dataset write and read (default transfer).
  template <class T>
  void write(std::span<const T> data) const;
  template <class T>
  std::vector<T> read() const;
  void write_strings(const std::vector<std::string>& values) const;  // serial files only
  std::vector<std::string> read_strings() const;

 private:
  friend class Node;
  Dataset(Handle h, std::string path) : Object(std::move(h), std::move(path)) {}
  template <class T>
  void write_selection(const Dataspace& file_space, hsize_t elements, const T* data, hid_t dxpl,
                       Transfer* xfer) const;
};

class Group;

// A file or a group: holds links to groups and datasets.
class Node : public Object {
 public:
  Group create_group(const std::string& name) const;
  Group open_group(const std::string& name) const;
  // Contiguous dataset of T (double, int64, uint64) with the given extent.
  template <class T>
  Dataset create_dataset(const std::string& name, const std::vector<hsize_t>& dims) const;
  // Dataset of UTF-8 variable-length strings, shape [n].
  Dataset create_string_dataset(const std::string& name, hsize_t n) const;
  Dataset open_dataset(const std::string& name) const;
  bool has(const std::string& name) const;      // a link of this name exists here
  bool has_group(const std::string& name) const;
  std::vector<std::string> children() const;    // link names, in name order

 protected:
  using Object::Object;
  std::string child_path(const std::string& name) const;
};

class Group : public Node {
 private:
  friend class Node;
  using Node::Node;
};

class File : public Node {
 public:
  // Collective over comm: creates (truncates) path with the MPI-IO driver.
  static File create(const std::string& path, MPI_Comm comm);
  // Serial: default driver.
  static File create(const std::string& path);
  static File open_read_only(const std::string& path);
  static File open_read_only(const std::string& path, MPI_Comm comm);  // collective, MPI-IO
  static File open_read_write(const std::string& path);
  // Flushes and closes (collective for a parallel file); throws on failure.
  void close();

 private:
  using Node::Node;
};

// Explicit specializations (defined in h5io.cpp) and instantiations of the typed members.
template <>
void Object::write_attribute<std::string>(const std::string&, const std::string&) const;
template <>
void Object::write_attribute<std::vector<std::string>>(const std::string&, const std::vector<std::string>&) const;
template <>
void Object::write_attribute<std::vector<std::int32_t>>(const std::string&, const std::vector<std::int32_t>&) const;
template <>
std::string Object::read_attribute<std::string>(const std::string&) const;
template <>
std::vector<std::string> Object::read_attribute<std::vector<std::string>>(const std::string&) const;
template <>
std::vector<std::int32_t> Object::read_attribute<std::vector<std::int32_t>>(const std::string&) const;
extern template void Object::write_attribute<double>(const std::string&, const double&) const;
extern template void Object::write_attribute<std::int64_t>(const std::string&, const std::int64_t&) const;
extern template void Object::write_attribute<std::uint64_t>(const std::string&, const std::uint64_t&) const;
extern template double Object::read_attribute<double>(const std::string&) const;
extern template std::int64_t Object::read_attribute<std::int64_t>(const std::string&) const;
extern template std::uint64_t Object::read_attribute<std::uint64_t>(const std::string&) const;

}  // namespace kickgas::h5
