// The C interface (peptflow.h): catches every exception at the boundary and turns it into a
// pf_status plus the message kept in the caller's pf_context.
#include <exception>
#include <memory>
#include <new>
#include <span>
#include <string>
#include <vector>

#include "peptflow.h"
#include "peptflow/config/experiment.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/options.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "peptflow/report/html.hpp"

struct pf_context {
  std::string last_error;
};

struct pf_locations {
  std::vector<double> values;  // row-major, rows x names.size()
  std::vector<std::string> names;
  std::size_t rows = 0;
};

namespace {

/// Runs `f`, mapping exceptions to a status and the context's message.
template <class F>
pf_status guarded(pf_context* context, F&& f) noexcept {
  if (context == nullptr) return PF_ERROR_ARGUMENT;
  try {
    context->last_error.clear();
    return f();
  } catch (const peptflow::InputError& e) {
    context->last_error = e.what();
    return PF_ERROR_INPUT;
  } catch (const peptflow::IoError& e) {
    context->last_error = e.what();
    return PF_ERROR_IO;
  } catch (const peptflow::OptionError& e) {
    context->last_error = e.what();
    return PF_ERROR_OPTION;
  } catch (const std::bad_alloc&) {
    context->last_error = "out of memory";
    return PF_ERROR_MEMORY;
  } catch (const std::exception& e) {
    context->last_error = e.what();
    return PF_ERROR_OTHER;
  } catch (...) {
    context->last_error = "unknown error";
    return PF_ERROR_OTHER;
  }
}

pf_status argument_error(pf_context* context, const char* what) {
  context->last_error = what;
  return PF_ERROR_ARGUMENT;
}

/// The library's options from the C struct, each field set through the reconstruction
/// table under its own name (the table's check and message).
peptflow::reconstruct::ReconstructOptions reconstruct_options(const pf_reconstruct_options& c,
                                                              double tof_fwhm_ps) {
  using peptflow::reconstruct::ReconstructMethod;
  if (c.method != PF_METHOD_BIRMINGHAM && c.method != PF_METHOD_ROBUST &&
      c.method != PF_METHOD_MULTI)
    throw peptflow::OptionError("method",
                                "must be PF_METHOD_BIRMINGHAM (0), PF_METHOD_ROBUST (1) "
                                "or PF_METHOD_MULTI (2), got " +
                                    std::to_string(c.method));
  const auto& table = peptflow::reconstruct::reconstruct_option_table();
  peptflow::reconstruct::ReconstructOptions o;
  o.method = c.method == PF_METHOD_MULTI    ? ReconstructMethod::multi
             : c.method == PF_METHOD_ROBUST ? ReconstructMethod::robust
                                            : ReconstructMethod::birmingham;
  table.set(o, "sample_size", std::to_string(c.sample_size));
  table.set(o, "overlap", std::to_string(c.overlap));
  table.set(o, "fopt", peptflow::options::format_real(c.fopt));
  table.set(o, "tracers", std::to_string(c.tracers));
  table.set(o, "threads", std::to_string(c.threads));
  table.set(o, "tof_fwhm_ps", peptflow::options::format_real(tof_fwhm_ps));
  o.validate();
  return o;
}

}  // namespace

extern "C" {

pf_context* pf_context_new(void) { return new (std::nothrow) pf_context(); }

void pf_context_free(pf_context* context) { delete context; }

const char* pf_last_error(const pf_context* context) {
  return context ? context->last_error.c_str() : "";
}

const char* pf_version(void) {
  static const std::string v(peptflow::version());
  return v.c_str();
}

void pf_reconstruct_options_default(pf_reconstruct_options* options) {
  if (!options) return;
  const peptflow::reconstruct::ReconstructOptions d;
  options->method = PF_METHOD_BIRMINGHAM;
  options->sample_size = d.sample_size;
  options->overlap = d.overlap;
  options->fopt = d.birmingham.fopt;
  options->tracers = d.multi.tracers;
  options->threads = d.threads;
}

pf_status pf_reconstruct(pf_context* context, const double* lors, size_t n,
                         const pf_reconstruct_options* options, pf_locations** out) {
  return pf_reconstruct_tof(context, lors, nullptr, n, 0.0, options, out);
}

pf_status pf_reconstruct_tof(pf_context* context, const double* lors, const double* tof_dt,
                             size_t n, double tof_fwhm_ps, const pf_reconstruct_options* options,
                             pf_locations** out) {
  if (out) *out = nullptr;
  return guarded(context, [&]() -> pf_status {
    if (out == nullptr) return argument_error(context, "pf_reconstruct: out is NULL");
    if (lors == nullptr && n > 0) return argument_error(context, "pf_reconstruct: lors is NULL");
    // A negative or non-finite FWHM is an option error whatever tof_dt is (the options'
    // validation says so); only a real timing resolution needs the times.
    if (tof_fwhm_ps > 0.0 && tof_dt == nullptr && n > 0)
      return argument_error(context, "pf_reconstruct_tof: tof_dt is NULL");
    pf_reconstruct_options o;
    pf_reconstruct_options_default(&o);
    if (options) o = *options;
    const peptflow::LorView view(lors, n);
    const std::span<const double> times(tof_dt, tof_dt ? n : 0);
    peptflow::LocationBatch batch =
        peptflow::reconstruct::reconstruct(view, times, reconstruct_options(o, tof_fwhm_ps));
    auto table = std::make_unique<pf_locations>();
    for (auto name : peptflow::LocationBatch::column_names) table->names.emplace_back(name);
    for (const auto& e : batch.extras()) table->names.push_back(e.name);
    const std::size_t cols = table->names.size(), rows = batch.size();
    table->rows = rows;
    if (batch.extras().empty()) {
      table->values = std::move(batch.storage());  // same layout: no copy
    } else {
      table->values.resize(rows * cols);
      for (std::size_t i = 0; i < rows; ++i) {
        for (std::size_t c = 0; c < 6; ++c) table->values[i * cols + c] = batch(i, c);
        for (std::size_t k = 0; k < batch.extras().size(); ++k)
          table->values[i * cols + 6 + k] = batch.extras()[k].values[i];
      }
    }
    *out = table.release();
    return PF_OK;
  });
}

size_t pf_locations_rows(const pf_locations* t) { return t ? t->rows : 0; }
size_t pf_locations_columns(const pf_locations* t) { return t ? t->names.size() : 0; }
const char* pf_locations_column_name(const pf_locations* t, size_t k) {
  return t && k < t->names.size() ? t->names[k].c_str() : nullptr;
}
const double* pf_locations_data(const pf_locations* t) { return t ? t->values.data() : nullptr; }
void pf_locations_free(pf_locations* t) { delete t; }

const char* pf_estimator_name(size_t k) {
  static const char* const names[PF_ESTIMATORS] = {"cellwise_all", "cellwise_rising",
                                                   "cellwise_en_masse", "lever_arm", "energy"};
  return k < PF_ESTIMATORS ? names[k] : nullptr;
}

pf_status pf_power(pf_context* context, const char* config_path, const char* report_dir,
                   pf_power_summary* summary) {
  return guarded(context, [&]() -> pf_status {
    if (config_path == nullptr) return argument_error(context, "pf_power: config_path is NULL");
    if (summary == nullptr) return argument_error(context, "pf_power: summary is NULL");
    namespace pw = peptflow::power;
    const auto cfg = peptflow::config::load_experiment(config_path);
    const peptflow::pipeline::ExperimentResult r = peptflow::pipeline::run_experiment(cfg);
    if (report_dir) peptflow::report::write_power_outputs(r, report_dir);
    pf_power_summary s{};
    s.measured_w = r.measured.net_power_w;
    s.measured_stderr_w = r.measured.stderr_w;
    s.speed_rpm = r.speed_rpm;
    s.has_velocity = r.power.has_velocity ? 1 : 0;
    static_assert(pw::kEstimators.size() == PF_ESTIMATORS);
    for (std::size_t k = 0; k < PF_ESTIMATORS; ++k) {
      const pw::Estimator e = pw::kEstimators[k];
      s.computed[k] = (r.power.has_velocity || e == pw::Estimator::lever_arm) ? 1 : 0;
      s.estimator_w[k] = s.computed[k] ? r.power[e].value_w : 0.0;
      s.estimator_stderr_w[k] = s.computed[k] ? r.power[e].stderr_w : 0.0;
      s.agrees[k] = s.computed[k] && r.agrees[k] ? 1 : 0;
    }
    *summary = s;
    return PF_OK;
  });
}

}  // extern "C"
