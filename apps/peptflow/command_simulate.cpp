// peptflow simulate : synthetic LoRs of tracer scenes seen by a two-face or ring camera, plus
// the ground truth (library module peptflow::sim).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <numbers>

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

/// The flags of `peptflow simulate`, parsed (the library options filled where they map
/// one to one; the rest is turned into them by apply_camera_flags and build_scene).
struct SimulateFlags {
  sim::SimulationOptions options;
  sim::TofOptions tof;
  std::string scene_kind = "circle", position, centre, axis = "0,0,1", trajectory, output, truth;
  std::vector<std::string> tracer_specs;
  std::string rate_model = "geometric", geometry = "faces";
  double radius = 60.0, rev_per_s = 1.0, phase_deg = 0.0, truth_interval = 1.0;
  double blur_sigma = 0.0;
  std::uint64_t lors = 0;
  double duration = 0.0;
  std::size_t chunk = 1 << 16;
  unsigned threads = 0;  // all cores: the output is the same for every count
  po::variables_map vm;
};

/// Parses the command line into `f` (which the option descriptions point into).
void parse_simulate_flags(const std::vector<std::string>& args, SimulateFlags& f) {
  const sim::CameraOptions defaults;
  f.tof.fwhm_ps = 0.0;  // 0: no time of flight (the flag's default)
  sim::CameraOptions& cam = f.options.camera;
  // clang-format off
  po::options_description visible("options");
  po::options_description scene_opts("scene (one tracer; or --tracer, repeatable)");
  scene_opts.add_options()
      ("scene", po::value(&f.scene_kind)->default_value(f.scene_kind), "static, circle or trajectory")
      ("position", po::value(&f.position), "static: X,Y,Z in mm (default: centre of the field of view)")
      ("centre", po::value(&f.centre), "circle: centre X,Y,Z in mm (default: centre of the field of view)")
      ("radius", po::value(&f.radius)->default_value(f.radius), "circle: radius (mm)")
      ("rev-per-s", po::value(&f.rev_per_s)->default_value(f.rev_per_s), "circle: revolutions per second")
      ("rpm", po::value<double>(), "circle: revolutions per minute (instead of --rev-per-s)")
      ("axis", po::value(&f.axis)->default_value(f.axis), "circle: axis X,Y,Z (counter-clockwise about it)")
      ("phase-deg", po::value(&f.phase_deg)->default_value(f.phase_deg), "circle: angle at t = 0 (degrees)")
      ("trajectory", po::value(&f.trajectory),
       "trajectory: location file (CSV/HDF5: t,x,y,z[,tracer]); one tracer per `tracer` value")
      ("tracer", po::value(&f.tracer_specs)->composing(),
       "a tracer, e.g. \"circle centre=300,250,300 radius=60 rpm=42 activity=2\", "
       "\"static position=300,250,300\", \"trajectory file=F tracer=2\"; repeat for several");
  po::options_description camera_opts(
      "camera (faces: at z = 0 and z = separation, [0,width] x [0,height]; ring: the cylinder "
      "x^2 + y^2 = radius^2, |z| <= length / 2, the ECAT HR++ frame)");
  camera_opts.add_options()
      ("camera", po::value(&f.geometry)->default_value(f.geometry),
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
      ("blur-sigma", po::value(&f.blur_sigma), "endpoint blur as sigma (mm), instead of --blur-fwhm")
      ("rate", po::value(&cam.lor_rate_per_s)->default_value(defaults.lor_rate_per_s),
       "recorded LoRs/s with the tracers at the centre of the field of view")
      ("rate-model", po::value(&f.rate_model)->default_value(f.rate_model),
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
      ("tof-fwhm-ps", po::value(&f.tof.fwhm_ps)->default_value(0.0),
       "time of flight: coincidence timing resolution (FWHM, ps) of the column tof_dt = t2 - t1 "
       "written with the LoRs; 0 = none");
  visible.add_options()
      ("output,o", po::value(&f.output), "LoR file: .csv or .h5 (without: generate, count and time only)")
      ("truth", po::value(&f.truth), "ground-truth location file: .csv or .h5")
      ("duration-ms", po::value(&f.duration), "simulated time (ms)")
      ("lors", po::value(&f.lors), "number of LoRs")
      ("seed", po::value(&f.options.seed)->default_value(f.options.seed), "random seed (same seed, same output)")
      ("truth-interval-ms", po::value(&f.truth_interval)->default_value(f.truth_interval),
       "interval of the ground-truth samples (ms)")
      ("chunk", po::value(&f.chunk)->default_value(f.chunk), "LoRs per chunk while streaming")
      ("threads", po::value(&f.threads)->default_value(f.threads),
       "threads generating LoRs (0 = all cores; the output does not depend on it)");
  visible.add(scene_opts).add(camera_opts);
  // clang-format on
  f.vm = parse_command_line(
      "simulate", "[options] [-o LORS] [--truth TRUTH]",
      "Simulates the LoRs a positron camera (two faces, or a ring with --camera ring)\n"
      "records from tracers (static, on a circle, along a trajectory; several with\n"
      "--tracer), with Gaussian detector blur,\n"
      "scattered and random LoRs and optional positron range, and writes them with an\n"
      "`origin` column (k: true LoR of tracer k, -k: scattered, 0: random) and the ground\n"
      "truth (t,x,y,z,error=0,n_used=0,tracer,vx,vy,vz). Same seed, same output.",
      visible, po::options_description(), po::positional_options_description(), args);
  if (f.chunk == 0) throw UsageError{"simulate: option '--chunk' must be at least 1"};
}

/// The camera flags that do not map one to one onto CameraOptions, and their conflicts.
void apply_camera_flags(SimulateFlags& f) {
  const po::variables_map& vm = f.vm;
  sim::SimulationOptions& options = f.options;
  sim::CameraOptions& cam = options.camera;
  if (vm.count("blur-sigma")) {
    if (!vm["blur-fwhm"].defaulted())
      throw OptionError("--blur-sigma", "give --blur-fwhm or --blur-sigma, not both");
    cam.blur_fwhm_mm = f.blur_sigma / sim::kSigmaPerFwhm;
  }
  cam.rate_model = sim::rate_model_from_string(f.rate_model.c_str(), "--rate-model");
  cam.geometry = sim::camera_geometry_from_string(f.geometry.c_str(), "--camera");
  if (cam.geometry == sim::CameraGeometry::ring)
    for (const char* flag : {"separation", "width", "height"})
      if (!vm[flag].defaulted())
        throw OptionError(std::string("--") + flag, "is a two-face option; not with --camera ring");
  if (cam.geometry == sim::CameraGeometry::faces)
    for (const char* flag : {"ring-radius", "ring-length", "ring-fov-radius"})
      if (!vm[flag].defaulted())
        throw OptionError(std::string("--") + flag, "is a ring option; give --camera ring");
  if (vm.count("duration-ms")) options.duration_ms = f.duration;
  if (vm.count("lors")) options.max_lors = f.lors;
  options.threads = static_cast<unsigned>(resolve_threads(f.threads));
}

/// The scene of --tracer or --scene and its flags; sets the duration of an unlimited run
/// of trajectories to their end.
sim::Scene build_scene(SimulateFlags& f) {
  const po::variables_map& vm = f.vm;
  sim::SimulationOptions& options = f.options;
  const Eigen::Vector3d fov_centre = options.camera.centre();
  sim::Scene scene;
  if (!f.tracer_specs.empty()) {
    if (!vm["scene"].defaulted())
      throw OptionError("--tracer", "give --scene or --tracer, not both");
    for (const auto& spec : f.tracer_specs)
      scene.tracers.push_back(sim::parse_tracer(spec, "--tracer"));
  } else if (f.scene_kind == "static") {
    sim::StaticPoint s;
    s.position = f.position.empty() ? fov_centre : sim::parse_vector3(f.position, "--position");
    scene.tracers.push_back({s, 1.0});
  } else if (f.scene_kind == "circle") {
    sim::Circle c;
    c.centre = f.centre.empty() ? fov_centre : sim::parse_vector3(f.centre, "--centre");
    c.radius_mm = f.radius;
    c.rev_per_s = f.rev_per_s;
    if (vm.count("rpm")) {
      if (!vm["rev-per-s"].defaulted())
        throw OptionError("--rpm", "give --rpm or --rev-per-s, not both");
      c.rev_per_s = vm["rpm"].as<double>() / 60.0;
    }
    c.axis = sim::parse_vector3(f.axis, "--axis");
    c.phase_rad = f.phase_deg * std::numbers::pi / 180.0;
    scene.tracers.push_back({c, 1.0});
  } else if (f.scene_kind == "trajectory") {
    if (f.trajectory.empty())
      throw OptionError("--trajectory", "the trajectory scene needs a location file");
    const LocationBatch locations = io::read_all_locations({std::filesystem::path(f.trajectory)});
    for (auto& t : sim::trajectories_from_locations(locations, "--trajectory"))
      scene.tracers.push_back({std::move(t), 1.0});
  } else {
    throw OptionError("--scene",
                      fmt::format("unknown scene '{}' (static, circle, trajectory)", f.scene_kind));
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
  return scene;
}

/// The simulator of the scene and options, option errors named by their flags (the time of
/// flight and truth options checked too, before any work).
sim::Simulator make_simulator(SimulateFlags& f, const sim::Scene& scene) {
  f.tof.seed = f.options.seed;  // same seed, same output, timing noise included
  if (f.tof.fwhm_ps != 0.0) {
    try {
      f.tof.validate();
    } catch (const OptionError& e) {
      throw OptionError("--tof-fwhm-ps", e.reason());
    }
  }
  try {
    sim::Simulator simulator(scene, f.options);
    if (!f.truth.empty()) sim::TruthOptions{f.truth_interval, 0.0}.validate();
    return simulator;
  } catch (const OptionError& e) {
    rethrow_as_flag(e, f.tracer_specs.empty());
  }
}

/// The writers' options: provenance, the face separation; bad output extensions fail here.
io::WriteOptions write_options(const SimulateFlags& f, const sim::Scene& scene) {
  const sim::CameraOptions& cam = f.options.camera;
  io::WriteOptions wopts;
  wopts.provenance.command = "peptflow simulate";
  wopts.provenance.options = describe(f.options, scene);
  if (f.tof.fwhm_ps > 0.0)
    wopts.provenance.options += fmt::format(" tof_fwhm_ps={}", f.tof.fwhm_ps);
  if (cam.geometry == sim::CameraGeometry::faces) wopts.separation_mm = cam.separation_mm;
  if (!f.output.empty()) io::output_format(f.output, wopts);  // bad extension: fail before work
  if (!f.truth.empty()) io::output_format(f.truth, wopts);
  return wopts;
}

/// What the LoR loop reports: the time of the last LoR and the wall time it took.
struct LoopResult {
  double last_t = 0.0;
  double seconds = 0.0;
};

/// Streams the LoRs (time of flight added) into the LoR file, if any, and commits it.
LoopResult run_lor_loop(const SimulateFlags& f, sim::Simulator& simulator,
                        const io::WriteOptions& wopts) {
  std::unique_ptr<io::LorWriter> writer;
  if (!f.output.empty()) writer = io::create_lor_writer(f.output, wopts);
  const auto start = std::chrono::steady_clock::now();
  LorBatch batch;
  LoopResult result;
  std::uint64_t rows_made = 0;
  while (simulator.next(batch, f.chunk)) {
    check_interrupted();
    if (f.tof.fwhm_ps > 0.0) sim::add_time_of_flight(batch, simulator.scene(), f.tof, rows_made);
    rows_made += batch.size();
    result.last_t = batch(batch.size() - 1, LorBatch::t);
    if (writer) writer->write(batch);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  check_interrupted();
  if (writer) writer->commit();
  return result;
}

/// Writes the ground truth up to the end of the run.
void write_truth(const SimulateFlags& f, const sim::Scene& scene, const io::WriteOptions& wopts,
                 double last_t) {
  const double end = f.options.duration_ms ? *f.options.duration_ms : last_t;
  sim::TruthStream stream(scene, sim::TruthOptions{f.truth_interval, end});
  auto truth_writer = io::create_location_writer(f.truth, wopts);
  LocationBatch rows;
  std::uint64_t n = 0;
  while (stream.next(rows, f.chunk)) {
    check_interrupted();
    truth_writer->write(rows);
    n += rows.size();
  }
  truth_writer->commit();
  fmt::print("wrote {} true locations to {}\n", n, f.truth);
}

}  // namespace

int run_simulate(const std::vector<std::string>& args) {
  SimulateFlags f;
  parse_simulate_flags(args, f);
  apply_camera_flags(f);
  const sim::Scene scene = build_scene(f);
  sim::Simulator simulator = make_simulator(f, scene);
  const io::WriteOptions wopts = write_options(f, scene);
  const LoopResult loop = run_lor_loop(f, simulator, wopts);

  const sim::SimulationSummary& s = simulator.summary();
  fmt::print(
      "simulated {} LoRs ({} true, {} scattered, {} random) over {:.6g} ms in {:.3f} s "
      "({:.3g} LoRs/s)\n",
      s.lors(), s.true_lors, s.scattered_lors, s.random_lors, s.time_ms, loop.seconds,
      loop.seconds > 0 ? static_cast<double>(s.lors()) / loop.seconds : 0.0);
  if (!f.output.empty()) fmt::print("wrote {} LoRs to {}\n", s.lors(), f.output);
  if (!f.truth.empty()) write_truth(f, scene, wopts, loop.last_t);
  return 0;
}

}  // namespace peptflow::cli
