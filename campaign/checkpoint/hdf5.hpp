#pragma once
// The HDF5 layer under the checkpoints (campaign/checkpoint/checkpoint.cpp
// says what goes in a file; this, how): HDF5 errors as CheckpointError, RAII
// identifiers, typed dataset and attribute writers and readers that keep the
// content checksum, the writer's in-memory file image (the core driver) and
// the write(2) of that image to the disk.
//
// HDF5 (serial) is not thread-safe: use from one thread.
#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "campaign/checkpoint/checkpoint.hpp"

namespace gp::checkpoint::hdf5 {

// ---------------------------------------------------------------------------
// HDF5 errors become exceptions; its automatic printing is off.

// HDF5's error stack as one line (its first messages), then cleared.
std::string hdf5_message();
void quiet_hdf5();

// Owns one HDF5 identifier.
class Hid {
 public:
  Hid() = default;
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Hid(Hid&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Hid& operator=(Hid&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  ~Hid() {
    if (id_ >= 0 && close_) close_(id_);
  }
  operator hid_t() const { return id_; }
  hid_t release() {
    const hid_t id = id_;
    id_ = -1;
    return id;
  }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Content checksum: the sum (mod 2^64) of one hash per field over its name
// and bytes, so writer and reader may visit fields in any order but must
// visit the same fields with the same bytes.
std::uint64_t field_hash(const std::string& name, const void* data, std::size_t bytes);

// The HDF5 types of the element types the checkpoint stores, in memory
// (native) and in the file (little-endian, the width of the type): one row each.
template <class T>
std::pair<hid_t, hid_t> hdf5_types() {
  if constexpr (std::is_same_v<T, double>) return {H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE};
  else if constexpr (std::is_same_v<T, std::int64_t>) return {H5T_NATIVE_INT64, H5T_STD_I64LE};
  else if constexpr (std::is_same_v<T, std::uint64_t>) return {H5T_NATIVE_UINT64, H5T_STD_U64LE};
  else if constexpr (std::is_same_v<T, std::int32_t>) return {H5T_NATIVE_INT32, H5T_STD_I32LE};
  else if constexpr (std::is_same_v<T, std::uint32_t>) return {H5T_NATIVE_UINT32, H5T_STD_U32LE};
  else if constexpr (std::is_same_v<T, std::int8_t>) return {H5T_NATIVE_INT8, H5T_STD_I8LE};
  else if constexpr (std::is_same_v<T, std::uint8_t>) return {H5T_NATIVE_UINT8, H5T_STD_U8LE};
  else static_assert(sizeof(T) == 0, "no HDF5 type for this element type");
}
template <class T>
hid_t mem_type() {
  return hdf5_types<T>().first;
}
template <class T>
hid_t file_type() {
  return hdf5_types<T>().second;
}

// "[2,3]": a dataset's shape for messages.
std::string shape(const std::vector<hsize_t>& d);

// Shared by writer and reader: the file, its name for messages, the checksum.
class File {
 public:
  explicit File(std::string path) : path_(std::move(path)) {}
  [[noreturn]] void fail(const std::string& what) const {
    const std::string h = hdf5_message();
    throw CheckpointError("checkpoint '" + path_ + "': " + what + (h.empty() ? "" : " (HDF5: " + h + ")"));
  }
  hid_t check(hid_t id, const std::string& what) const {
    if (id < 0) fail(what);
    return id;
  }
  void check(herr_t rc, const char* what, const std::string& name) const {
    if (rc < 0) fail(std::string(what) + " " + name);
  }
  Hid file;
  std::uint64_t checksum = 0;

 protected:
  std::string path_;
};

// ---------------------------------------------------------------------------

class Writer : public File {
 public:
  // The file is built in memory (the core driver without a backing store):
  // HDF5 never writes to the disk, so a full disk can never fail one of its
  // calls. (HDF5 1.10 leaves a file whose flush or close failed half-closed
  // in its table, and its exit handler then crashes on it.) The image is
  // taken over at close by the callbacks below and written by write_image.
  // `name`: the file's name inside HDF5 (never created: the temporary's);
  // `path`: the checkpoint's, for messages.
  Writer(const std::string& name, const std::string& path);
  ~Writer();

  // Flushes and closes the file; returns its image (owned by the writer).
  std::pair<const unsigned char*, std::size_t> finish();

 private:
  static constexpr std::size_t image_increment = std::size_t(8) << 20;  // the in-memory file grows by 8 MiB
  struct Image {
    void* buffer = nullptr;  // the file's bytes once it is closed
  } image_;
  static void* image_malloc(std::size_t n, H5FD_file_image_op_t, void*);
  static void* image_memcpy(void* d, const void* s, std::size_t n, H5FD_file_image_op_t, void*);
  static void* image_realloc(void* p, std::size_t n, H5FD_file_image_op_t, void*);
  static herr_t image_free(void* p, H5FD_file_image_op_t op, void* u);
  static void* udata_copy(void* u);
  static herr_t udata_free(void*);

 public:
  Hid group(const std::string& name);

  // A chunked dataset with the Fletcher32 filter; `hash`: part of the content checksum.
  template <class T>
  void dataset(const std::string& name, const T* data, std::vector<hsize_t> dims, bool hash = true) {
    std::size_t count = 1;
    for (hsize_t d : dims) count *= d;
    std::vector<hsize_t> maxdims = dims, chunk = dims;
    for (std::size_t k = 0; k < dims.size(); ++k)
      if (dims[k] == 0) {
        maxdims[k] = H5S_UNLIMITED;
        chunk[k] = 1;
      }
    // chunks of at most about 1 MiB: halve the largest dimension until they fit
    auto chunk_bytes = [&] {
      std::size_t b = sizeof(T);
      for (hsize_t c : chunk) b *= c;
      return b;
    };
    while (chunk_bytes() > (1u << 20)) {
      auto big = std::max_element(chunk.begin(), chunk.end());
      *big = (*big + 1) / 2;
    }
    Hid space(check(H5Screate_simple(int(dims.size()), dims.data(), maxdims.data()), "dataspace " + name), H5Sclose);
    Hid dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "property list"), H5Pclose);
    check(H5Pset_chunk(dcpl, int(chunk.size()), chunk.data()), "chunking of", name);
    check(H5Pset_fletcher32(dcpl), "Fletcher32 filter of", name);
    check(H5Pset_obj_track_times(dcpl, false), "object times of", name);
    Hid ds(check(H5Dcreate2(file, name.c_str(), file_type<T>(), space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                 "cannot create " + name),
           H5Dclose);
    if (count > 0) check(H5Dwrite(ds, mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "cannot write", name);
    if (hash) checksum += field_hash(name, data, count * sizeof(T));
  }
  template <class T>
  void dataset(const std::string& name, const std::vector<T>& v, std::vector<hsize_t> dims, bool hash = true) {
    dataset(name, v.data(), std::move(dims), hash);
  }

  // Text as a one-element dataset of a fixed-length string (h5dump shows it).
  void text(const std::string& name, const std::string& s);

  template <class T>
  void attr_array(const std::string& object, const std::string& name, const T* v, hsize_t n, bool hash = true) {
    Hid space(check(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), "dataspace"), H5Sclose);
    Hid a(check(H5Acreate_by_name(file, object.c_str(), name.c_str(), file_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT,
                                  H5P_DEFAULT),
                "cannot create attribute " + object + "@" + name),
          H5Aclose);
    check(H5Awrite(a, mem_type<T>(), v), "cannot write attribute", object + "@" + name);
    if (hash) checksum += field_hash(object + "@" + name, v, n * sizeof(T));
  }
  template <class T>
  void attr(const std::string& object, const std::string& name, T v, bool hash = true) {
    attr_array(object, name, &v, 1, hash);
  }
  // Fixed-length string attribute(s); one string is a scalar attribute.
  void attr_strings(const std::string& object, const std::string& name, const std::vector<std::string>& v,
                    bool hash = true);

  // `name` as a second hard link to the object at `target` (H5MD's shared step and time).
  void link(const std::string& target, const std::string& name);
};

// ---------------------------------------------------------------------------

class Reader : public File {
 public:
  explicit Reader(const std::string& path);

  bool exists(const std::string& name);

  std::vector<hsize_t> dims_of(hid_t space);

  // Refuses a dataset whose layout is not the writer's (chunked, Fletcher32
  // alone) or one of whose chunks is not stored in the chunk's bytes and the
  // 4-byte checksum. HDF5 1.10's Fletcher32 filter reads before its buffer
  // (and crashes) on a chunk shorter than its checksum, a size only a damaged
  // chunk index can give; no read reaches the filter without this check.
  void check_chunks(hid_t ds, const std::string& name);

  template <class T>
  std::vector<T> dataset(const std::string& name, const std::vector<hsize_t>& expected, bool hash = true) {
    Hid ds(check(H5Dopen2(file, name.c_str(), H5P_DEFAULT), "missing dataset " + name), H5Dclose);
    Hid space(check(H5Dget_space(ds), "dataspace of " + name), H5Sclose);
    const std::vector<hsize_t> d = dims_of(space);
    if (d != expected) fail(name + " has shape " + shape(d) + ", expected " + shape(expected));
    std::size_t count = 1;
    for (hsize_t x : d) count *= x;
    std::vector<T> v(count);
    check_chunks(ds, name);
    if (count > 0)
      check(H5Dread(ds, mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
            "cannot read (checksum mismatch or truncated file?)", name);
    if (hash) checksum += field_hash(name, v.data(), count * sizeof(T));
    return v;
  }
  // Length of the first dimension of a dataset (to size the others from it).
  hsize_t length(const std::string& name);

  std::string text(const std::string& name);

  template <class T>
  std::vector<T> attr_array(const std::string& object, const std::string& name, hsize_t n, bool hash = true) {
    const std::string full = object + "@" + name;
    Hid a(check(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
                "missing attribute " + full),
          H5Aclose);
    Hid space(check(H5Aget_space(a), "dataspace of " + full), H5Sclose);
    const hssize_t have = H5Sget_simple_extent_npoints(space);
    if (have != hssize_t(n)) fail(full + " has " + std::to_string(have) + " values, expected " + std::to_string(n));
    std::vector<T> v(n);
    check(H5Aread(a, mem_type<T>(), v.data()), "cannot read attribute", full);
    if (hash) checksum += field_hash(full, v.data(), n * sizeof(T));
    return v;
  }
  template <class T>
  T attr(const std::string& object, const std::string& name) {
    return attr_array<T>(object, name, 1)[0];
  }
  std::vector<std::string> attr_strings(const std::string& object, const std::string& name);
  std::vector<std::string> attribute_names(const std::string& object);
};

// ---------------------------------------------------------------------------

// Writes `size` bytes to a new file `tmp` and syncs it; on failure removes
// it and throws naming `path`, `tmp` and the cause.
void write_image(const std::filesystem::path& path, const std::filesystem::path& tmp, const unsigned char* data,
                 std::size_t size);

}  // namespace gp::checkpoint::hdf5
