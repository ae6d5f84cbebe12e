#include "peptflow/sim/scene.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/sim/camera.hpp"

namespace peptflow::sim {

namespace {

bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

std::string fmt3(const Eigen::Vector3d& v) {
  return fmt::format("({}, {}, {})", v.x(), v.y(), v.z());
}

/// Index of the segment [k, k+1] of `times` holding t (times.size() >= 2), starting the
/// search at `hint` (monotone time gives O(1) per call).
std::size_t segment(const std::vector<double>& times, double t, std::size_t hint) {
  const std::size_t last = times.size() - 2;
  if (hint > last) hint = last;
  if (times[hint] <= t && t < times[hint + 1]) return hint;
  if (hint < last && times[hint + 1] <= t && t < times[hint + 2]) return hint + 1;
  auto it = std::upper_bound(times.begin(), times.end(), t);
  std::size_t k = static_cast<std::size_t>(it - times.begin());
  k = k == 0 ? 0 : k - 1;
  return std::min(k, last);
}

double parse_number(std::string_view text, std::string_view option, std::string_view key) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v))
    throw OptionError(std::string(option),
                      fmt::format("'{}' needs a finite number, not '{}'", key, text));
  return v;
}

}  // namespace

namespace {

/// The ring's field of view holds the whole circle: its axial extent exactly, its
/// largest distance from the axis on 4096 points (a circle inside the ring has them < 0.7 mm
/// apart, so the maximum is missed by < 2e-4 mm).
bool circle_in_ring(const Circle& c, const CameraOptions& camera) {
  Eigen::Vector3d e1, e2;
  circle_basis(c, e1, e2);
  const double half_z =
      c.radius_mm *
      std::sqrt(std::max(0.0, 1.0 - c.axis.normalized().z() * c.axis.normalized().z()));
  if (!(std::abs(c.centre.z()) + half_z < 0.5 * camera.ring_length_mm)) return false;
  constexpr int kPoints = 4096;
  for (int i = 0; i < kPoints; ++i) {
    const double a = 2.0 * std::numbers::pi * i / kPoints;
    const Eigen::Vector3d p = c.centre + c.radius_mm * (std::cos(a) * e1 + std::sin(a) * e2);
    if (!(p.x() * p.x() + p.y() * p.y() < camera.ring_radius_mm * camera.ring_radius_mm))
      return false;
  }
  return true;
}

}  // namespace

Eigen::Vector3d parse_vector3(std::string_view text, std::string_view option) {
  Eigen::Vector3d v;
  std::size_t start = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t comma = text.find(',', start);
    if ((i < 2) != (comma != std::string_view::npos))
      throw OptionError(std::string(option),
                        fmt::format("expected three numbers 'x,y,z', not '{}'", text));
    const std::string_view part =
        text.substr(start, i < 2 ? comma - start : std::string_view::npos);
    v[i] = parse_number(part, option, text);
    start = comma + 1;
  }
  return v;
}

void circle_basis(const Circle& circle, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d n = circle.axis.normalized();
  // cos 25 deg = 0.906: project x unless the axis is close to x.
  const Eigen::Vector3d ref =
      std::abs(n.x()) < 0.906 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  e1 = (ref - ref.dot(n) * n).normalized();
  e2 = n.cross(e1);
}

TracerState state_at(const Motion& motion, double t) {
  if (const auto* s = std::get_if<StaticPoint>(&motion))
    return {s->position, Eigen::Vector3d::Zero()};
  if (const auto* c = std::get_if<Circle>(&motion)) {
    Eigen::Vector3d e1, e2;
    circle_basis(*c, e1, e2);
    const double omega = 2.0 * std::numbers::pi * c->rev_per_s / 1000.0;  // rad/ms
    const double a = omega * t + c->phase_rad;
    const double ca = std::cos(a), sa = std::sin(a);
    return {c->centre + c->radius_mm * (ca * e1 + sa * e2),
            c->radius_mm * omega * (-sa * e1 + ca * e2)};
  }
  const auto& tr = std::get<Trajectory>(motion);
  if (tr.times_ms.size() == 1 || t <= tr.times_ms.front())
    return {tr.positions.front(), Eigen::Vector3d::Zero()};
  if (t >= tr.times_ms.back()) return {tr.positions.back(), Eigen::Vector3d::Zero()};
  const std::size_t k = segment(tr.times_ms, t, 0);
  const double dt = tr.times_ms[k + 1] - tr.times_ms[k];
  const double w = (t - tr.times_ms[k]) / dt;
  const Eigen::Vector3d d = tr.positions[k + 1] - tr.positions[k];
  return {tr.positions[k] + w * d, d / dt};
}

Eigen::Vector3d position_at(const Motion& motion, double t) { return state_at(motion, t).position; }

void Scene::validate(const CameraOptions& camera) const {
  if (tracers.empty()) throw OptionError("tracers", "the scene has no tracer");
  for (std::size_t i = 0; i < tracers.size(); ++i) {
    const Tracer& tr = tracers[i];
    const std::string name = fmt::format("tracer {}", i + 1);
    if (!std::isfinite(tr.activity) || !(tr.activity > 0.0))
      throw OptionError(name + " activity", fmt::format("must be > 0, not {}", tr.activity));
    if (const auto* s = std::get_if<StaticPoint>(&tr.motion)) {
      if (!finite3(s->position) || !camera.in_field_of_view(s->position))
        throw OptionError(name + " position",
                          fmt::format("{} is outside the field of view {}", fmt3(s->position),
                                      camera.field_of_view_text()));
    } else if (const auto* c = std::get_if<Circle>(&tr.motion)) {
      if (!finite3(c->centre)) throw OptionError(name + " centre", "must be finite");
      if (!std::isfinite(c->radius_mm) || !(c->radius_mm > 0.0))
        throw OptionError(name + " radius", fmt::format("must be > 0, not {}", c->radius_mm));
      if (!std::isfinite(c->rev_per_s)) throw OptionError(name + " speed", "must be finite");
      if (!std::isfinite(c->phase_rad)) throw OptionError(name + " phase", "must be finite");
      if (!finite3(c->axis) || !(c->axis.norm() > 0.0))
        throw OptionError(name + " axis", "must be a finite non-zero vector");
      // Extent of the circle along camera axis i: radius * sqrt(1 - n_i^2).
      const Eigen::Vector3d n = c->axis.normalized();
      const Eigen::Vector3d half =
          c->radius_mm * (Eigen::Vector3d::Ones() - n.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
      const Eigen::Vector3d lo = c->centre - half, hi = c->centre + half;
      const bool inside = camera.geometry == CameraGeometry::ring
                              ? circle_in_ring(*c, camera)
                              : lo.x() > 0.0 && lo.y() > 0.0 && lo.z() > 0.0 &&
                                    hi.x() < camera.face_width_mm &&
                                    hi.y() < camera.face_height_mm && hi.z() < camera.separation_mm;
      if (!inside)
        throw OptionError(name + " radius",
                          fmt::format("the circle (centre {}, radius {} mm) leaves the field of "
                                      "view {}",
                                      fmt3(c->centre), c->radius_mm, camera.field_of_view_text()));
    } else {
      const auto& t = std::get<Trajectory>(tr.motion);
      if (t.times_ms.empty()) throw OptionError(name + " trajectory", "has no points");
      if (t.times_ms.size() != t.positions.size())
        throw OptionError(name + " trajectory", "needs one position per time");
      for (std::size_t k = 0; k < t.times_ms.size(); ++k) {
        if (!std::isfinite(t.times_ms[k]) || !finite3(t.positions[k]))
          throw OptionError(name + " trajectory", fmt::format("point {} is not finite", k + 1));
        if (k > 0 && !(t.times_ms[k] > t.times_ms[k - 1]))
          throw OptionError(name + " trajectory",
                            fmt::format("times must increase: point {} at {} ms follows {} ms",
                                        k + 1, t.times_ms[k], t.times_ms[k - 1]));
      }
    }
  }
}

std::vector<Trajectory> trajectories_from_locations(const LocationBatch& locations,
                                                    std::string_view option) {
  const std::string opt(option);
  if (locations.empty()) throw OptionError(opt, "the location file has no rows");
  const ExtraColumn* ids = locations.find_extra("tracer");
  std::map<double, Trajectory> by_id;
  for (std::size_t i = 0; i < locations.size(); ++i) {
    const double id = ids ? ids->values[i] : 0.0;
    Trajectory& tr = by_id[id];
    const double t = locations(i, LocationBatch::t);
    const Eigen::Vector3d p(locations(i, LocationBatch::x), locations(i, LocationBatch::y),
                            locations(i, LocationBatch::z));
    if (!std::isfinite(t) || !finite3(p))
      throw OptionError(opt, fmt::format("row {} is not finite", i + 1));
    if (!tr.times_ms.empty() && !(t > tr.times_ms.back()))
      throw OptionError(opt, fmt::format("row {}: time {} ms does not follow {} ms of the same "
                                         "tracer (times must increase)",
                                         i + 1, t, tr.times_ms.back()));
    tr.times_ms.push_back(t);
    tr.positions.push_back(p);
  }
  std::vector<Trajectory> out;
  for (auto& [id, tr] : by_id) out.push_back(std::move(tr));
  return out;
}

Tracer parse_tracer(std::string_view spec, std::string_view option) {
  const std::string opt(option);
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < spec.size()) {
    while (i < spec.size() && (spec[i] == ' ' || spec[i] == ';' || spec[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < spec.size() && spec[j] != ' ' && spec[j] != ';' && spec[j] != '\t') ++j;
    if (j > i) tokens.push_back(spec.substr(i, j - i));
    i = j;
  }
  if (tokens.empty()) throw OptionError(opt, "empty tracer description");
  const std::string_view kind = tokens[0];
  std::map<std::string, std::string_view> fields;
  for (std::size_t k = 1; k < tokens.size(); ++k) {
    const std::size_t eq = tokens[k].find('=');
    if (eq == std::string_view::npos || eq == 0)
      throw OptionError(opt, fmt::format("expected key=value, not '{}'", tokens[k]));
    if (!fields.emplace(std::string(tokens[k].substr(0, eq)), tokens[k].substr(eq + 1)).second)
      throw OptionError(opt, fmt::format("'{}' given twice", tokens[k].substr(0, eq)));
  }
  auto take = [&](const char* key) -> std::optional<std::string_view> {
    auto it = fields.find(key);
    if (it == fields.end()) return std::nullopt;
    std::string_view v = it->second;
    fields.erase(it);
    return v;
  };
  Tracer tracer;
  if (auto a = take("activity")) tracer.activity = parse_number(*a, opt, "activity");
  if (kind == "static") {
    StaticPoint s;
    if (auto v = take("position")) s.position = parse_vector3(*v, opt);
    tracer.motion = s;
  } else if (kind == "circle") {
    Circle c;
    if (auto v = take("centre")) c.centre = parse_vector3(*v, opt);
    if (auto v = take("radius")) c.radius_mm = parse_number(*v, opt, "radius");
    const auto rev = take("rev_per_s"), rpm = take("rpm");
    if (rev && rpm) throw OptionError(opt, "give rev_per_s or rpm, not both");
    if (rev) c.rev_per_s = parse_number(*rev, opt, "rev_per_s");
    if (rpm) c.rev_per_s = parse_number(*rpm, opt, "rpm") / 60.0;
    if (auto v = take("axis")) c.axis = parse_vector3(*v, opt);
    if (auto v = take("phase_deg"))
      c.phase_rad = parse_number(*v, opt, "phase_deg") * std::numbers::pi / 180.0;
    tracer.motion = c;
  } else if (kind == "trajectory") {
    const auto file = take("file");
    if (!file) throw OptionError(opt, "a trajectory needs file=PATH");
    const LocationBatch locations = io::read_all_locations({std::filesystem::path(*file)});
    const ExtraColumn* ids = locations.find_extra("tracer");
    if (auto id = take("tracer")) {
      if (!ids) throw OptionError(opt, fmt::format("{} has no 'tracer' column", *file));
      const double want = parse_number(*id, opt, "tracer");
      LocationBatch one;
      for (std::size_t r = 0; r < locations.size(); ++r)
        if (ids->values[r] == want) one.append(locations, r, 1);
      if (one.empty())
        throw OptionError(opt, fmt::format("{} has no rows of tracer {}", *file, want));
      tracer.motion = std::move(trajectories_from_locations(one, opt).front());
    } else {
      auto all = trajectories_from_locations(locations, opt);
      if (all.size() != 1)
        throw OptionError(
            opt, fmt::format("{} holds {} tracers: pick one with tracer=ID", *file, all.size()));
      tracer.motion = std::move(all.front());
    }
  } else {
    throw OptionError(opt,
                      fmt::format("unknown tracer kind '{}' (static, circle, trajectory)", kind));
  }
  if (!fields.empty())
    throw OptionError(
        opt, fmt::format("unknown field '{}' for a {} tracer", fields.begin()->first, kind));
  return tracer;
}

}  // namespace peptflow::sim
