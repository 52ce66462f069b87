#include "speleo/sim/sdf_world.hpp"

#include <tinyxml2.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "speleo/io/read_error.hpp"
#include "speleo/sim/mesh_loader.hpp"
#include "speleo/sim/primitives.hpp"

namespace speleo::sim {
namespace {

using geometry::Pose;
using tinyxml2::XMLElement;

/// Thrown inside the loader when a model or mesh is not found; turned into ModelStatus::missing or a
/// ReadError at the top-level model.
struct MissingResource {
  std::string what;
};

struct LinkState {
  std::optional<Pose> model_pose;
  std::map<std::string, Pose> link_poses;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string text_of(const XMLElement* e) {
  return e && e->GetText() ? trim(e->GetText()) : std::string();
}

std::string problem_of(const io::ReadError& e) {
  const std::string prefix = e.file().string() + ": ";
  const std::string what = e.what();
  return what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
}

class SdfLoader {
 public:
  SdfLoader(std::filesystem::path file, const WorldLoadOptions& options)
      : world_file_(std::move(file)), options_(options) {
    for (const auto& p : options_.model_path) search_.push_back(p);
    if (options_.default_model_path) {
      const auto dir = world_file_.has_parent_path() ? world_file_.parent_path() : std::filesystem::path(".");
      search_.push_back(dir / "models");
      search_.push_back(dir);
      if (dir.has_parent_path()) search_.push_back(dir.parent_path());
      if (const char* env = std::getenv("GAZEBO_MODEL_PATH"); env != nullptr) {
        std::stringstream ss(env);
        std::string item;
        while (std::getline(ss, item, ':')) {
          if (!item.empty()) search_.push_back(item);
        }
      }
    }
  }

  World load() {
    tinyxml2::XMLDocument doc;
    const auto root = parse(world_file_, doc);
    World world;
    world.source = world_file_.string();
    if (const XMLElement* w = root->FirstChildElement("world")) {
      const std::string wctx = "world '" + attr(w, "name") + "'";
      read_state(w, wctx);
      for (const XMLElement* e = w->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
        const std::string tag = e->Name();
        if (tag == "model") {
          top_model(world, e, nullptr, world_file_, wctx);
        } else if (tag == "include") {
          top_model(world, nullptr, e, world_file_, wctx);
        }
      }
      for (const XMLElement* m : insertions_)
        top_model(world, m, nullptr, world_file_, wctx + "/state/insertions");
      if (world.mesh.empty()) {
        throw io::ReadError(world_file_, "line " + std::to_string(w->GetLineNum()) + ": " + wctx +
                                             ": no geometry (" + summary(world) + ")");
      }
    } else if (const XMLElement* m = root->FirstChildElement("model")) {
      top_model(world, m, nullptr, world_file_, "sdf");
      if (world.mesh.empty()) {
        throw io::ReadError(world_file_, "line " + std::to_string(m->GetLineNum()) + ": model '" +
                                             attr(m, "name") + "': no geometry (" + summary(world) + ")");
      }
    } else {
      throw io::ReadError(world_file_, "sdf: neither <world> nor <model> inside <sdf>");
    }
    return world;
  }

 private:
  static std::string attr(const XMLElement* e, const char* name) {
    const char* v = e->Attribute(name);
    return v ? v : "";
  }

  static std::string summary(const World& world) {
    if (world.models.empty()) return "no model";
    std::ostringstream os;
    os << world.models.size() << " model(s):";
    for (const auto& m : world.models) os << ' ' << m.name << '=' << to_string(m.status);
    return os.str();
  }

  static const XMLElement* parse(const std::filesystem::path& file, tinyxml2::XMLDocument& doc) {
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) throw io::ReadError(file, "file not found");
    if (doc.LoadFile(file.c_str()) != tinyxml2::XML_SUCCESS) {
      std::string why = doc.ErrorStr() ? doc.ErrorStr() : "unknown error";
      throw io::ReadError(file, "XML: line " + std::to_string(doc.ErrorLineNum()) + ": " + why);
    }
    const XMLElement* root = doc.RootElement();
    if (root == nullptr || std::string(root->Name()) != "sdf") {
      throw io::ReadError(
          file, "sdf: the root element is <" + std::string(root ? root->Name() : "") + ">, not <sdf>");
    }
    return root;
  }

  [[noreturn]] static void fail(const std::filesystem::path& file, const XMLElement* e,
                                const std::string& ctx, const std::string& problem) {
    throw io::ReadError(file, "line " + std::to_string(e->GetLineNum()) + ": " + ctx + ": " + problem);
  }

  static std::vector<double> numbers(const std::filesystem::path& file, const XMLElement* e,
                                     const std::string& ctx) {
    std::vector<double> out;
    std::istringstream in(text_of(e));
    std::string token;
    while (in >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
        fail(file, e, ctx, "'" + token + "' is not a finite number");
      }
      out.push_back(v);
    }
    return out;
  }

  static std::vector<double> numbers_n(const std::filesystem::path& file, const XMLElement* e,
                                       const std::string& ctx, std::size_t n, const char* what) {
    auto v = numbers(file, e, ctx);
    if (v.size() != n) {
      fail(file, e, ctx,
           "expected " + std::to_string(n) + " numbers (" + what + "), got " + std::to_string(v.size()));
    }
    return v;
  }

  static Pose parse_pose(const std::filesystem::path& file, const XMLElement* e,
                         const std::string& parent_ctx) {
    const std::string ctx = parent_ctx + "/pose";
    for (const char* a : {"frame", "relative_to"}) {
      const std::string f = attr(e, a);
      if (!f.empty())
        fail(file, e, ctx,
             std::string(a) + "='" + f + "' is not supported (poses are relative to the parent)");
    }
    auto v = numbers_n(file, e, ctx, 6, "x y z roll pitch yaw");
    if (attr(e, "degrees") == "true" || attr(e, "degrees") == "1") {
      for (int i = 3; i < 6; ++i) v[static_cast<std::size_t>(i)] *= std::numbers::pi / 180.0;
    }
    return Pose::from_xyz_rpy(v[0], v[1], v[2], v[3], v[4], v[5]);
  }

  static std::optional<Pose> child_pose(const std::filesystem::path& file, const XMLElement* e,
                                        const std::string& ctx) {
    const XMLElement* p = e->FirstChildElement("pose");
    if (p == nullptr) return std::nullopt;
    return parse_pose(file, p, ctx);
  }

  void read_state(const XMLElement* world, const std::string& wctx) {
    for (const XMLElement* s = world->FirstChildElement("state"); s; s = s->NextSiblingElement("state")) {
      const std::string sctx = wctx + "/state";
      for (const XMLElement* m = s->FirstChildElement("model"); m; m = m->NextSiblingElement("model")) {
        const std::string name = attr(m, "name");
        const std::string mctx = sctx + "/model '" + name + "'";
        LinkState& st = state_[name];
        if (auto p = child_pose(world_file_, m, mctx)) st.model_pose = *p;
        for (const XMLElement* l = m->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
          const std::string lname = attr(l, "name");
          if (auto p = child_pose(world_file_, l, mctx + "/link '" + lname + "'")) st.link_poses[lname] = *p;
        }
      }
      // Models Gazebo inserted at run time are saved here as full definitions.
      if (const XMLElement* ins = s->FirstChildElement("insertions")) {
        for (const XMLElement* m = ins->FirstChildElement("model"); m; m = m->NextSiblingElement("model")) {
          insertions_.push_back(m);
        }
      }
    }
  }

  std::optional<std::filesystem::path> find_model_dir(const std::string& name) const {
    std::error_code ec;
    for (const auto& dir : search_) {
      const auto candidate = dir / name;
      if (std::filesystem::is_directory(candidate, ec)) return candidate;
    }
    return std::nullopt;
  }

  std::string search_list() const {
    std::string out;
    for (const auto& d : search_) out += (out.empty() ? "" : ", ") + d.string();
    return out;
  }

  /// A URI to a file path; nullopt when a model:// folder is not found.
  std::optional<std::filesystem::path> resolve(const std::string& uri,
                                               const std::filesystem::path& file) const {
    const std::string model_prefix = "model://";
    const std::string file_prefix = "file://";
    if (uri.rfind(model_prefix, 0) == 0) {
      const std::string rest = uri.substr(model_prefix.size());
      const auto slash = rest.find('/');
      const std::string name = rest.substr(0, slash);
      const auto dir = find_model_dir(name);
      if (!dir) return std::nullopt;
      return slash == std::string::npos ? *dir : *dir / rest.substr(slash + 1);
    }
    std::filesystem::path p = uri.rfind(file_prefix, 0) == 0
                                  ? std::filesystem::path(uri.substr(file_prefix.size()))
                                  : std::filesystem::path(uri);
    if (p.is_relative()) p = (file.has_parent_path() ? file.parent_path() : std::filesystem::path(".")) / p;
    return p;
  }

  void top_model(World& world, const XMLElement* model, const XMLElement* include,
                 const std::filesystem::path& file, const std::string& ctx) {
    ModelInfo info;
    const XMLElement* at = model ? model : include;
    info.name = model ? attr(model, "name") : text_of(include->FirstChildElement("name"));
    TriangleMesh mesh;
    std::vector<std::string> notes;
    try {
      if (model) {
        load_model(model, Pose(), std::nullopt, info.name, file, ctx + "/model '" + info.name + "'", mesh,
                   notes, true);
      } else {
        load_include(include, Pose(), file, ctx, info.name, mesh, notes, true);
      }
    } catch (const MissingResource& missing) {
      if (!options_.skip_missing) {
        throw io::ReadError(world_file_, "line " + std::to_string(at->GetLineNum()) + ": model '" +
                                             info.name + "' is missing: " + missing.what + " (search path: " +
                                             search_list() + "; --skip-missing loads the rest)");
      }
      info.status = ModelStatus::missing;
      info.detail = missing.what;
      world.models.push_back(info);
      return;
    }
    info.triangle_count = mesh.triangle_count();
    info.status = mesh.empty() ? ModelStatus::skipped : ModelStatus::loaded;
    for (const auto& n : notes) info.detail += (info.detail.empty() ? "" : "; ") + n;
    if (info.status == ModelStatus::skipped && info.detail.empty()) info.detail = "no geometry";
    world.mesh.append(mesh);
    world.models.push_back(info);
  }

  void load_include(const XMLElement* include, const Pose& parent, const std::filesystem::path& file,
                    const std::string& ctx, std::string& name, TriangleMesh& out,
                    std::vector<std::string>& notes, bool top_level) {
    const std::string uri = text_of(include->FirstChildElement("uri"));
    const std::string ictx = ctx + "/include '" + (name.empty() ? uri : name) + "'";
    if (uri.empty()) fail(file, include, ictx, "<uri> is missing or empty");
    const auto dir = resolve(uri, file);
    std::error_code ec;
    if (!dir || !std::filesystem::exists(*dir, ec)) throw MissingResource{uri + " not found"};
    std::filesystem::path sdf_file = *dir;
    if (std::filesystem::is_directory(*dir, ec)) sdf_file = model_sdf_file(*dir);
    tinyxml2::XMLDocument doc;
    const XMLElement* root = parse(sdf_file, doc);
    const XMLElement* model = root->FirstChildElement("model");
    if (model == nullptr)
      throw io::ReadError(sdf_file, "sdf: no <model> inside <sdf> (included from " + file.string() + ")");
    if (name.empty()) name = attr(model, "name");
    std::optional<Pose> pose_override = child_pose(file, include, ictx);
    load_model(model, parent, pose_override, name, sdf_file, "model '" + name + "'", out, notes, top_level);
  }

  static std::filesystem::path model_sdf_file(const std::filesystem::path& dir) {
    tinyxml2::XMLDocument cfg;
    const auto config = dir / "model.config";
    std::error_code ec;
    if (std::filesystem::exists(config, ec) && cfg.LoadFile(config.c_str()) == tinyxml2::XML_SUCCESS) {
      if (const XMLElement* m = cfg.RootElement(); m && m->FirstChildElement("sdf")) {
        const std::string f = text_of(m->FirstChildElement("sdf"));
        if (!f.empty() && std::filesystem::exists(dir / f, ec)) return dir / f;
      }
    }
    return dir / "model.sdf";
  }

  void load_model(const XMLElement* model, const Pose& parent, const std::optional<Pose>& pose_override,
                  const std::string& name, const std::filesystem::path& file, const std::string& ctx,
                  TriangleMesh& out, std::vector<std::string>& notes, bool top_level) {
    Pose model_pose = pose_override ? *pose_override : child_pose(file, model, ctx).value_or(Pose());
    const LinkState* st = nullptr;
    if (top_level) {
      if (auto it = state_.find(name); it != state_.end()) st = &it->second;
    }
    const Pose model_world = (st && st->model_pose) ? *st->model_pose : parent * model_pose;
    for (const XMLElement* e = model->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "link") {
        const std::string lname = attr(e, "name");
        const std::string lctx = ctx + "/link '" + lname + "'";
        const Pose link_rel = child_pose(file, e, lctx).value_or(Pose());
        Pose link_world = model_world * link_rel;
        if (st) {
          if (auto it = st->link_poses.find(lname); it != st->link_poses.end()) link_world = it->second;
        }
        load_link(e, link_world, file, lctx, out, notes);
      } else if (tag == "model") {
        load_model(e, model_world, std::nullopt, attr(e, "name"), file,
                   ctx + "/model '" + attr(e, "name") + "'", out, notes, false);
      } else if (tag == "include") {
        std::string sub = text_of(e->FirstChildElement("name"));
        load_include(e, model_world, file, ctx, sub, out, notes, false);
      }
    }
  }

  void load_link(const XMLElement* link, const Pose& link_world, const std::filesystem::path& file,
                 const std::string& ctx, TriangleMesh& out, std::vector<std::string>& notes) {
    const char* kind = link->FirstChildElement("visual") ? "visual" : "collision";
    for (const XMLElement* v = link->FirstChildElement(kind); v; v = v->NextSiblingElement(kind)) {
      const std::string vctx = ctx + "/" + kind + " '" + attr(v, "name") + "'";
      const Pose pose = link_world * child_pose(file, v, vctx).value_or(Pose());
      const XMLElement* g = v->FirstChildElement("geometry");
      if (g == nullptr) fail(file, v, vctx, "<geometry> is missing");
      load_geometry(g, pose, file, vctx + "/geometry", out, notes);
    }
  }

  void load_geometry(const XMLElement* g, const Pose& pose, const std::filesystem::path& file,
                     const std::string& ctx, TriangleMesh& out, std::vector<std::string>& notes) {
    const XMLElement* shape = g->FirstChildElement();
    if (shape == nullptr) fail(file, g, ctx, "no shape inside <geometry>");
    const std::string tag = shape->Name();
    const std::string sctx = ctx + "/" + tag;
    auto require = [&](const char* child) {
      const XMLElement* c = shape->FirstChildElement(child);
      if (c == nullptr) fail(file, shape, sctx, std::string("<") + child + "> is missing");
      return c;
    };
    if (tag == "mesh") {
      const std::string uri = text_of(require("uri"));
      if (uri.empty()) fail(file, shape, sctx + "/uri", "empty");
      Eigen::Vector3d scale = Eigen::Vector3d::Ones();
      if (const XMLElement* s = shape->FirstChildElement("scale")) {
        const auto v = numbers_n(file, s, sctx + "/scale", 3, "x y z");
        scale = Eigen::Vector3d(v[0], v[1], v[2]);
        if ((scale.array() == 0.0).any()) fail(file, s, sctx + "/scale", "a factor is zero");
      }
      if (shape->FirstChildElement("submesh")) notes.push_back("<submesh> ignored: the whole mesh is used");
      const auto path = resolve(uri, file);
      std::error_code ec;
      if (!path || !std::filesystem::exists(*path, ec)) throw MissingResource{"mesh " + uri + " not found"};
      out.append(cached_mesh(*path, file, shape, sctx).transformed(pose, scale));
    } else if (tag == "box") {
      const auto v = numbers_n(file, require("size"), sctx + "/size", 3, "x y z");
      out.append(make_box(Eigen::Vector3d(v[0], v[1], v[2])).transformed(pose));
    } else if (tag == "sphere") {
      const auto v = numbers_n(file, require("radius"), sctx + "/radius", 1, "radius");
      out.append(make_sphere(v[0]).transformed(pose));
    } else if (tag == "cylinder") {
      const auto r = numbers_n(file, require("radius"), sctx + "/radius", 1, "radius");
      const auto l = numbers_n(file, require("length"), sctx + "/length", 1, "length");
      out.append(make_cylinder(r[0], l[0]).transformed(pose));
    } else if (tag == "plane") {
      Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
      Eigen::Vector2d size(1.0, 1.0);
      if (const XMLElement* n = shape->FirstChildElement("normal")) {
        const auto v = numbers_n(file, n, sctx + "/normal", 3, "x y z");
        normal = Eigen::Vector3d(v[0], v[1], v[2]);
        if (normal.norm() < 1e-12) fail(file, n, sctx + "/normal", "is zero");
      }
      if (const XMLElement* s = shape->FirstChildElement("size")) {
        const auto v = numbers_n(file, s, sctx + "/size", 2, "x y");
        size = Eigen::Vector2d(v[0], v[1]);
      }
      if (!options_.include_planes) {
        notes.push_back("plane skipped (include_planes / --planes off)");
        return;
      }
      out.append(make_plane(normal, size).transformed(pose));
    } else {
      notes.push_back("<" + tag + "> geometry not supported, skipped");
    }
  }

  const TriangleMesh& cached_mesh(const std::filesystem::path& path, const std::filesystem::path& file,
                                  const XMLElement* at, const std::string& ctx) {
    const std::string key = std::filesystem::weakly_canonical(path).string();
    if (auto it = meshes_.find(key); it != meshes_.end()) return it->second;
    try {
      return meshes_.emplace(key, load_mesh(path)).first->second;
    } catch (const io::ReadError& e) {
      throw io::ReadError(e.file(), problem_of(e) + " (used by " + file.string() + " line " +
                                        std::to_string(at->GetLineNum()) + ", " + ctx + ")");
    }
  }

  std::filesystem::path world_file_;
  WorldLoadOptions options_;
  std::vector<std::filesystem::path> search_;
  std::map<std::string, LinkState> state_;
  std::vector<const XMLElement*> insertions_;
  std::map<std::string, TriangleMesh> meshes_;
};

}  // namespace

World load_sdf_world(const std::filesystem::path& path, const WorldLoadOptions& options) {
  return SdfLoader(path, options).load();
}

}  // namespace speleo::sim
