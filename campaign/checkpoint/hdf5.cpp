#include "campaign/checkpoint/hdf5.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "core/io/io_error.hpp"

namespace gp::checkpoint::hdf5 {

namespace {

herr_t collect(unsigned n, const H5E_error2_t* e, void* data) {
  auto* s = static_cast<std::string*>(data);
  if (n < 4 && e->desc && *e->desc) {
    if (!s->empty()) *s += "; ";
    *s += e->desc;
  }
  return 0;
}
}  // namespace

std::string hdf5_message() {
  std::string s;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect, &s);
  H5Eclear2(H5E_DEFAULT);
  return s;
}

void quiet_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::uint64_t field_hash(const std::string& name, const void* data, std::size_t bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  auto mix = [&](std::uint64_t w) {
    h ^= w;
    h *= 0x100000001b3ULL;
    h ^= h >> 29;
  };
  for (unsigned char c : name) mix(c);
  mix(bytes);
  const unsigned char* p = static_cast<const unsigned char*>(data);
  std::size_t k = 0;
  for (; k + 8 <= bytes; k += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + k, 8);
    mix(w);
  }
  for (; k < bytes; ++k) mix(p[k]);
  return h * 0x9e3779b97f4a7c15ULL;
}

std::string shape(const std::vector<hsize_t>& d) {
  std::string s = "[";
  for (std::size_t k = 0; k < d.size(); ++k) {
    if (k) s += ',';
    s += std::to_string(d[k]);
  }
  return s + "]";
}

// ---------------------------------------------------------------------------

Writer::Writer(const std::string& name, const std::string& path) : File(path) {
  Hid fapl(check(H5Pcreate(H5P_FILE_ACCESS), "property list"), H5Pclose);
  // v1.8 object format: metadata checksums, and every HDF5 >= 1.8 reads it
  check(H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18), "libver", path);
  check(H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG), "fclose degree", path);
  check(H5Pset_fapl_core(fapl, image_increment, false), "core driver", path);
  H5FD_file_image_callbacks_t cb = {image_malloc, image_memcpy, image_realloc, image_free,
                                    udata_copy,   udata_free,   &image_};
  check(H5Pset_file_image_callbacks(fapl, &cb), "file image callbacks", path);
  // no modification times in object headers: the same state gives the same bytes
  Hid fcpl(check(H5Pcreate(H5P_FILE_CREATE), "property list"), H5Pclose);
  check(H5Pset_obj_track_times(fcpl, false), "object times", path);
  file = Hid(check(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, fcpl, fapl), "cannot create"), H5Fclose);
}

Writer::~Writer() {
  file = Hid();  // closes the file first: its image is handed to image_
  std::free(image_.buffer);
}

std::pair<const unsigned char*, std::size_t> Writer::finish() {
  check(H5Fflush(file, H5F_SCOPE_GLOBAL), "cannot flush", path_);
  const ssize_t size = H5Fget_file_image(file, nullptr, 0);
  if (size < 0) fail("cannot size the file image");
  const hid_t f = file.release();  // closed here, to see its error
  if (H5Fclose(f) < 0) fail("cannot close");
  if (!image_.buffer) fail("the file image was not handed over at close");
  const auto* data = static_cast<const unsigned char*>(image_.buffer);
  // The image may end in space the close freed; the file is what its
  // superblock (version 2, as libver v1.8 writes it) says: base address and
  // end-of-file address after the signature, version, sizes of offsets and
  // lengths and flags (HDF5 file format specification, "Superblock").
  static const unsigned char signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (std::size_t(size) < 48 || std::memcmp(data, signature, 8) != 0 || (data[8] != 2 && data[8] != 3) || data[9] != 8)
    fail("unexpected superblock in the file image");
  std::uint64_t base = 0, eof = 0;
  std::memcpy(&base, data + 12, 8);
  std::memcpy(&eof, data + 28, 8);
  if (base != 0 || eof < 48 || eof > std::uint64_t(size)) fail("the superblock's end of file is outside the image");
  return {data, std::size_t(eof)};
}

void* Writer::image_malloc(std::size_t n, H5FD_file_image_op_t, void*) { return std::malloc(n); }

void* Writer::image_memcpy(void* d, const void* s, std::size_t n, H5FD_file_image_op_t, void*) {
  return std::memcpy(d, s, n);
}

void* Writer::image_realloc(void* p, std::size_t n, H5FD_file_image_op_t, void*) { return std::realloc(p, n); }

herr_t Writer::image_free(void* p, H5FD_file_image_op_t op, void* u) {
  auto* im = static_cast<Image*>(u);
  if (op == H5FD_FILE_IMAGE_OP_FILE_CLOSE && !im->buffer) im->buffer = p;  // kept for write_image
  else std::free(p);
  return 0;
}

void* Writer::udata_copy(void* u) { return u; }  // the property list's copies share the one Image

herr_t Writer::udata_free(void*) { return 0; }

Hid Writer::group(const std::string& name) {
  Hid gcpl(check(H5Pcreate(H5P_GROUP_CREATE), "property list"), H5Pclose);
  check(H5Pset_obj_track_times(gcpl, false), "object times of", name);
  return Hid(check(H5Gcreate2(file, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), "cannot create group " + name),
             H5Gclose);
}

void Writer::text(const std::string& name, const std::string& s) {
  if (s.find('\0') != std::string::npos) fail(name + " contains a NUL byte");
  Hid type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  H5Tset_size(type, std::max<std::size_t>(1, s.size()));
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  const hsize_t one = 1;
  Hid space(check(H5Screate_simple(1, &one, nullptr), "dataspace"), H5Sclose);
  Hid dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "property list"), H5Pclose);
  check(H5Pset_chunk(dcpl, 1, &one), "chunking of", name);
  check(H5Pset_fletcher32(dcpl), "Fletcher32 filter of", name);
  check(H5Pset_obj_track_times(dcpl, false), "object times of", name);
  Hid ds(check(H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), "cannot create " + name),
         H5Dclose);
  std::string buf = s;
  buf.resize(std::max<std::size_t>(1, s.size()), '\0');
  check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "cannot write", name);
  checksum += field_hash(name, s.data(), s.size());
}

void Writer::attr_strings(const std::string& object, const std::string& name, const std::vector<std::string>& v,
                          bool hash) {
  std::size_t len = 1;
  for (const auto& s : v) len = std::max(len, s.size());
  std::string buf(len * v.size(), '\0');
  for (std::size_t k = 0; k < v.size(); ++k) std::memcpy(buf.data() + k * len, v[k].data(), v[k].size());
  Hid type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  H5Tset_size(type, len);
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  const hsize_t n = v.size();
  Hid space(check(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), "dataspace"), H5Sclose);
  Hid a(check(H5Acreate_by_name(file, object.c_str(), name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
              "cannot create attribute " + object + "@" + name),
        H5Aclose);
  check(H5Awrite(a, type, buf.data()), "cannot write attribute", object + "@" + name);
  if (hash)
    for (const auto& s : v) checksum += field_hash(object + "@" + name, s.data(), s.size());
}

void Writer::link(const std::string& target, const std::string& name) {
  check(H5Lcreate_hard(file, target.c_str(), file, name.c_str(), H5P_DEFAULT, H5P_DEFAULT), "cannot link", name);
}

// ---------------------------------------------------------------------------

Reader::Reader(const std::string& path) : File(path) {
  Hid fapl(check(H5Pcreate(H5P_FILE_ACCESS), "property list"), H5Pclose);
  check(H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG), "fclose degree", path);
  check(H5Pset_file_locking(fapl, false, true), "file locking", path);
  file = Hid(check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), "cannot open (truncated or damaged?)"), H5Fclose);
}

bool Reader::exists(const std::string& name) {
  // checks every link on the way, as H5Lexists needs the parents to exist
  std::size_t pos = 0;
  while ((pos = name.find('/', pos + 1)) != std::string::npos)
    if (H5Lexists(file, name.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  return H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<hsize_t> Reader::dims_of(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) fail("bad dataspace");
  std::vector<hsize_t> d(rank);
  H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return d;
}

void Reader::check_chunks(hid_t ds, const std::string& name) {
  Hid dcpl(check(H5Dget_create_plist(ds), "creation properties of " + name), H5Pclose);
  if (H5Pget_layout(dcpl) != H5D_CHUNKED) fail(name + " is not chunked as grainpress writes it (damaged file?)");
  unsigned flags = 0, cd[8];
  std::size_t ncd = 8;
  char filter_name[64];
  unsigned filter_config = 0;
  if (H5Pget_nfilters(dcpl) != 1 ||
      H5Pget_filter2(dcpl, 0, &flags, &ncd, cd, sizeof filter_name, filter_name, &filter_config) !=
          H5Z_FILTER_FLETCHER32)
    fail(name + " is not filtered by Fletcher32 alone as grainpress writes it (damaged file?)");
  Hid space(check(H5Dget_space(ds), "dataspace of " + name), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 1 || rank > 8) fail("bad dataspace of " + name);
  std::vector<hsize_t> chunk(rank);
  if (H5Pget_chunk(dcpl, rank, chunk.data()) != rank) fail("bad chunk shape of " + name);
  Hid type(check(H5Dget_type(ds), "type of " + name), H5Tclose);
  hsize_t expected = H5Tget_size(type);
  for (hsize_t c : chunk) expected *= c;
  expected += 4;  // the Fletcher32 checksum after the chunk's bytes
  hsize_t n = 0;
  check(H5Dget_num_chunks(ds, space, &n), "cannot count the chunks of", name);
  std::vector<hsize_t> offset(rank);
  for (hsize_t k = 0; k < n; ++k) {
    unsigned mask = 0;
    haddr_t addr = 0;
    hsize_t size = 0;
    check(H5Dget_chunk_info(ds, space, k, offset.data(), &mask, &addr, &size), "cannot locate a chunk of", name);
    if (mask != 0 || size != expected)
      fail(name + ": chunk " + std::to_string(k) + " is stored in " + std::to_string(size) + " bytes, expected " +
           std::to_string(expected) + " (damaged file?)");
  }
}

hsize_t Reader::length(const std::string& name) {
  Hid ds(check(H5Dopen2(file, name.c_str(), H5P_DEFAULT), "missing dataset " + name), H5Dclose);
  Hid space(check(H5Dget_space(ds), "dataspace of " + name), H5Sclose);
  const auto d = dims_of(space);
  if (d.empty()) fail(name + " is a scalar, expected an array");
  return d[0];
}

std::string Reader::text(const std::string& name) {
  Hid ds(check(H5Dopen2(file, name.c_str(), H5P_DEFAULT), "missing dataset " + name), H5Dclose);
  Hid ftype(check(H5Dget_type(ds), "type of " + name), H5Tclose);
  if (H5Tget_class(ftype) != H5T_STRING) fail(name + " is not a string");
  const std::size_t len = H5Tget_size(ftype);
  Hid type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  H5Tset_size(type, len);
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  std::string buf(len, '\0');
  check_chunks(ds, name);
  check(H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()),
        "cannot read (checksum mismatch or truncated file?)", name);
  buf.resize(std::strlen(buf.c_str()));
  checksum += field_hash(name, buf.data(), buf.size());
  return buf;
}

std::vector<std::string> Reader::attr_strings(const std::string& object, const std::string& name) {
  const std::string full = object + "@" + name;
  Hid a(
      check(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), "missing attribute " + full),
      H5Aclose);
  Hid ftype(check(H5Aget_type(a), "type of " + full), H5Tclose);
  if (H5Tget_class(ftype) != H5T_STRING || H5Tis_variable_str(ftype) > 0) fail(full + " is not a fixed-length string");
  const std::size_t len = H5Tget_size(ftype);
  Hid space(check(H5Aget_space(a), "dataspace of " + full), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) fail("bad dataspace of " + full);
  Hid type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  H5Tset_size(type, len);
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  std::string buf(len * std::size_t(n), '\0');
  check(H5Aread(a, type, buf.data()), "cannot read attribute", full);
  std::vector<std::string> out;
  for (hssize_t k = 0; k < n; ++k) {
    std::string s(buf.data() + k * len, len);
    s.resize(std::strlen(s.c_str()));
    checksum += field_hash(full, s.data(), s.size());
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::string> Reader::attribute_names(const std::string& object) {
  std::vector<std::string> names;
  auto add = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
  };
  hsize_t idx = 0;
  check(H5Aiterate_by_name(file, object.c_str(), H5_INDEX_NAME, H5_ITER_INC, &idx, add, &names, H5P_DEFAULT),
        "cannot list attributes of", object);
  return names;
}

// ---------------------------------------------------------------------------

void write_image(const std::filesystem::path& path, const std::filesystem::path& tmp, const unsigned char* data,
                 std::size_t size) {
  auto fail = [&](const char* what, int err) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw CheckpointError("checkpoint '" + path.string() + "': " + what + " " + tmp.string() + ": " +
                          io_error_text(err));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create", errno);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t k = ::write(fd, data + done, size - done);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) {
      const int err = k < 0 ? errno : EIO;
      ::close(fd);
      fail("cannot write", err);
    }
    done += std::size_t(k);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail("cannot sync", err);
  }
  if (::close(fd) != 0) fail("cannot close", errno);
}

}  // namespace gp::checkpoint::hdf5
