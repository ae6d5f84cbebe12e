// peptflow simulate : synthetic LoRs of tracer scenes seen by a two-face or ring camera, plus
// the ground truth (library module peptflow::sim).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <numbers>
#include <optional>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/parallel.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/sim/simulator.hpp"
#include "peptflow/sim/tof.hpp"

namespace peptflow::cli {

namespace {

/// Library option names -> the flags that set them, so errors name what the user typed.
const std::map<std::string, std::string>& flag_names() {
  static const std::map<std::string, std::string> names{
      {"geometry", "--camera"},
      {"ring_radius_mm", "--ring-radius"},
      {"ring_length_mm", "--ring-length"},
      {"ring_fov_radius_mm", "--ring-fov-radius"},
      {"separation_mm", "--separation"},
      {"face_width_mm", "--width"},
      {"face_height_mm", "--height"},
      {"blur_fwhm_mm", "--blur-fwhm"},
      {"lor_rate_per_s", "--rate"},
      {"scatter_fraction", "--scatter-fraction"},
      {"random_fraction", "--random-fraction"},
      {"scatter_max_angle_deg", "--scatter-max-angle"},
      {"positron_range_mm", "--positron-range"},
      {"duration_ms", "--duration-ms"},
      {"max_lors", "--lors"},
      {"interval_ms", "--truth-interval-ms"},
      {"threads", "--threads"},
  };
  return names;
}

/// Re-throws a library OptionError under the CLI flag's name. With `single_scene` (the
/// tracer came from --scene and its flags), "tracer 1 radius" is --radius etc.
[[noreturn]] void rethrow_as_flag(const OptionError& e, bool single_scene) {
  static const std::map<std::string, std::string> scene_flags{
      {"tracer 1 position", "--position"}, {"tracer 1 centre", "--centre"},
      {"tracer 1 radius", "--radius"},     {"tracer 1 speed", "--rev-per-s"},
      {"tracer 1 axis", "--axis"},         {"tracer 1 phase", "--phase-deg"}};
  const auto& names = flag_names();
  std::string flag;
  if (auto it = names.find(e.option()); it != names.end()) flag = it->second;
  if (single_scene) {
    if (auto it = scene_flags.find(e.option()); it != scene_flags.end()) flag = it->second;
    if (e.option().ends_with(" trajectory")) flag = "--trajectory";
  }
  if (flag.empty()) throw e;
  std::string what = e.reason();
  if (single_scene && e.option().ends_with(" trajectory")) what = e.option() + ": " + what;
  throw OptionError(flag, what);
}

std::string describe(const sim::SimulationOptions& o, const sim::Scene& scene) {
  const auto& c = o.camera;
  std::string text =
      c.geometry == sim::CameraGeometry::ring
          ? fmt::format("geometry=ring ring_radius_mm={} ring_length_mm={} ring_fov_radius_mm={} ",
                        c.ring_radius_mm, c.ring_length_mm, c.ring_fov_radius_mm)
          : fmt::format("separation_mm={} face_width_mm={} face_height_mm={} ", c.separation_mm,
                        c.face_width_mm, c.face_height_mm);
  text += fmt::format(
      "blur_fwhm_mm={} lor_rate_per_s={} rate_model={} scatter_fraction={} random_fraction={} "
      "scatter_max_angle_deg={} positron_range_mm={} seed={}",
      c.blur_fwhm_mm, c.lor_rate_per_s, sim::to_string(c.rate_model), c.scatter_fraction,
      c.random_fraction, c.scatter_max_angle_deg, c.positron_range_mm, o.seed);
  if (o.duration_ms) text += fmt::format(" duration_ms={}", *o.duration_ms);
  if (o.max_lors) text += fmt::format(" max_lors={}", *o.max_lors);
  for (std::size_t k = 0; k < scene.tracers.size(); ++k) {
    const auto& tr = scene.tracers[k];
    text += fmt::format("; tracer {} activity={} ", k + 1, tr.activity);
    if (const auto* s = std::get_if<sim::StaticPoint>(&tr.motion))
      text += fmt::format("static position={},{},{}", s->position.x(), s->position.y(),
                          s->position.z());
    else if (const auto* ci = std::get_if<sim::Circle>(&tr.motion))
      text +=
          fmt::format("circle centre={},{},{} radius={} rev_per_s={} axis={},{},{} phase_rad={}",
                      ci->centre.x(), ci->centre.y(), ci->centre.z(), ci->radius_mm, ci->rev_per_s,
                      ci->axis.x(), ci->axis.y(), ci->axis.z(), ci->phase_rad);
    else
      text +=
          fmt::format("trajectory points={}", std::get<sim::Trajectory>(tr.motion).times_ms.size());
  }
  return text;
}

}  // namespace

int run_simulate(const std::vector<std::string>& args) {
  const sim::CameraOptions defaults;
  sim::SimulationOptions options;
  sim::TofOptions tof;
  tof.fwhm_ps = 0.0;  // 0: no time of flight (the flag's default)
  sim::CameraOptions& cam = options.camera;
  std::string scene_kind = "circle", position, centre, axis = "0,0,1", trajectory, output, truth;
  std::vector<std::string> tracer_specs;
  std::string rate_model = "geometric", geometry = "faces";
  double radius = 60.0, rev_per_s = 1.0, phase_deg = 0.0, truth_interval = 1.0;
  double blur_sigma = 0.0;
  std::uint64_t lors = 0;
  double duration = 0.0;
  std::size_t chunk = 1 << 16;
  unsigned threads = 0;  // all cores: the output is the same for every count

  // clang-format off
  po::options_description visible("options");
  po::options_description scene_opts("scene (one tracer; or --tracer, repeatable)");
  scene_opts.add_options()
      ("scene", po::value(&scene_kind)->default_value(scene_kind), "static, circle or trajectory")
      ("position", po::value(&position), "static: X,Y,Z in mm (default: centre of the field of view)")
      ("centre", po::value(&centre), "circle: centre X,Y,Z in mm (default: centre of the field of view)")
      ("radius", po::value(&radius)->default_value(radius), "circle: radius (mm)")
      ("rev-per-s", po::value(&rev_per_s)->default_value(rev_per_s), "circle: revolutions per second")
      ("rpm", po::value<double>(), "circle: revolutions per minute (instead of --rev-per-s)")
      ("axis", po::value(&axis)->default_value(axis), "circle: axis X,Y,Z (counter-clockwise about it)")
      ("phase-deg", po::value(&phase_deg)->default_value(phase_deg), "circle: angle at t = 0 (degrees)")
      ("trajectory", po::value(&trajectory),
       "trajectory: location file (CSV/HDF5: t,x,y,z[,tracer]); one tracer per `tracer` value")
      ("tracer", po::value(&tracer_specs)->composing(),
       "a tracer, e.g. \"circle centre=300,250,300 radius=60 rpm=42 activity=2\", "
       "\"static position=300,250,300\", \"trajectory file=F tracer=2\"; repeat for several");
  po::options_description camera_opts(
      "camera (faces: at z = 0 and z = separation, [0,width] x [0,height]; ring: the cylinder "
      "x^2 + y^2 = radius^2, |z| <= length / 2, the ECAT HR++ frame)");
  camera_opts.add_options()
      ("camera", po::value(&geometry)->default_value(geometry),
       "faces (two parallel faces, ADAC Forte) or ring (Siemens ECAT HR++ of PEPT Cape Town)")
      ("ring-radius", po::value(&cam.ring_radius_mm)->default_value(defaults.ring_radius_mm),
       "ring: radius of the detector cylinder (mm; HR++: 412 + 7 mm depth of interaction)")
      ("ring-length", po::value(&cam.ring_length_mm)->default_value(defaults.ring_length_mm),
       "ring: axial length (mm; HR++: 48 rings x 4.85 mm)")
      ("ring-fov-radius", po::value(&cam.ring_fov_radius_mm)->default_value(defaults.ring_fov_radius_mm, "296.3"),
       "ring: only LoRs passing within this distance of the axis are recorded (mm)")
      ("separation", po::value(&cam.separation_mm)->default_value(defaults.separation_mm), "face separation (mm)")
      ("width", po::value(&cam.face_width_mm)->default_value(defaults.face_width_mm), "face extent in x (mm)")
      ("height", po::value(&cam.face_height_mm)->default_value(defaults.face_height_mm), "face extent in y (mm)")
      ("blur-fwhm", po::value(&cam.blur_fwhm_mm)->default_value(defaults.blur_fwhm_mm, "9.419 (sigma 4)"),
       "endpoint blur FWHM on each face axis (mm)")
      ("blur-sigma", po::value(&blur_sigma), "endpoint blur as sigma (mm), instead of --blur-fwhm")
      ("rate", po::value(&cam.lor_rate_per_s)->default_value(defaults.lor_rate_per_s),
       "recorded LoRs/s with the tracers at the centre of the field of view")
      ("rate-model", po::value(&rate_model)->default_value(rate_model),
       "geometric: the rate follows the acceptance at the tracers (--rate at the centre); "
       "constant: always --rate, with exactly the given fractions")
      ("scatter-fraction", po::value(&cam.scatter_fraction)->default_value(defaults.scatter_fraction, "0.1"),
       "fraction of recorded LoRs with one photon scattered")
      ("random-fraction", po::value(&cam.random_fraction)->default_value(defaults.random_fraction, "0.1"),
       "fraction of recorded LoRs that are random coincidences")
      ("scatter-max-angle", po::value(&cam.scatter_max_angle_deg)->default_value(defaults.scatter_max_angle_deg),
       "largest Compton angle the energy window accepts (degrees)")
      ("positron-range", po::value(&cam.positron_range_mm)->default_value(0.0),
       "mean 3-D positron range (mm); 0 = off")
      ("tof-fwhm-ps", po::value(&tof.fwhm_ps)->default_value(0.0),
       "time of flight: coincidence timing resolution (FWHM, ps) of the column tof_dt = t2 - t1 "
       "written with the LoRs; 0 = none");
  visible.add_options()
      ("output,o", po::value(&output), "LoR file: .csv or .h5 (without: generate, count and time only)")
      ("truth", po::value(&truth), "ground-truth location file: .csv or .h5")
      ("duration-ms", po::value(&duration), "simulated time (ms)")
      ("lors", po::value(&lors), "number of LoRs")
      ("seed", po::value(&options.seed)->default_value(options.seed), "random seed (same seed, same output)")
      ("truth-interval-ms", po::value(&truth_interval)->default_value(truth_interval),
       "interval of the ground-truth samples (ms)")
      ("chunk", po::value(&chunk)->default_value(chunk), "LoRs per chunk while streaming")
      ("threads", po::value(&threads)->default_value(threads),
       "threads generating LoRs (0 = all cores; the output does not depend on it)");
  visible.add(scene_opts).add(camera_opts);
  // clang-format on
  const po::variables_map vm = parse_command_line(
      "simulate", "[options] [-o LORS] [--truth TRUTH]",
      "Simulates the LoRs a positron camera (two faces, or a ring with --camera ring)\n"
      "records from tracers (static, on a circle, along a trajectory; several with\n"
      "--tracer), with Gaussian detector blur,\n"
      "scattered and random LoRs and optional positron range, and writes them with an\n"
      "`origin` column (k: true LoR of tracer k, -k: scattered, 0: random) and the ground\n"
      "truth (t,x,y,z,error=0,n_used=0,tracer,vx,vy,vz). Same seed, same output.",
      visible, po::options_description(), po::positional_options_description(), args);
  if (chunk == 0) throw UsageError{"simulate: option '--chunk' must be at least 1"};

  if (vm.count("blur-sigma")) {
    if (!vm["blur-fwhm"].defaulted())
      throw OptionError("--blur-sigma", "give --blur-fwhm or --blur-sigma, not both");
    cam.blur_fwhm_mm = blur_sigma / sim::kSigmaPerFwhm;
  }
  cam.rate_model = sim::rate_model_from_string(rate_model.c_str(), "--rate-model");
  cam.geometry = sim::camera_geometry_from_string(geometry.c_str(), "--camera");
  if (cam.geometry == sim::CameraGeometry::ring)
    for (const char* flag : {"separation", "width", "height"})
      if (!vm[flag].defaulted())
        throw OptionError(std::string("--") + flag, "is a two-face option; not with --camera ring");
  if (cam.geometry == sim::CameraGeometry::faces)
    for (const char* flag : {"ring-radius", "ring-length", "ring-fov-radius"})
      if (!vm[flag].defaulted())
        throw OptionError(std::string("--") + flag, "is a ring option; give --camera ring");
  if (vm.count("duration-ms")) options.duration_ms = duration;
  if (vm.count("lors")) options.max_lors = lors;
  options.threads = static_cast<unsigned>(resolve_threads(threads));

  sim::Scene scene;
  const Eigen::Vector3d fov_centre = cam.centre();
  if (!tracer_specs.empty()) {
    if (!vm["scene"].defaulted())
      throw OptionError("--tracer", "give --scene or --tracer, not both");
    for (const auto& spec : tracer_specs)
      scene.tracers.push_back(sim::parse_tracer(spec, "--tracer"));
  } else if (scene_kind == "static") {
    sim::StaticPoint s;
    s.position = position.empty() ? fov_centre : sim::parse_vector3(position, "--position");
    scene.tracers.push_back({s, 1.0});
  } else if (scene_kind == "circle") {
    sim::Circle c;
    c.centre = centre.empty() ? fov_centre : sim::parse_vector3(centre, "--centre");
    c.radius_mm = radius;
    c.rev_per_s = rev_per_s;
    if (vm.count("rpm")) {
      if (!vm["rev-per-s"].defaulted())
        throw OptionError("--rpm", "give --rpm or --rev-per-s, not both");
      c.rev_per_s = vm["rpm"].as<double>() / 60.0;
    }
    c.axis = sim::parse_vector3(axis, "--axis");
    c.phase_rad = phase_deg * std::numbers::pi / 180.0;
    scene.tracers.push_back({c, 1.0});
  } else if (scene_kind == "trajectory") {
    if (trajectory.empty())
      throw OptionError("--trajectory", "the trajectory scene needs a location file");
    const LocationBatch locations = io::read_all_locations({std::filesystem::path(trajectory)});
    for (auto& t : sim::trajectories_from_locations(locations, "--trajectory"))
      scene.tracers.push_back({std::move(t), 1.0});
  } else {
    throw OptionError("--scene",
                      fmt::format("unknown scene '{}' (static, circle, trajectory)", scene_kind));
  }
  if (!options.duration_ms && !options.max_lors) {
    // A trajectory defines its own length; other scenes need a limit.
    double end = 0.0;
    bool all_trajectories = true;
    for (const auto& tr : scene.tracers) {
      if (const auto* t = std::get_if<sim::Trajectory>(&tr.motion))
        end = std::max(end, t->times_ms.empty() ? 0.0 : t->times_ms.back());
      else
        all_trajectories = false;
    }
    if (!all_trajectories || !(end > 0.0))
      throw OptionError("--duration-ms", "give --duration-ms or --lors (how much to simulate)");
    options.duration_ms = end;
  }

  std::optional<sim::Simulator> simulator;
  tof.seed = options.seed;  // same seed, same output, timing noise included
  if (tof.fwhm_ps != 0.0) {
    try {
      tof.validate();
    } catch (const OptionError& e) {
      throw OptionError("--tof-fwhm-ps", e.reason());
    }
  }
  try {
    simulator.emplace(scene, options);
    if (!truth.empty()) sim::TruthOptions{truth_interval, 0.0}.validate();
  } catch (const OptionError& e) {
    rethrow_as_flag(e, tracer_specs.empty());
  }

  io::WriteOptions wopts;
  wopts.provenance.command = "peptflow simulate";
  wopts.provenance.options = describe(options, scene);
  if (tof.fwhm_ps > 0.0) wopts.provenance.options += fmt::format(" tof_fwhm_ps={}", tof.fwhm_ps);
  if (cam.geometry == sim::CameraGeometry::faces) wopts.separation_mm = cam.separation_mm;
  if (!output.empty()) io::output_format(output, wopts);  // bad extension: fail before work
  if (!truth.empty()) io::output_format(truth, wopts);

  std::unique_ptr<io::LorWriter> writer;
  if (!output.empty()) writer = io::create_lor_writer(output, wopts);
  const auto start = std::chrono::steady_clock::now();
  LorBatch batch;
  double last_t = 0.0;
  std::uint64_t rows_made = 0;
  while (simulator->next(batch, chunk)) {
    check_interrupted();
    if (tof.fwhm_ps > 0.0) sim::add_time_of_flight(batch, simulator->scene(), tof, rows_made);
    rows_made += batch.size();
    last_t = batch(batch.size() - 1, LorBatch::t);
    if (writer) writer->write(batch);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  check_interrupted();
  if (writer) writer->commit();

  const sim::SimulationSummary& s = simulator->summary();
  fmt::print(
      "simulated {} LoRs ({} true, {} scattered, {} random) over {:.6g} ms in {:.3f} s "
      "({:.3g} LoRs/s)\n",
      s.lors(), s.true_lors, s.scattered_lors, s.random_lors, s.time_ms, seconds,
      seconds > 0 ? static_cast<double>(s.lors()) / seconds : 0.0);
  if (writer) fmt::print("wrote {} LoRs to {}\n", s.lors(), output);

  if (!truth.empty()) {
    const double end = options.duration_ms ? *options.duration_ms : last_t;
    sim::TruthStream stream(scene, sim::TruthOptions{truth_interval, end});
    auto truth_writer = io::create_location_writer(truth, wopts);
    LocationBatch rows;
    std::uint64_t n = 0;
    while (stream.next(rows, chunk)) {
      check_interrupted();
      truth_writer->write(rows);
      n += rows.size();
    }
    truth_writer->commit();
    fmt::print("wrote {} true locations to {}\n", n, truth);
  }
  return 0;
}

}  // namespace peptflow::cli
