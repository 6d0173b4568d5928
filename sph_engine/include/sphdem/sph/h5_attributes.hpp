#pragma once
// The one small HDF5 layer of the project: a handle closed at scope exit and scalar attributes
// (written and read), shared by the engine's snapshots and checkpoints and the coupler's bead
// files and checkpoint group. Include only from translation units that link HDF5.
#include <hdf5.h>

#include <string>

namespace sphdem::sph::h5 {

inline void attr_string(hid_t obj, const char* name, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size() + 1);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, value.c_str());
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

template <class T>
void attr_scalar(hid_t obj, const char* name, hid_t mem_type, T v) {
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, mem_type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, mem_type, &v);
  H5Aclose(a);
  H5Sclose(space);
}
inline void attr_double(hid_t obj, const char* name, double v) { attr_scalar(obj, name, H5T_NATIVE_DOUBLE, v); }
inline void attr_long(hid_t obj, const char* name, long v) { attr_scalar(obj, name, H5T_NATIVE_LONG, v); }

// Closes an HDF5 object at scope exit (id < 0: nothing to close).
struct Handle {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Handle() {
    if (id >= 0 && close) close(id);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id; }
};

// Scalar attribute `name` of `obj`; a missing or unreadable one throws Error(where + ...).
template <class Error, class T>
T read_scalar(hid_t obj, const char* name, hid_t mem_type, const std::string& where) {
  if (H5Aexists(obj, name) <= 0) throw Error(where + ": attribute '" + name + "' is missing");
  Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  T v{};
  if (a < 0 || H5Aread(a, mem_type, &v) < 0) throw Error(where + ": cannot read attribute '" + name + "'");
  return v;
}

// String attribute `name` of `obj` (fixed or variable length).
template <class Error>
std::string read_string(hid_t obj, const char* name, const std::string& where) {
  if (H5Aexists(obj, name) <= 0) throw Error(where + ": attribute '" + name + "' is missing");
  Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  Handle ft(a >= 0 ? H5Aget_type(a) : -1, H5Tclose);
  if (a < 0 || ft < 0 || H5Tget_class(ft) != H5T_STRING)
    throw Error(where + ": attribute '" + name + "' is not a string");
  Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
  if (H5Tis_variable_str(ft) > 0) {
    H5Tset_size(mt, H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(a, mt, &p) < 0 || !p) throw Error(where + ": cannot read attribute '" + name + "'");
    std::string r(p);
    H5free_memory(p);
    return r;
  }
  const std::size_t n = H5Tget_size(ft);
  std::string buf(n, '\0');
  H5Tset_size(mt, n);
  if (H5Aread(a, mt, buf.data()) < 0) throw Error(where + ": cannot read attribute '" + name + "'");
  return std::string(buf.c_str());
}

}  // namespace sphdem::sph::h5
