// Virtual PEPT: DEM tracer paths through the simulated camera (dem/virtual_pept.hpp).
#include "peptflow/dem/virtual_pept.hpp"

#include "peptflow/core/error.hpp"
#include "peptflow/sim/simulator.hpp"

namespace peptflow::dem {
namespace {

/// The camera simulator as a LoR stream. LoR times are moved by t0_ms (the simulation
/// starts at 0, the DEM tracer's time line at t0_ms).
class SimulatedLors final : public io::LorReader {
 public:
  SimulatedLors(sim::Scene scene, sim::SimulationOptions options, double t0_ms)
      : sim_(std::move(scene), options), t0_ms_(t0_ms) {
    info_.format = io::Format::automatic;
    info_.kind = io::DataKind::lors;
    if (options.camera.geometry == sim::CameraGeometry::faces)
      info_.separation_mm = options.camera.separation_mm;
    info_.columns = {"t", "x1", "y1", "z1", "x2", "y2", "z2", sim::kOriginColumn};
  }
  const io::SourceInfo& info() const noexcept override { return info_; }
  bool next(LorBatch& out, std::size_t max_rows) override {
    if (!sim_.next(out, max_rows)) return false;
    for (std::size_t i = 0; i < out.size(); ++i) out(i, LorBatch::t) += t0_ms_;
    return true;
  }

 private:
  sim::Simulator sim_;
  double t0_ms_;
  io::SourceInfo info_;
};

}  // namespace

LocationBatch virtual_pept(std::map<std::int64_t, sim::Trajectory> paths,
                           const std::vector<std::int64_t>& ids, const VirtualPeptOptions& options,
                           const VirtualPeptStages& stages, const std::string& label,
                           const std::string& first_file) {
  const Eigen::Vector3d& offset = options.offset_mm;
  LocationBatch all;
  for (const std::int64_t id : ids) {
    auto it = paths.find(id);
    if (it == paths.end() || it->second.times_ms.size() < 2)
      throw InputError::in_file(first_file,
                                label + ": tracer id " + std::to_string(id) +
                                    " is in fewer than two dump steps (or not selected)");
    sim::Trajectory tr = std::move(it->second);
    const double t0 = tr.times_ms.front();
    const double duration = tr.times_ms.back() - t0;
    for (double& t : tr.times_ms) t -= t0;
    for (auto& p : tr.positions) p += offset;
    sim::Scene scene;
    scene.tracers.push_back(sim::Tracer{std::move(tr), 1.0});
    sim::SimulationOptions so;
    so.camera = options.camera;
    so.seed = options.seed + static_cast<std::uint64_t>(id);
    so.duration_ms = duration;
    SimulatedLors lors(std::move(scene), so, t0);
    LocationBatch locs = stages.reconstruct(lors);
    if (locs.empty())
      throw Error(label + ": virtual PEPT of tracer " + std::to_string(id) +
                  " gave no location (is it inside the camera's field of view? see "
                  "virtual_pept.offset_mm)");
    for (std::size_t i = 0; i < locs.size(); ++i) {
      locs(i, LocationBatch::x) -= offset.x();
      locs(i, LocationBatch::y) -= offset.y();
      locs(i, LocationBatch::z) -= offset.z();
    }
    LocationBatch traj = stages.track(locs);
    if (traj.empty())
      throw Error(label + ": tracking the virtual PEPT locations of tracer " + std::to_string(id) +
                  " gave no trajectory");
    // One virtual tracer = one id, whatever pieces tracking cut the path into.
    traj.add_extra("tracer");
    for (double& v : traj.find_extra("tracer")->values) v = static_cast<double>(id);
    all.append(traj);
  }
  return all;
}

}  // namespace peptflow::dem
