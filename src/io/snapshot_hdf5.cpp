// HDF5 snapshot reader and writer (docs/format.md "Snapshot file": version 2, the H5MD 1.1
// layout, written and read; version 1 read), on the HDF5 C API. The reader accepts any chunking, deflate compression (with or without shuffle)
// and numeric storage type (HDF5 converts to the native type) and ignores unknown groups and
// attributes.
#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "granmix/snapshot_hdf5.hpp"
#include "granmix/atomic_file.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/number_text.hpp"
#include "hdf5_common.hpp"

namespace granmix {
namespace {

using H5Id = h5::Id;
void quiet_hdf5() { h5::quiet(); }
std::string hdf5_reason() { return h5::reason(); }

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("snapshot " + path + ": " + what);
}
[[noreturn]] void fail_h5(const std::string& path, const std::string& what) { fail(path, what + hdf5_reason()); }

// What a reader may trust about the file: its real size bounds every allocation.
struct Source {
  const std::string& path;
  std::size_t file_size;
  const unsigned char* bytes;
  std::size_t base;  // offset of the HDF5 signature (addresses in the file are relative to it)
};

std::uint64_t le(const unsigned char* p, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// The offset of the first `len` bytes equal to `pat` at or after `from`, or SIZE_MAX.
std::size_t find_bytes(const unsigned char* b, std::size_t n, std::size_t from, const void* pat, std::size_t len) {
  if (from >= n) return SIZE_MAX;
  const void* hit = ::memmem(b + from, n - from, pat, len);
  return hit ? static_cast<std::size_t>(static_cast<const unsigned char*>(hit) - b) : SIZE_MAX;
}

// libhdf5 1.10 reads variable-length strings out of the file's global heap trusting what it
// finds there (asserts, not checks): a collection with a zero-sized object makes it loop for
// ever, an object index or length that does not match the heap makes it read or write out of
// bounds. Before the variable-length string attribute `attr` is read, this checks every global
// heap collection in the image (walking it as libhdf5 does) and the attribute's reference into
// one (length, collection address, object index): it must name an existing object of that
// very length.
// Returns "" when safe, else what is wrong.
std::string check_global_heaps(const Source& src, const char* attr) {
  const unsigned char* b = src.bytes;
  const std::size_t n = src.file_size;
  // sizes of offsets and lengths from the superblock: this check assumes 8 and 8
  const unsigned char* sb = b + src.base;
  if (src.base + 16 > n) return "truncated superblock";
  const int sb_version = sb[8];
  const std::size_t at = sb_version <= 1 ? 13 : 9;
  if (src.base + at + 2 > n || sb[at] != 8 || sb[at + 1] != 8) return "unsupported sizes of offsets or lengths";
  std::map<std::uint64_t, std::map<std::uint32_t, std::uint64_t>> heaps;  // address -> index -> size
  std::size_t skip_until = 0;
  for (std::size_t off = find_bytes(b, n, 0, "GCOL", 4); off != SIZE_MAX && off + 16 <= n; off = find_bytes(b, n, off + 1, "GCOL", 4)) {
    if (off < skip_until) continue;
    if (b[off + 4] != 1) return "global heap collection with an unknown version";
    const std::uint64_t size = le(b + off + 8, 8);
    if (size < 16 || size > n - off) return "global heap collection larger than the file";
    std::map<std::uint32_t, std::uint64_t> objects;
    std::size_t p = off + 16;
    const std::size_t end = off + static_cast<std::size_t>(size);
    while (p < end) {
      if (p + 16 > end) break;  // a tail too small for a header: free space
      const std::uint32_t idx = static_cast<std::uint32_t>(le(b + p, 2));
      const std::uint64_t osize = le(b + p + 8, 8);
      if (osize > end - p) return "global heap object larger than its collection";
      const std::uint64_t need = idx > 0 ? 16 + ((osize + 7) & ~std::uint64_t(7)) : osize;
      if (need < 16 || need > end - p) return "malformed global heap object";
      if (idx > 0 && !objects.emplace(idx, osize).second) return "two global heap objects with one index";
      p += static_cast<std::size_t>(need);
    }
    if (off < src.base) return "global heap collection before the superblock";
    heaps[off - src.base] = std::move(objects);
    skip_until = end;
  }
  // The attribute's own reference (4-byte length, 8-byte collection address, 4-byte object
  // index) is its data, at the end of its attribute message: name, datatype and dataspace
  // sizes in the message header give its place (version 1 pads each part to 8 bytes).
  const std::string key = std::string(attr) + '\0';
  bool found = false;
  for (std::size_t pos = find_bytes(b, n, 9, key.data(), key.size()); pos != SIZE_MAX && pos + key.size() <= n;
       pos = find_bytes(b, n, pos + 1, key.data(), key.size())) {
    for (const std::size_t hdr : {pos - 8, pos - 9}) {
      const int version = b[hdr];
      if (!((version == 1 || version == 2) && hdr == pos - 8) && !(version == 3 && hdr == pos - 9)) continue;
      if (le(b + hdr + 2, 2) != key.size()) continue;
      const std::uint64_t dt = le(b + hdr + 4, 2), ds = le(b + hdr + 6, 2);
      auto pad = [&](std::uint64_t v) { return version == 1 ? (v + 7) & ~std::uint64_t(7) : v; };
      const std::uint64_t data = pos + pad(key.size()) + pad(dt) + pad(ds);
      if (data + 16 > n) continue;
      found = true;
      const auto h = heaps.find(le(b + data + 4, 8));
      if (h == heaps.end()) return "variable-length data outside any global heap collection";
      const auto o = h->second.find(static_cast<std::uint32_t>(le(b + data + 12, 4)));
      if (o == h->second.end() || o->second != le(b + data, 4))
        return "variable-length data that does not match the global heap";
    }
  }
  if (!found) return "cannot locate the attribute's data";
  return "";
}

bool has_attr(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

// One element (scalar dataspace or a simple one with exactly one point).
bool single_element(hid_t space) {
  const H5S_class_t c = H5Sget_simple_extent_type(space);
  if (c == H5S_SCALAR) return true;
  return c == H5S_SIMPLE && H5Sget_simple_extent_npoints(space) == 1;
}

// A numeric file type that HDF5's converters handle as a plain number: one of the standard
// IEEE floats or integers (a corrupted type can declare odd precisions and offsets).
bool plain_number_type(hid_t t) {
  static const hid_t* const kinds[] = {&H5T_IEEE_F32LE_g, &H5T_IEEE_F32BE_g, &H5T_IEEE_F64LE_g, &H5T_IEEE_F64BE_g,
                                       &H5T_STD_I8LE_g,   &H5T_STD_I8BE_g,   &H5T_STD_U8LE_g,   &H5T_STD_U8BE_g,
                                       &H5T_STD_I16LE_g,  &H5T_STD_I16BE_g,  &H5T_STD_U16LE_g,  &H5T_STD_U16BE_g,
                                       &H5T_STD_I32LE_g,  &H5T_STD_I32BE_g,  &H5T_STD_U32LE_g,  &H5T_STD_U32BE_g,
                                       &H5T_STD_I64LE_g,  &H5T_STD_I64BE_g,  &H5T_STD_U64LE_g,  &H5T_STD_U64BE_g};
  const H5T_class_t c = H5Tget_class(t);
  if (c != H5T_FLOAT && c != H5T_INTEGER) return false;
  for (const hid_t* k : kinds)
    if (H5Tequal(t, *k) > 0) return true;
  H5Eclear2(H5E_DEFAULT);
  return false;
}

// libhdf5 1.10 allocates a metadata block of the size the file declares before it checks
// that the block lies inside the file: a corrupted object header size or continuation length
// makes it request gigabytes or petabytes (out of a 14 KB file). These checks look at the
// bytes first: the object header at `addr` (relative to the base), each continuation chunk
// it points to, and every local heap, must lie inside the file. Returns "" or what is wrong.
// An attribute message: its name, datatype, dataspace and data must fit in the message
// (libhdf5 1.10 copies element size x points bytes of data without checking).
std::string check_attribute_message(const unsigned char* m, std::uint64_t msize) {
  if (msize < 8) return "attribute message too short";
  const int version = m[0];
  if (version < 1 || version > 3) return "attribute message with an unknown version";
  if (version >= 2 && (m[1] & 0x03)) return "attribute with a shared datatype or dataspace (not supported)";
  const std::uint64_t name = le(m + 2, 2), dt = le(m + 4, 2), ds = le(m + 6, 2);
  auto pad = [&](std::uint64_t v) { return version == 1 ? (v + 7) & ~std::uint64_t(7) : v; };
  const std::uint64_t at_dt = (version == 3 ? 9 : 8) + pad(name), at_ds = at_dt + pad(dt), at_data = at_ds + pad(ds);
  if (at_data > msize || dt < 8 || ds < 2) return "attribute message parts larger than the message";
  // the name's length counts its terminating NUL, which must be there (libhdf5 strdup()s it)
  if (name < 1 || m[(version == 3 ? 9 : 8) + name - 1] != 0) return "attribute name not terminated";
  const unsigned char* t = m + at_dt;
  const std::uint64_t elem = le(t + 4, 4);
  const int tclass = t[0] & 0x0f, tversion = t[0] >> 4;
  // libhdf5 decodes every attribute of an object it is asked about (H5Aexists), and strdup()s
  // the member names of compound and enumerated types without bounds: an enum declaring 503
  // members in a 20-byte type read past the message. granmix reads only numbers and strings.
  if (tclass == 5 || tclass == 6 || tclass == 7 || tclass == 10 || tclass > 10)
    return "attribute of an opaque, compound, reference or array type (granmix reads none)";
  if (tclass == 8) {  // enumeration (h5py's bool): an integer base type, then the names, then the values
    const unsigned members = static_cast<unsigned>(le(t + 1, 2));
    const std::uint64_t end = pad(dt);
    if (dt < 20 || (t[8] & 0x0f) != 0) return "enumerated attribute type with a non-integer base";
    const std::uint64_t base_size = le(t + 12, 4);
    std::uint64_t q = 8 + 12;
    for (unsigned k = 0; k < members; ++k) {
      const void* nul = q < dt ? std::memchr(t + q, 0, dt - q) : nullptr;
      if (!nul) return "enumerated attribute type with member names beyond its message";
      const std::uint64_t len = static_cast<const unsigned char*>(nul) - (t + q) + 1;
      q += tversion < 3 ? (len + 7) & ~std::uint64_t(7) : len;
    }
    if (q > end || static_cast<long double>(members) * base_size > static_cast<long double>(end - q))
      return "enumerated attribute type larger than its message";
  }
  // variable-length data are stored as 16-byte heap references: libhdf5 sizes the buffer by
  // the declared size but copies 16 bytes per element
  if ((t[0] & 0x0f) == 9 && elem != 16) return "variable-length attribute with a wrong element size";
  // a variable-length string's base type is one byte (a larger one multiplies the buffer
  // libhdf5 allocates for the string: 12 GB out of a 21 KB file)
  if ((t[0] & 0x0f) == 9 && (t[1] & 0x0f) == 1 && (dt < 16 || le(t + 12, 4) != 1))
    return "variable-length string attribute with a wrong character size";
  const unsigned char* d = m + at_ds;
  const int rank = d[1];
  if (rank > 32) return "attribute dataspace with too many dimensions";
  if (d[0] != 1 && d[0] != 2) return "attribute dataspace with an unknown version";
  const std::uint64_t dims_at = d[0] == 1 ? 8 : 4;
  if (dims_at + 8 * std::uint64_t(rank) > ds) return "attribute dataspace larger than its message";
  long double points = (d[0] == 2 && d[3] == 2) ? 0 : 1;  // version 2 type 2: null dataspace
  for (int k = 0; k < rank; ++k) points *= static_cast<long double>(le(d + dims_at + 8 * k, 8));
  if (points * elem > static_cast<long double>(msize - at_data)) return "attribute data larger than its message";
  return "";
}

// A data layout message: a chunked layout's chunk dimensions must all be > 0 (libhdf5 1.10
// divides by them when it opens the dataset). Versions 1-2: version, rank, class, 5 reserved,
// address, dims (4 bytes); 3: version, class, rank, address, dims (4 bytes); 4: version,
// class, flags, rank, dimension width, dims.
std::string check_layout_message(const unsigned char* m, std::uint64_t msize) {
  if (msize < 2) return "layout message too short";
  const int version = m[0];
  std::uint64_t ndims = 0, at = 0;
  int width = 4;
  if (version == 1 || version == 2) {
    if (msize < 8) return "layout message too short";
    if (m[2] != 2) return "";
    ndims = m[1];
    at = 16;
  } else if (version == 3) {
    if (m[1] != 2) return "";
    if (msize < 3) return "layout message too short";
    ndims = m[2];
    at = 11;
  } else if (version == 4) {
    if (m[1] != 2) return "";
    if (msize < 5) return "layout message too short";
    ndims = m[3];
    width = m[4];
    at = 5;
    if (width < 1 || width > 8) return "layout message with a bad dimension width";
  } else {
    return "layout message with an unknown version";
  }
  if (ndims < 1 || ndims > 33) return "chunked layout with a bad rank";
  if (at + ndims * std::uint64_t(width) > msize) return "layout message larger than its header";
  for (std::uint64_t k = 0; k < ndims; ++k)
    if (le(m + at + k * width, width) == 0) return "chunked layout with a chunk dimension of 0";
  return "";
}

std::string check_object_header(const Source& src, std::uint64_t addr) {
  const unsigned char* b = src.bytes;
  const std::size_t n = src.file_size;
  struct Chunk {
    std::uint64_t at, size;
    bool v2, first;
  };
  std::vector<Chunk> todo;
  auto inside = [&](std::uint64_t at, std::uint64_t len) { return at <= n && len <= n - at; };
  const std::uint64_t a = src.base + addr;
  if (addr > n || !inside(a, 16)) return "object header outside the file";
  bool v2 = false;
  if (std::memcmp(b + a, "OHDR", 4) == 0) {
    v2 = true;
    if (b[a + 4] != 2) return "object header with an unknown version";
    const int flags = b[a + 5];
    std::uint64_t p = a + 6 + ((flags & 0x20) ? 16 : 0) + ((flags & 0x10) ? 4 : 0);
    const int w = 1 << (flags & 3);
    if (!inside(p, w)) return "object header outside the file";
    const std::uint64_t size = le(b + p, w);
    p += w;
    if (!inside(p, size) || !inside(p + size, 4)) return "object header larger than the file";
    todo.push_back({p, size, true, true});
  } else {
    if (b[a] != 1) return "object header with an unknown version";
    const std::uint64_t size = le(b + a + 8, 4);
    if (!inside(a + 16, size)) return "object header larger than the file";
    todo.push_back({a + 16, size, false, true});
  }
  const int v2flags = v2 ? b[a + 5] : 0;
  for (std::size_t k = 0; k < todo.size(); ++k) {
    if (k > 4096) return "too many object header continuation chunks";
    Chunk c = todo[k];
    if (!c.first && c.v2) {  // "OCHK" ... checksum
      if (c.size < 8 || std::memcmp(b + c.at, "OCHK", 4) != 0) return "malformed object header continuation";
      c.at += 4;
      c.size -= 8;
    }
    const std::uint64_t hdr = v2 ? 4 + ((v2flags & 0x04) ? 2 : 0) : 8;
    std::uint64_t p = c.at;
    const std::uint64_t end = c.at + c.size;
    while (p + hdr <= end) {
      const unsigned type = v2 ? b[p] : static_cast<unsigned>(le(b + p, 2));
      const std::uint64_t msize = v2 ? le(b + p + 1, 2) : le(b + p + 2, 2);
      if (msize > end - p - hdr) return "object header message larger than its header";
      if (type == 0x08) {  // data layout
        if (const std::string why = check_layout_message(b + p + hdr, msize); !why.empty()) return why;
      }
      if (type == 0x0C) {  // attribute
        if (const std::string why = check_attribute_message(b + p + hdr, msize); !why.empty()) return why;
      }
      if (type == 0x10) {  // continuation: offset, length
        if (msize < 16) return "malformed object header continuation";
        const std::uint64_t off = le(b + p + hdr, 8), len = le(b + p + hdr + 8, 8);
        if (off > n || !inside(src.base + off, len)) return "object header continuation outside the file";
        todo.push_back({src.base + off, len, v2, false});
      }
      p += hdr + msize;
    }
  }
  return "";
}

// Every local heap ("HEAP", version 0: data segment size, free list offset, data address).
std::string check_local_heaps(const Source& src) {
  const unsigned char* b = src.bytes;
  const std::size_t n = src.file_size;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;
  for (std::size_t off = find_bytes(b, n, 0, "HEAP", 4); off != SIZE_MAX && off + 32 <= n; off = find_bytes(b, n, off + 1, "HEAP", 4)) {
    if (b[off + 4] != 0) continue;
    const std::uint64_t size = le(b + off + 8, 8), data = le(b + off + 24, 8);
    if (size > n || data > n || src.base + data > n - size) return "local heap larger than the file";
    const std::uint64_t at = src.base + data;
    if (at < off + 32 && at + size > off) return "local heap data overlapping its header";
    ranges.emplace_back(at, at + size);
  }
  // two heaps sharing (or overlapping in) one data block confuse libhdf5's metadata cache
  std::sort(ranges.begin(), ranges.end());
  for (std::size_t k = 1; k < ranges.size(); ++k)
    if (ranges[k].first < ranges[k - 1].second) return "local heaps sharing their data";
  return "";
}

// The root group's object header address from the superblock.
std::string check_root(const Source& src) {
  const unsigned char* sb = src.bytes + src.base;
  if (src.base + 16 > src.file_size) return "truncated superblock";
  const int version = sb[8];
  const std::size_t at = version == 0 ? 64 : version == 1 ? 68 : version <= 3 ? 36 : 0;
  if (at == 0) return "unknown superblock version";
  if (src.base + at + 8 > src.file_size) return "truncated superblock";
  const std::size_t sizes = version <= 1 ? 13 : 9;
  if (sb[sizes] != 8 || sb[sizes + 1] != 8) return "unsupported sizes of offsets or lengths";
  if (std::string why = check_local_heaps(src); !why.empty()) return why;
  return check_object_header(src, le(sb + at, 8));
}

// Checks the header of the object that the link `name` (from `loc`) points to, before
// libhdf5 loads it.
void check_link_target(const Source& src, hid_t loc, const char* name, const std::string& field) {
  H5L_info_t info{};
  if (H5Lget_info(loc, name, &info, H5P_DEFAULT) < 0) fail_h5(src.path, "missing field " + field);
  if (info.type != H5L_TYPE_HARD) fail(src.path, "field " + field + " is not a plain (hard) link");
  if (const std::string why = check_object_header(src, info.u.address); !why.empty())
    fail(src.path, "field " + field + ": " + why + " (corrupted file)");
}

std::string read_string_attr(const Source& src, hid_t obj, const char* name, const std::string& field) {
  H5Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) fail_h5(src.path, "cannot open attribute " + field);
  H5Id t(H5Aget_type(a), H5Tclose);
  H5Id sp(H5Aget_space(a), H5Sclose);
  if (!t.ok() || !sp.ok()) fail_h5(src.path, "cannot read the type of attribute " + field);
  if (H5Tget_class(t) != H5T_STRING) fail(src.path, "attribute " + field + " is not a string");
  if (!single_element(sp)) fail(src.path, "attribute " + field + " is not a single string");
  const htri_t vlen = H5Tis_variable_str(t);
  if (vlen < 0) fail_h5(src.path, "cannot read the type of attribute " + field);
  if (vlen > 0) {  // the form written before fixed-length strings (and h5py's default)
    if (const std::string why = check_global_heaps(src, name); !why.empty())
      fail(src.path, "attribute " + field + " cannot be read safely: " + why + " (corrupted file)");
    H5Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
    const H5T_cset_t cset = H5Tget_cset(t);
    if (cset != H5T_CSET_ASCII && cset != H5T_CSET_UTF8) fail_h5(src.path, "attribute " + field + " has an unknown character set");
    if (!mt.ok() || H5Tset_size(mt, H5T_VARIABLE) < 0 || H5Tset_cset(mt, cset) < 0)
      fail_h5(src.path, "cannot read attribute " + field);
    char* s = nullptr;
    if (H5Aread(a, mt, &s) < 0 || !s) fail_h5(src.path, "cannot read attribute " + field);
    std::string out(s, ::strnlen(s, src.file_size));
    H5free_memory(s);
    return out;
  }
  const std::size_t n = H5Tget_size(t);
  if (n == 0 || n > src.file_size) fail(src.path, "attribute " + field + " declares a string longer than the file");
  std::string buf(n, '\0');
  H5Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
  const H5T_cset_t cset = H5Tget_cset(t);
  if (cset != H5T_CSET_ASCII && cset != H5T_CSET_UTF8) fail_h5(src.path, "attribute " + field + " has an unknown character set");
  if (!mt.ok() || H5Tset_size(mt, n) < 0 || H5Tset_strpad(mt, H5T_STR_NULLPAD) < 0 || H5Tset_cset(mt, cset) < 0)
    fail_h5(src.path, "cannot read attribute " + field);
  if (H5Aread(a, mt, buf.data()) < 0) fail_h5(src.path, "cannot read attribute " + field);
  buf.resize(::strnlen(buf.c_str(), n));
  return buf;
}

// A numeric attribute with exactly `count` entries.
std::vector<double> read_double_attr(const Source& src, hid_t obj, const char* name, const std::string& field,
                                     std::size_t count) {
  H5Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) fail_h5(src.path, "missing attribute " + field);
  H5Id t(H5Aget_type(a), H5Tclose);
  H5Id sp(H5Aget_space(a), H5Sclose);
  if (!t.ok() || !sp.ok()) fail_h5(src.path, "cannot read the type of attribute " + field);
  if (!plain_number_type(t)) fail(src.path, "attribute " + field + " is not numeric");
  const H5S_class_t c = H5Sget_simple_extent_type(sp);
  const hssize_t n = c == H5S_SCALAR ? 1 : c == H5S_SIMPLE ? H5Sget_simple_extent_npoints(sp) : 0;
  if (n <= 0) fail(src.path, "attribute " + field + " is empty");
  if (static_cast<std::size_t>(n) != count)
    fail(src.path, "attribute " + field + " has " + std::to_string(n) + " entries, expected " + std::to_string(count));
  std::vector<double> v(count);
  if (H5Aread(a, H5T_NATIVE_DOUBLE, v.data()) < 0) fail_h5(src.path, "attribute " + field + " is not numeric");
  return v;
}

// The filter pipeline of a chunked dataset, as the reader supports it: deflate, optionally
// after shuffle (what h5py, h5repack and the HDF5 tools write). Returns the index of the deflate
// filter in the pipeline (-1 for shuffle alone), or throws for anything else.
int supported_filters(const std::string& path, hid_t dcpl, int nfilters, const char* name) {
  int deflate = -1;
  for (int k = 0; k < nfilters; ++k) {
    unsigned flags = 0, cd[8] = {};
    std::size_t ncd = 8;
    char fname[64] = {};
    const H5Z_filter_t id = H5Pget_filter2(dcpl, static_cast<unsigned>(k), &flags, &ncd, cd, sizeof fname, fname, nullptr);
    if (id == H5Z_FILTER_DEFLATE && deflate < 0 && k == nfilters - 1) {
      deflate = k;
    } else if (id == H5Z_FILTER_SHUFFLE && k == 0) {
    } else {
      H5Eclear2(H5E_DEFAULT);
      fail(path, std::string("field ") + name + " is stored with a filter granmix does not read (" +
                     (id < 0 ? std::string("unknown") : "HDF5 filter " + std::to_string(id)) +
                     "; supported: deflate, shuffle then deflate, shuffle)");
    }
  }
  return deflate;
}

// Inflates one raw deflate chunk and reports whether it decodes to exactly `expect` bytes, as
// a complete zlib stream. libhdf5 1.10 trusts the decoded size: a stream that inflates to less
// than a chunk makes H5Dread copy past the end of its buffer.
bool inflates_to(const std::vector<unsigned char>& raw, std::size_t expect) {
  std::vector<unsigned char> out(expect + 1);
  z_stream z{};
  if (inflateInit(&z) != Z_OK) return false;
  z.next_in = const_cast<unsigned char*>(raw.data());
  z.avail_in = static_cast<uInt>(raw.size());
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = inflate(&z, Z_FINISH);
  const std::size_t got = z.total_out;
  inflateEnd(&z);
  return rc == Z_STREAM_END && got == expect;
}

// The entry of a dataset shape that is the particle count N (any value); the others are fixed.
constexpr long long kN = -1;

// Reads a numeric dataset of shape `shape` (at most 3 dimensions, at most one of them kN, whose
// size is returned in `rows`; 1 when none is). `expect_rows` (when `count_of` is set) is the
// particle count of a dataset read before: a different count is refused before anything is
// allocated. The allocation is bounded by what the file can hold.
template <class T>
std::vector<T> read_dataset(const Source& src, hid_t file, const char* name, hid_t memtype,
                            const std::vector<long long>& shape, std::size_t& rows,
                            const std::string* count_of = nullptr, std::size_t expect_rows = 0) {
  const int rank = static_cast<int>(shape.size());
  int n_at = -1;
  for (int k = 0; k < rank; ++k)
    if (shape[k] == kN) n_at = k;
  const std::string& path = src.path;
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) fail_h5(path, std::string("missing field ") + name);
  check_link_target(src, file, name, name);
  H5Id d(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail_h5(path, std::string("cannot open field ") + name);
  H5Id t(H5Dget_type(d), H5Tclose);
  H5Id sp(H5Dget_space(d), H5Sclose);
  H5Id dcpl(H5Dget_create_plist(d), H5Pclose);
  if (!t.ok() || !sp.ok() || !dcpl.ok()) fail_h5(path, std::string("cannot read the layout of field ") + name);
  if (!plain_number_type(t)) fail(path, std::string("field ") + name + " is not a number array");
  std::string shape_text = "(";
  for (int k = 0; k < rank; ++k) shape_text += (k ? "," : "") + (shape[k] == kN ? std::string("N") : std::to_string(shape[k]));
  shape_text += ")";
  if (H5Sget_simple_extent_type(sp) != H5S_SIMPLE || H5Sget_simple_extent_ndims(sp) != rank)
    fail(path, std::string("field ") + name + " has the wrong shape (expected " + shape_text + ")");
  hsize_t dims[3] = {0, 0, 0};
  if (H5Sget_simple_extent_dims(sp, dims, nullptr) != rank) fail_h5(path, std::string("cannot read the shape of field ") + name);
  for (int k = 0; k < rank; ++k)
    if (shape[k] != kN && dims[k] != static_cast<hsize_t>(shape[k]))
      fail(path, std::string("field ") + name + " has the wrong shape (expected " + shape_text + ")");
  const hsize_t count = n_at >= 0 ? dims[n_at] : 1;
  if (count_of && count != expect_rows)
    fail(path, std::string(name) + " has " + std::to_string(count) + (rank >= 2 ? " rows, " : " entries, ") + *count_of +
                   " " + std::to_string(expect_rows));
  // Bound the allocation by the file's real size: uncompressed data must be stored in the
  // file; filtered (compressed) data cannot expand more than deflate can (about 1032:1).
  const std::size_t fsize = H5Tget_size(t);
  long double elems = 1;
  for (int k = 0; k < rank; ++k) elems *= static_cast<long double>(dims[k]);
  const int nfilters = H5Pget_nfilters(dcpl);
  if (nfilters < 0) fail_h5(path, std::string("cannot read the storage of field ") + name);
  const long double limit = static_cast<long double>(src.file_size) * (nfilters > 0 ? 1100.0L : 1.0L);
  if (elems * fsize > limit)
    fail(path, std::string("field ") + name + " declares " + std::to_string(count) +
                   (rank >= 2 ? " rows" : " entries") + ", more than the file (" + std::to_string(src.file_size) + " bytes) can hold");
  // Unfiltered contiguous and compact data must be stored whole, inside the file (libhdf5
  // 1.10 copies extent x element size bytes from the storage it finds).
  const H5D_layout_t layout = H5Pget_layout(dcpl);
  if (layout == H5D_CONTIGUOUS || layout == H5D_COMPACT) {
    const long double bytes = elems * fsize;
    const hsize_t stored = H5Dget_storage_size(d);
    const haddr_t offset = layout == H5D_CONTIGUOUS ? H5Dget_offset(d) : 0;
    H5Eclear2(H5E_DEFAULT);
    const bool unallocated = layout == H5D_CONTIGUOUS && offset == HADDR_UNDEF;
    if (!unallocated && bytes > 0 &&
        (static_cast<long double>(stored) != bytes ||
         (layout == H5D_CONTIGUOUS && (offset > src.file_size - src.base || stored > src.file_size - src.base - offset))))
      fail(path, std::string("field ") + name + " has storage that does not match its shape (corrupted file)");
  }
  if (layout == H5D_CHUNKED) {
    hsize_t chunk[3] = {0, 0, 0};
    if (H5Pget_chunk(dcpl, 3, chunk) != rank) fail_h5(path, std::string("cannot read the chunks of field ") + name);
    long double celems = 1;
    for (int k = 0; k < rank; ++k) celems *= chunk[k];
    if (celems * fsize > std::max<long double>(limit, 1 << 20))
      fail(path, std::string("field ") + name + " declares chunks larger than the file can hold");
    // Every stored chunk must lie inside the file, and an unfiltered chunk must hold the whole
    // chunk (libhdf5 1.10 copies chunk x element size bytes from it whatever its index says).
    hsize_t nchunks = 0;
    if (H5Dget_num_chunks(d, sp, &nchunks) < 0) fail_h5(path, std::string("cannot read the chunks of field ") + name);
    if (nchunks > src.file_size) fail(path, std::string("field ") + name + " declares more chunks than the file can hold");
    const long double chunk_bytes = celems * fsize;
    const int deflate = nfilters > 0 ? supported_filters(path, dcpl, nfilters, name) : -1;
    std::vector<unsigned char> raw;
    for (hsize_t c = 0; c < nchunks; ++c) {
      hsize_t coords[3] = {0, 0, 0}, size = 0;
      unsigned mask = 0;
      haddr_t addr = HADDR_UNDEF;
      if (H5Dget_chunk_info(d, sp, c, coords, &mask, &addr, &size) < 0)
        fail_h5(path, std::string("cannot read the chunks of field ") + name);
      if (addr == HADDR_UNDEF || addr > src.file_size - src.base || size > src.file_size - src.base - addr ||
          (nfilters == 0 && static_cast<long double>(size) != chunk_bytes))
        fail(path, std::string("field ") + name + " has a chunk that does not match its storage (corrupted file)");
      if (nfilters > 0) {  // a filtered chunk must decode to exactly one chunk
        const bool inflated = deflate >= 0 && !(mask & (1u << deflate));
        bool ok = inflated || static_cast<long double>(size) == chunk_bytes;
        if (ok && inflated) {
          raw.assign(size, 0);
          std::uint32_t applied = 0;
          ok = size <= 0xffffffffu && H5Dread_chunk(d, H5P_DEFAULT, coords, &applied, raw.data()) >= 0 &&
               inflates_to(raw, static_cast<std::size_t>(chunk_bytes));
          H5Eclear2(H5E_DEFAULT);
        }
        if (!ok) fail(path, std::string("field ") + name + " has a compressed chunk that does not decode to its size (corrupted file)");
      }
    }
  }
  rows = static_cast<std::size_t>(count);
  std::vector<T> v(static_cast<std::size_t>(elems));
  if (!v.empty() && H5Dread(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail_h5(path, std::string("cannot read field ") + name + " as a number array");
  return v;
}

std::vector<Vec3> to_vec3(const std::vector<double>& a) {
  std::vector<Vec3> v(a.size() / 3);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = {a[3 * i], a[3 * i + 1], a[3 * i + 2]};
  return v;
}

// A name for an in-memory file, unique in this process: libhdf5 treats two open files with
// the same name under the core driver as one.
std::string image_name(const std::string& path) {
  static std::atomic<unsigned long> counter{0};
  return "granmix-image-" + std::to_string(++counter) + ":" + path;
}

// The groups on the way to `full` (e.g. "/particles/trajectory/position" for
// ".../position/value"), each checked before libhdf5 loads its header, then `full` itself.
void check_path(const Source& src, hid_t f, const std::string& full) {
  for (std::size_t at = full.find('/', 1); ; at = full.find('/', at + 1)) {
    const std::string prefix = full.substr(0, at);
    if (H5Lexists(f, prefix.c_str(), H5P_DEFAULT) <= 0) fail_h5(src.path, "missing field " + prefix);
    check_link_target(src, f, prefix.c_str(), prefix);
    if (at == std::string::npos) break;
  }
}

// The material attributes of `group` (v1: /material, v2: /granmix/material).
void read_material(const Source& src, hid_t f, const char* group, Material& m) {
  const std::string path = src.path;
  check_link_target(src, f, group, group);
  H5Id g(H5Oopen(f, group, H5P_DEFAULT), H5Oclose);
  if (!g.ok()) fail_h5(path, std::string("cannot open ") + group);
  auto get = [&](const char* a, double& dst) {
    if (has_attr(g, a)) dst = read_double_attr(src, g, a, std::string(group) + " " + a, 1)[0];
  };
  get("density", m.density);
  get("stiffness", m.stiffness);
  get("viscosity", m.viscosity);
  get("background_viscosity", m.background_viscosity);
  // the contact law (absent in files written before laws were recorded: the linear law)
  if (has_attr(g, "law")) m.law = read_string_attr(src, g, "law", std::string(group) + " law");
  get("hertz_stiffness", m.hertz_stiffness);
  get("hertz_restitution", m.hertz_restitution);
  get("hertz_max_overlap", m.hertz_max_overlap);
  // friction (absent in frictionless files and in those written before friction: mu = 0)
  get("friction", m.friction);
  get("tangential_stiffness", m.tangential_stiffness);
  get("tangential_viscosity", m.tangential_viscosity);
}

// A frictional state's rotation and springs (/granmix/rotation, /granmix/contacts); absent in
// frictionless files.
void read_friction(const Source& src, hid_t f, Snapshot& s, const std::string& pos, std::size_t n) {
  const std::string av = "/granmix/rotation/angular_velocity", pair = "/granmix/contacts/pair",
                    spring = "/granmix/contacts/spring";
  if (H5Lexists(f, "/granmix/rotation", H5P_DEFAULT) > 0) {
    check_path(src, f, av);
    std::size_t rows = 0;
    s.angular_velocity = to_vec3(read_dataset<double>(src, f, av.c_str(), H5T_NATIVE_DOUBLE, {kN, 3}, rows, &pos, n));
  }
  H5Eclear2(H5E_DEFAULT);
  if (H5Lexists(f, "/granmix/contacts", H5P_DEFAULT) > 0) {
    check_path(src, f, pair);
    std::size_t m = 0, m2 = 0;
    const auto ij = read_dataset<long long>(src, f, pair.c_str(), H5T_NATIVE_LLONG, {kN, 2}, m);
    check_path(src, f, spring);
    const auto xi = to_vec3(read_dataset<double>(src, f, spring.c_str(), H5T_NATIVE_DOUBLE, {kN, 3}, m2, &pair, m));
    s.contacts.resize(m);
    for (std::size_t k = 0; k < m; ++k) s.contacts[k] = ContactRecord{ij[2 * k], ij[2 * k + 1], xi[k]};
  }
  H5Eclear2(H5E_DEFAULT);
}

// A step count stored as any number, in range of int64.
std::int64_t to_step(const std::string& path, double st, const std::string& field) {
  if (!(std::fabs(st) < 9.2e18)) fail(path, field + " is out of range");
  return static_cast<std::int64_t>(st);
}

// The state's own attributes (a certificate's eq_*, the counts of a row, ...) into s.attributes:
// every numeric attribute of one entry of `g` but time and step (which have fields of their
// own); strings (the stage) and arrays are not attributes of this kind and are left.
void read_state_attributes(const Source& src, hid_t g, const std::string& group, Snapshot& s) {
  std::vector<std::string> names;
  auto collect = [](hid_t, const char* name, const H5A_info_t*, void* out) -> herr_t {
    static_cast<std::vector<std::string>*>(out)->emplace_back(name);
    return 0;
  };
  if (H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &names) < 0)
    fail_h5(src.path, "cannot list the attributes of " + group);
  for (const std::string& k : names) {
    if (k == "time" || k == "step" || k == "stage") continue;
    H5Id a(H5Aopen(g, k.c_str(), H5P_DEFAULT), H5Aclose);
    if (!a.ok()) fail_h5(src.path, "cannot open attribute " + group + " " + k);
    H5Id ty(H5Aget_type(a), H5Tclose);
    H5Id sp(H5Aget_space(a), H5Sclose);
    if (!ty.ok() || !sp.ok()) fail_h5(src.path, "cannot read the type of attribute " + group + " " + k);
    const H5S_class_t c = H5Sget_simple_extent_type(sp);
    const bool one = c == H5S_SCALAR || (c == H5S_SIMPLE && H5Sget_simple_extent_npoints(sp) == 1);
    if (!plain_number_type(ty) || !one) continue;
    s.attributes[k] = read_double_attr(src, g, k.c_str(), group + " " + k, 1)[0];
  }
}

// Format version 1: /box lengths, /particles/{position,radius,species,velocity}, /material,
// /state.
void read_v1(const Source& src, hid_t f, Snapshot& s) {
  const std::string& path = src.path;
  if (H5Lexists(f, "box", H5P_DEFAULT) <= 0) fail_h5(path, "missing field /box");
  check_link_target(src, f, "box", "/box");
  {
    H5Id g(H5Oopen(f, "box", H5P_DEFAULT), H5Oclose);
    if (!g.ok()) fail_h5(path, "cannot open /box");
    if (!has_attr(g, "lengths")) fail_h5(path, "missing field /box attribute lengths");
    H5Id a(H5Aopen(g, "lengths", H5P_DEFAULT), H5Aclose);
    H5Id sp(a.ok() ? H5Aget_space(a) : -1, H5Sclose);
    if (!sp.ok()) fail_h5(path, "cannot open /box lengths");
    if (H5Sget_simple_extent_npoints(sp) != 3) fail(path, "/box lengths must have 3 entries");
    const auto L = read_double_attr(src, g, "lengths", "/box lengths", 3);
    for (double v : L)
      if (!(v > 0) || !std::isfinite(v)) fail(path, "/box lengths must be finite and > 0");
    s.box = Box({L[0], L[1], L[2]});
  }
  if (H5Lexists(f, "particles", H5P_DEFAULT) <= 0) fail_h5(path, "missing field /particles");
  check_link_target(src, f, "particles", "/particles");
  std::size_t n = 0, nr = 0, ns = 0, nv = 0;
  const std::string pos_name = "/particles/position";
  s.position = to_vec3(read_dataset<double>(src, f, "/particles/position", H5T_NATIVE_DOUBLE, {kN, 3}, n));
  s.radius = read_dataset<double>(src, f, "/particles/radius", H5T_NATIVE_DOUBLE, {kN}, nr, &pos_name, n);
  s.species = read_dataset<std::int32_t>(src, f, "/particles/species", H5T_NATIVE_INT32, {kN}, ns, &pos_name, n);
  if (H5Lexists(f, "/particles/velocity", H5P_DEFAULT) > 0)
    s.velocity = to_vec3(read_dataset<double>(src, f, "/particles/velocity", H5T_NATIVE_DOUBLE, {kN, 3}, nv, &pos_name, n));
  H5Eclear2(H5E_DEFAULT);
  if (H5Lexists(f, "material", H5P_DEFAULT) > 0) read_material(src, f, "/material", s.material);
  if (H5Lexists(f, "state", H5P_DEFAULT) > 0) {
    check_link_target(src, f, "state", "/state");
    H5Id g(H5Oopen(f, "state", H5P_DEFAULT), H5Oclose);
    if (!g.ok()) fail_h5(path, "cannot open /state");
    if (has_attr(g, "time")) s.time = read_double_attr(src, g, "time", "/state time", 1)[0];
    if (has_attr(g, "step"))
      s.step = to_step(path, read_double_attr(src, g, "step", "/state step", 1)[0], "attribute /state step");
    if (has_attr(g, "stage")) s.stage = read_string_attr(src, g, "stage", "/state stage");
    read_state_attributes(src, g, "/state", s);
  }
}

// Format version 2 (H5MD 1.1, docs/format.md): one frame of the particle group
// /particles/trajectory, granmix's own data under /granmix.
void read_v2(const Source& src, hid_t f, Snapshot& s) {
  const std::string& path = src.path;
  const std::string P = "/particles/trajectory";
  if (H5Lexists(f, "h5md", H5P_DEFAULT) <= 0) fail_h5(path, "missing field /h5md (not an H5MD file)");
  check_link_target(src, f, "h5md", "/h5md");
  // the box: one frame of the 3 x 3 edge matrix, diagonal (an orthorhombic box)
  const std::string edges = P + "/box/edges/value";
  check_path(src, f, edges);
  std::size_t one = 0;
  const auto E = read_dataset<double>(src, f, edges.c_str(), H5T_NATIVE_DOUBLE, {1, 3, 3}, one);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double v = E[3 * i + j];
      if (i == j ? !(v > 0) || !std::isfinite(v) : v != 0.0)
        fail(path, edges + " must be a diagonal matrix with finite edges > 0 (an orthorhombic box)");
    }
  s.box = Box({E[0], E[4], E[8]});
  std::size_t n = 0, nr = 0, ns = 0, ni = 0, nv = 0;
  const std::string pos = P + "/position/value";
  check_path(src, f, pos);
  s.position = to_vec3(read_dataset<double>(src, f, pos.c_str(), H5T_NATIVE_DOUBLE, {1, kN, 3}, n));
  for (const char* what : {"step", "time"}) {
    const std::string name = P + "/position/" + what;
    check_path(src, f, name);
    const auto v = read_dataset<double>(src, f, name.c_str(), H5T_NATIVE_DOUBLE, {1}, one);
    if (what[0] == 's') s.step = to_step(path, v[0], "field " + name);
    else s.time = v[0];
  }
  const std::string rad = P + "/radius", spc = P + "/species", ids = P + "/id", vel = P + "/velocity/value";
  check_path(src, f, rad);
  s.radius = read_dataset<double>(src, f, rad.c_str(), H5T_NATIVE_DOUBLE, {kN}, nr, &pos, n);
  check_path(src, f, spc);
  s.species = read_dataset<std::int32_t>(src, f, spc.c_str(), H5T_NATIVE_INT32, {kN}, ns, &pos, n);
  if (H5Lexists(f, ids.c_str(), H5P_DEFAULT) > 0) {
    check_path(src, f, ids);
    const auto id = read_dataset<long long>(src, f, ids.c_str(), H5T_NATIVE_LLONG, {kN}, ni, &pos, n);
    for (std::size_t i = 0; i < id.size(); ++i)
      if (id[i] != static_cast<long long>(i))
        fail(path, ids + " must be 0 ... N-1 (particles stored in input order), entry " + std::to_string(i) + " is " +
                       std::to_string(id[i]));
  }
  H5Eclear2(H5E_DEFAULT);
  if (H5Lexists(f, (P + "/velocity").c_str(), H5P_DEFAULT) > 0) {
    check_path(src, f, vel);
    s.velocity = to_vec3(read_dataset<double>(src, f, vel.c_str(), H5T_NATIVE_DOUBLE, {1, kN, 3}, nv, &pos, n));
  }
  H5Eclear2(H5E_DEFAULT);
  if (H5Lexists(f, "granmix", H5P_DEFAULT) > 0) {
    check_link_target(src, f, "granmix", "/granmix");
    if (H5Lexists(f, "/granmix/material", H5P_DEFAULT) > 0) read_material(src, f, "/granmix/material", s.material);
    H5Eclear2(H5E_DEFAULT);
    read_friction(src, f, s, pos, n);
    if (H5Lexists(f, "/granmix/state", H5P_DEFAULT) > 0) {
      check_link_target(src, f, "/granmix/state", "/granmix/state");
      H5Id g(H5Oopen(f, "/granmix/state", H5P_DEFAULT), H5Oclose);
      if (!g.ok()) fail_h5(path, "cannot open /granmix/state");
      if (has_attr(g, "stage")) s.stage = read_string_attr(src, g, "stage", "/granmix/state stage");
      read_state_attributes(src, g, "/granmix/state", s);
    }
  }
  H5Eclear2(H5E_DEFAULT);
}

}  // namespace

Snapshot read_snapshot_image(const void* data, std::size_t size, const std::string& path) {
  quiet_hdf5();

  static const unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  bool signature = false;  // at 0, 512, 1024, 2048, ... (a user block may precede it)
  std::size_t base = 0;
  for (std::size_t off = 0; off + 8 <= size && !signature; off = off ? 2 * off : 512)
    if ((signature = std::memcmp(static_cast<const char*>(data) + off, kSignature, 8) == 0)) base = off;
  if (!signature) throw std::runtime_error("snapshot " + path + ": not an HDF5 file");
  const Source src{path, size, static_cast<const unsigned char*>(data), base};
  // The file is parsed from memory (core driver over the image): the same code path for
  // files on disk and for the fuzzer, and no read can go past the bytes that exist.
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (!fapl.ok() || H5Pset_fapl_core(fapl, 1 << 16, 0) < 0 ||
      H5Pset_file_image(fapl, const_cast<void*>(data), size) < 0)
    fail_h5(path, "cannot set up the HDF5 reader");
  if (const std::string why = check_root(src); !why.empty()) fail(path, why + " (corrupted file)");
  H5Id f(H5Fopen(image_name(path).c_str(), H5F_ACC_RDONLY, fapl), H5Fclose);
  if (!f.ok()) fail_h5(path, "cannot open (not a readable HDF5 file)");
  if (!has_attr(f, "format")) fail_h5(path, "missing attribute /format (expected \"granmix-snapshot\")");
  const std::string fmt = read_string_attr(src, f, "format", "/format");
  if (fmt != "granmix-snapshot") fail(path, "attribute /format is \"" + fmt + "\", expected \"granmix-snapshot\"");
  if (!has_attr(f, "version")) fail_h5(path, "missing attribute /version");
  const auto ver = read_double_attr(src, f, "version", "/version", 1);
  if (ver[0] != 1.0 && ver[0] != 2.0)
    fail(path, "attribute /version is " + gtext(ver[0]) + ", this reader knows versions 1 and 2");

  Snapshot s;
  if (ver[0] == 1.0) read_v1(src, f, s);
  else read_v2(src, f, s);
  if (!f.release()) fail_h5(path, "cannot close");
  try {
    s.validate();
  } catch (const std::exception& e) {
    fail(path, e.what());
  }
  // wrap coordinates outside [0, L)
  for (auto& p : s.position) p = s.box.wrap(p);
  return s;
}

Snapshot read_snapshot(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) throw std::runtime_error("snapshot " + path + ": no such file");
    throw std::runtime_error("snapshot " + path + ": cannot open: " + std::strerror(errno));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st{};
  if (::fstat(fd, &st) != 0) throw std::runtime_error("snapshot " + path + ": cannot stat: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw std::runtime_error("snapshot " + path + ": not a regular file");
  std::vector<char> bytes(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t r = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw std::runtime_error("snapshot " + path + ": read failed: " + std::strerror(errno));
    if (r == 0) break;  // shrank while being read
    got += static_cast<std::size_t>(r);
  }
  bytes.resize(got);
  return read_snapshot_image(bytes.data(), bytes.size(), path);
}

void write_snapshot(const std::string& path, const Snapshot& s) {
  using namespace h5;
  s.validate();
  quiet();
  // The file is built in memory (core driver, no backing store) and its image written out
  // through AtomicFile: every byte reaches the disk through one checked write path, fsync'ed
  // before the rename, and libhdf5 never holds a half-written file on disk.
  std::vector<unsigned char> image;
  {
    Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (!fapl.ok() || H5Pset_fapl_core(fapl, 1 << 20, 0) < 0) wfail(path, "cannot set up the HDF5 writer");
    Id f(H5Fcreate(image_name(path).c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose);
    if (!f.ok()) wfail(path, "cannot create the HDF5 file");
    attr_string(path, f, "format", "granmix-snapshot");
    attr_int(path, f, "version", 2);
    write_h5md_group(path, f, 2);
    const hsize_t n = s.size();
    {
      Id particles(make_group(path, f, "particles"), H5Gclose);
      Id g(make_group(path, particles, "trajectory"), H5Gclose);
      write_particle_constants(path, g, s.radius, s.species);
      // one frame: position (and velocity, box edges) as H5MD time-dependent elements whose
      // step and time datasets are one pair, hard-linked into each element
      {
        Id e(make_group(path, g, "position"), H5Gclose);
        dataset(path, e, "value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.position.data(), {1, n, 3}, "m");
        const long long step = s.step;
        dataset(path, e, "step", H5T_STD_I64LE, H5T_NATIVE_LLONG, &step, {1});
        dataset(path, e, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &s.time, {1}, "s");
        close_group(path, e, "position");
      }
      auto link_clock = [&](hid_t element, const char* name) {
        for (const char* what : {"step", "time"})
          if (H5Lcreate_hard(g, (std::string("position/") + what).c_str(), element, what, H5P_DEFAULT, H5P_DEFAULT) < 0)
            wfail(path, std::string("link ") + name + "/" + what);
      };
      if (!s.velocity.empty()) {
        Id e(make_group(path, g, "velocity"), H5Gclose);
        dataset(path, e, "value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.velocity.data(), {1, n, 3}, "m s-1");
        link_clock(e, "velocity");
        close_group(path, e, "velocity");
      }
      {
        Id b(H5Gopen2(g, "box", H5P_DEFAULT), H5Gclose);
        if (!b.ok()) wfail(path, "group box");
        Id e(make_group(path, b, "edges"), H5Gclose);
        const Vec3 L = s.box.lengths();
        const double m[9] = {L.x, 0, 0, 0, L.y, 0, 0, 0, L.z};
        dataset(path, e, "value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, m, {1, 3, 3}, "m");
        link_clock(e, "box/edges");
        close_group(path, e, "box/edges");
        close_group(path, b, "box");
      }
      close_group(path, g, "/particles/trajectory");
      close_group(path, particles, "/particles");
    }
    {
      Id gm(make_group(path, f, "granmix"), H5Gclose);
      {
        Id g(make_group(path, gm, "material"), H5Gclose);
        attr_double(path, g, "density", &s.material.density, 1);
        attr_double(path, g, "stiffness", &s.material.stiffness, 1);
        attr_double(path, g, "viscosity", &s.material.viscosity, 1);
        attr_double(path, g, "background_viscosity", &s.material.background_viscosity, 1);
        attr_string(path, g, "law", s.material.law);
        if (s.material.law == "hertz") {
          attr_double(path, g, "hertz_stiffness", &s.material.hertz_stiffness, 1);
          attr_double(path, g, "hertz_restitution", &s.material.hertz_restitution, 1);
          attr_double(path, g, "hertz_max_overlap", &s.material.hertz_max_overlap, 1);
        }
        if (s.material.frictional()) {
          attr_double(path, g, "friction", &s.material.friction, 1);
          attr_double(path, g, "tangential_stiffness", &s.material.tangential_stiffness, 1);
          attr_double(path, g, "tangential_viscosity", &s.material.tangential_viscosity, 1);
        }
        close_group(path, g, "/granmix/material");
      }
      if (!s.angular_velocity.empty()) {
        Id g(make_group(path, gm, "rotation"), H5Gclose);
        dataset(path, g, "angular_velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.angular_velocity.data(), {n, 3},
                "rad s-1");
        close_group(path, g, "/granmix/rotation");
      }
      if (!s.contacts.empty()) {
        const hsize_t m = s.contacts.size();
        std::vector<long long> ij(2 * m);
        std::vector<Vec3> xi(m);
        for (std::size_t k = 0; k < m; ++k) {
          ij[2 * k] = s.contacts[k].i, ij[2 * k + 1] = s.contacts[k].j;
          xi[k] = s.contacts[k].xi;
        }
        Id g(make_group(path, gm, "contacts"), H5Gclose);
        dataset(path, g, "pair", H5T_STD_I64LE, H5T_NATIVE_LLONG, ij.data(), {m, 2});
        dataset(path, g, "spring", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, xi.data(), {m, 3}, "m");
        close_group(path, g, "/granmix/contacts");
      }
      {
        Id g(make_group(path, gm, "state"), H5Gclose);
        attr_string(path, g, "stage", s.stage);
        // counts, flags and seeds (integral values) as int64, measurements as float64
        for (const auto& [k, v] : s.attributes)
          if (v == std::trunc(v) && std::fabs(v) < 9007199254740992.0) attr_int(path, g, k.c_str(), static_cast<long long>(v));
          else attr_double(path, g, k.c_str(), &v, 1);
        close_group(path, g, "/granmix/state");
      }
      close_group(path, gm, "/granmix");
    }
    if (H5Fflush(f, H5F_SCOPE_LOCAL) < 0) wfail(path, "cannot flush the HDF5 file");
    const ssize_t size = H5Fget_file_image(f, nullptr, 0);
    if (size <= 0) wfail(path, "cannot get the HDF5 file image");
    image.resize(static_cast<std::size_t>(size));
    if (H5Fget_file_image(f, image.data(), image.size()) != size) wfail(path, "cannot get the HDF5 file image");
    if (!f.release()) wfail(path, "cannot close the HDF5 file");
  }
  AtomicFile out(path);
  out.write(image.data(), image.size());
  out.commit();
}

}  // namespace granmix
