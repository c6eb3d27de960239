// SPDX-License-Identifier: GPL-3.0-or-later
// HDF5 reading and writing of the calibration surface. HDF5 error codes are translated here,
// once, into SurfaceError messages naming the file and the object.
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "parachute/surface/CalibrationSurface.hpp"

namespace parachute::surface {
namespace {

constexpr const char* kFormat = "parachute-calibration-surface";
constexpr int kFormatVersion = 1;

/// Owns one HDF5 identifier; closes it with the matching H5*close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Handle& operator=(Handle&& o) noexcept {
    reset();
    id_ = std::exchange(o.id_, -1);
    close_ = o.close_;
    return *this;
  }
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

class Reader {
 public:
  explicit Reader(const std::filesystem::path& file) : file_(file.string()) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    if (!std::filesystem::exists(file)) fail("file does not exist");
    if (H5Fis_hdf5(file_.c_str()) <= 0) fail("not an HDF5 file");
    f_ = Handle(H5Fopen(file_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!f_.valid()) fail("cannot be opened (truncated or locked?)");
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw SurfaceError("surface file '" + file_ + "': " + what);
  }

  bool exists(const char* path) const { return H5Lexists(f_.get(), path, H5P_DEFAULT) > 0; }

  std::vector<double> doubles(const char* path, std::vector<hsize_t>* dims_out = nullptr) const {
    // Check each link on the path so "missing /nodes/x" is reported as such.
    std::string partial;
    for (std::string_view rest = path; !rest.empty();) {
      const auto slash = rest.find('/', 1);
      partial += std::string(rest.substr(0, slash));
      if (!exists(partial.c_str())) fail("missing dataset '" + std::string(path) + "'");
      if (slash == std::string_view::npos) break;
      rest = rest.substr(slash);
    }
    Handle ds(H5Dopen2(f_.get(), path, H5P_DEFAULT), H5Dclose);
    if (!ds.valid()) fail("cannot open dataset '" + std::string(path) + "'");
    Handle space(H5Dget_space(ds.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
    H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    hsize_t count = 1;
    for (hsize_t d : dims) count *= d;
    std::vector<double> out(count);
    if (count > 0 && H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
      fail("cannot read dataset '" + std::string(path) + "' as numbers (truncated?)");
    if (dims_out) *dims_out = dims;
    return out;
  }

  std::string stringAttr(const char* name, bool required) const {
    if (H5Aexists(f_.get(), name) <= 0) {
      if (required) fail("missing attribute '" + std::string(name) + "'");
      return {};
    }
    Handle a(H5Aopen(f_.get(), name, H5P_DEFAULT), H5Aclose);
    Handle t(H5Aget_type(a.get()), H5Tclose);
    if (H5Tget_class(t.get()) != H5T_STRING) fail("attribute '" + std::string(name) + "' is not a string");
    if (H5Tis_variable_str(t.get()) > 0) {
      char* s = nullptr;
      Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mt.get(), H5T_VARIABLE);
      if (H5Aread(a.get(), mt.get(), &s) < 0) fail("cannot read attribute '" + std::string(name) + "'");
      std::string out = s ? s : "";
      H5free_memory(s);
      return out;
    }
    const std::size_t n = H5Tget_size(t.get());
    std::string out(n, '\0');
    if (H5Aread(a.get(), t.get(), out.data()) < 0) fail("cannot read attribute '" + std::string(name) + "'");
    out.resize(out.find('\0') == std::string::npos ? n : out.find('\0'));
    return out;
  }

  long long intAttr(const char* name) const {
    if (H5Aexists(f_.get(), name) <= 0) fail("missing attribute '" + std::string(name) + "'");
    Handle a(H5Aopen(f_.get(), name, H5P_DEFAULT), H5Aclose);
    long long v = 0;
    if (H5Aread(a.get(), H5T_NATIVE_LLONG, &v) < 0) fail("cannot read attribute '" + std::string(name) + "'");
    return v;
  }

 private:
  std::string file_;
  Handle f_;
};

class Writer {
 public:
  explicit Writer(const std::filesystem::path& file) : file_(file.string()) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    f_ = Handle(H5Fcreate(file_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!f_.valid()) fail("cannot be created");
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw SurfaceError("surface file '" + file_ + "': " + what);
  }
  void group(const char* path) {
    Handle g(H5Gcreate2(f_.get(), path, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!g.valid()) fail("cannot create group '" + std::string(path) + "'");
  }
  template <class T>
  void dataset(const char* path, hid_t type, const std::vector<T>& data, std::vector<hsize_t> dims) {
    Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
    Handle ds(H5Dcreate2(f_.get(), path, type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
              H5Dclose);
    if (!ds.valid() || H5Dwrite(ds.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
      fail("cannot write dataset '" + std::string(path) + "'");
  }
  void stringAttr(const char* name, const std::string& value) {
    Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(t.get(), std::max<std::size_t>(value.size(), 1));
    H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle a(H5Acreate2(f_.get(), name, t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    const std::string padded = value.empty() ? std::string(1, '\0') : value;
    if (!a.valid() || H5Awrite(a.get(), t.get(), padded.data()) < 0)
      fail("cannot write attribute '" + std::string(name) + "'");
  }
  void intAttr(const char* name, long long value) {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle a(H5Acreate2(f_.get(), name, H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!a.valid() || H5Awrite(a.get(), H5T_NATIVE_LLONG, &value) < 0)
      fail("cannot write attribute '" + std::string(name) + "'");
  }
  void close() {
    if (H5Fflush(f_.get(), H5F_SCOPE_GLOBAL) < 0) fail("flush failed");
    f_.reset();
  }

 private:
  std::string file_;
  Handle f_;
};

struct NodeField {
  const char* path;
  double SurfaceNode::*member;
};
constexpr NodeField kNodeFields[] = {
    {"/nodes/confinement", &SurfaceNode::confinement},
    {"/nodes/taylor_deformation", &SurfaceNode::taylor_deformation},
    {"/nodes/velocity_ratio", &SurfaceNode::velocity_ratio},
    {"/nodes/cell_capillary_number", &SurfaceNode::cell_capillary_number},
    {"/nodes/steady_residual", &SurfaceNode::steady_residual},
};
// Written together when any node has an orientation spread; absent means 0 (older surfaces).
constexpr NodeField kOrientationFields[] = {
    {"/nodes/taylor_orientation_sd", &SurfaceNode::taylor_orientation_sd},
    {"/nodes/confinement_orientation_sd", &SurfaceNode::confinement_orientation_sd},
    {"/nodes/orientation_correlation", &SurfaceNode::orientation_correlation},
};

}  // namespace

CalibrationSurface CalibrationSurface::load(const std::filesystem::path& file) {
  Reader r(file);
  const std::string format = r.stringAttr("format", true);
  if (format != kFormat) r.fail("attribute 'format' is '" + format + "', expected '" + kFormat + "'");
  const long long version = r.intAttr("format_version");
  if (version != kFormatVersion)
    r.fail("format_version " + std::to_string(version) + " is not supported (expected " +
           std::to_string(kFormatVersion) + ")");

  std::vector<hsize_t> dims;
  std::vector<double> ca = r.doubles("/axes/capillary_number", &dims);
  if (dims.size() != 1) r.fail("dataset '/axes/capillary_number' must be one-dimensional");
  std::vector<double> size = r.doubles("/axes/size_confinement", &dims);
  if (dims.size() != 1) r.fail("dataset '/axes/size_confinement' must be one-dimensional");
  for (double v : ca)
    if (!std::isfinite(v) || v <= 0) r.fail("dataset '/axes/capillary_number' holds NaN or values <= 0");
  for (double v : size)
    if (!std::isfinite(v) || v <= 0) r.fail("dataset '/axes/size_confinement' holds NaN or values <= 0");

  const std::size_t n = ca.size() * size.size();
  std::vector<SurfaceNode> nodes(n);
  for (std::size_t j = 0; j < size.size(); ++j)
    for (std::size_t i = 0; i < ca.size(); ++i) {
      nodes[j * ca.size() + i].capillary_number = ca[i];
      nodes[j * ca.size() + i].size_confinement = size[j];
    }
  auto check_grid = [&](const char* path, const std::vector<hsize_t>& d) {
    if (d.size() != 2 || d[0] != size.size() || d[1] != ca.size())
      r.fail("dataset '" + std::string(path) + "' has the wrong shape (expected [" +
             std::to_string(size.size()) + "][" + std::to_string(ca.size()) + "], the axes' sizes)");
  };
  std::vector<double> steady = r.doubles("/nodes/steady", &dims);
  check_grid("/nodes/steady", dims);
  for (std::size_t k = 0; k < n; ++k) nodes[k].steady = steady[k] != 0.0;
  for (const NodeField& f : kNodeFields) {
    std::vector<double> v = r.doubles(f.path, &dims);
    check_grid(f.path, dims);
    for (std::size_t k = 0; k < n; ++k) {
      if (nodes[k].steady && !std::isfinite(v[k]))
        r.fail("dataset '" + std::string(f.path) + "' holds NaN at a steady node (" +
               std::to_string(k / ca.size()) + ", " + std::to_string(k % ca.size()) + ")");
      nodes[k].*f.member = v[k];
    }
  }
  const std::size_t orientation_present =
      std::count_if(std::begin(kOrientationFields), std::end(kOrientationFields),
                    [&](const NodeField& f) { return r.exists(f.path); });
  if (orientation_present != 0 && orientation_present != std::size(kOrientationFields))
    r.fail("datasets '/nodes/taylor_orientation_sd', '/nodes/confinement_orientation_sd' and "
           "'/nodes/orientation_correlation' must be present together");
  if (orientation_present != 0) {
    for (const NodeField& f : kOrientationFields) {
      std::vector<double> v = r.doubles(f.path, &dims);
      check_grid(f.path, dims);
      for (std::size_t k = 0; k < n; ++k) nodes[k].*f.member = nodes[k].steady || std::isfinite(v[k]) ? v[k] : 0.0;
    }
  }
  if (r.exists("/silhouettes")) {
    std::vector<double> offsets = r.doubles("/silhouettes/offsets", &dims);
    std::vector<double> xy = r.doubles("/silhouettes/xy_over_h", &dims);
    if (offsets.size() != n + 1) r.fail("dataset '/silhouettes/offsets' must have one entry per node plus one");
    for (std::size_t k = 0; k < n; ++k) {
      const auto b = static_cast<std::size_t>(offsets[k]), e = static_cast<std::size_t>(offsets[k + 1]);
      if (e < b || 2 * e > xy.size()) r.fail("dataset '/silhouettes/offsets' points outside xy_over_h");
      nodes[k].silhouette_xy_over_h.assign(xy.begin() + 2 * b, xy.begin() + 2 * e);
    }
  }

  SurfaceProvenance p;
  p.name = r.stringAttr("name", true);
  p.description = r.stringAttr("description", false);
  p.generator = r.stringAttr("generator", true);
  p.software_version = r.stringAttr("software_version", false);
  p.git_commit = r.stringAttr("git_commit", false);
  p.created_utc = r.stringAttr("created_utc", false);
  p.parameters_json = r.stringAttr("parameters_json", false);
  try {
    return fromNodes(std::move(ca), std::move(size), std::move(nodes), std::move(p));
  } catch (const SurfaceError& e) {
    r.fail(e.what());
  }
}

void CalibrationSurface::save(const std::filesystem::path& file) const {
  Writer w(file);
  w.stringAttr("format", kFormat);
  w.intAttr("format_version", kFormatVersion);
  w.stringAttr("name", provenance_.name);
  w.stringAttr("description", provenance_.description);
  w.stringAttr("generator", provenance_.generator);
  w.stringAttr("software_version", provenance_.software_version);
  w.stringAttr("git_commit", provenance_.git_commit);
  w.stringAttr("created_utc", provenance_.created_utc);
  w.stringAttr("parameters_json", provenance_.parameters_json);
  w.stringAttr("checksum", checksum_);
  w.group("/axes");
  w.dataset("/axes/capillary_number", H5T_NATIVE_DOUBLE, ca_axis_, {ca_axis_.size()});
  w.dataset("/axes/size_confinement", H5T_NATIVE_DOUBLE, size_axis_, {size_axis_.size()});
  w.group("/nodes");
  const std::vector<hsize_t> grid = {size_axis_.size(), ca_axis_.size()};
  std::vector<double> column(nodes_.size());
  for (std::size_t k = 0; k < nodes_.size(); ++k) column[k] = nodes_[k].steady ? 1.0 : 0.0;
  std::vector<signed char> steady(nodes_.size());
  for (std::size_t k = 0; k < nodes_.size(); ++k) steady[k] = nodes_[k].steady ? 1 : 0;
  w.dataset("/nodes/steady", H5T_NATIVE_SCHAR, steady, grid);
  for (const NodeField& f : kNodeFields) {
    for (std::size_t k = 0; k < nodes_.size(); ++k) column[k] = nodes_[k].*f.member;
    w.dataset(f.path, H5T_NATIVE_DOUBLE, column, grid);
  }
  if (hasOrientationSpread()) {
    for (const NodeField& f : kOrientationFields) {
      for (std::size_t k = 0; k < nodes_.size(); ++k) column[k] = nodes_[k].*f.member;
      w.dataset(f.path, H5T_NATIVE_DOUBLE, column, grid);
    }
  }
  bool any_silhouette = false;
  for (const auto& n : nodes_) any_silhouette = any_silhouette || !n.silhouette_xy_over_h.empty();
  if (any_silhouette) {
    w.group("/silhouettes");
    std::vector<long long> offsets(1, 0);
    std::vector<double> xy;
    for (const auto& n : nodes_) {
      xy.insert(xy.end(), n.silhouette_xy_over_h.begin(), n.silhouette_xy_over_h.end());
      offsets.push_back(static_cast<long long>(xy.size() / 2));
    }
    w.dataset("/silhouettes/offsets", H5T_NATIVE_LLONG, offsets, {offsets.size()});
    w.dataset("/silhouettes/xy_over_h", H5T_NATIVE_DOUBLE, xy, {xy.size() / 2, 2});
  }
  w.close();
}

}  // namespace parachute::surface
