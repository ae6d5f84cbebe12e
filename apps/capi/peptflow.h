/* peptflow.h - the C interface of peptflow (libpeptflow_c.so), for C, MATLAB (loadlibrary),
 * Python ctypes and any language with a C foreign-function interface.
 *
 * Plain C99. No C++ exception ever crosses this interface: every function that can fail
 * returns a pf_status, and the message of the last failure is kept in the pf_context the
 * call was given (one context per thread, or one per caller with its own locking): the same
 * one-line message the peptflow CLI prints, e.g. "option 'sample_size': must be >= 2".
 *
 * Ownership (who frees what):
 *   - pf_context_new() -> the caller frees it with pf_context_free().
 *   - pf_reconstruct() -> *out is a new pf_locations the caller frees with
 *     pf_locations_free(); pf_locations_data() points into it (valid until it is freed).
 *   - pf_last_error() returns a string owned by the context, valid until the next call
 *     with that context or pf_context_free().
 *   - Input arrays are only read, during the call; the library keeps no pointer to them.
 *   - pf_version() and pf_estimator_name() return static strings (never freed).
 *
 * Units: LoRs t, x1, y1, z1, x2, y2, z2 in ms and mm (camera frame); locations t, x, y, z,
 * error, n_used (ms, mm, mm, count); powers in W, speeds in rpm.
 *
 * Threads: functions are reentrant; a context or a pf_locations is used by one thread at a
 * time. The reconstruction runs its own worker threads (pf_reconstruct_options.threads).
 */
#ifndef PEPTFLOW_C_H
#define PEPTFLOW_C_H

#include <stddef.h>

#if defined(_WIN32)
#define PF_API __declspec(dllexport)
#else
#define PF_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/** Result of every fallible call. */
typedef enum pf_status {
  PF_OK = 0,
  PF_ERROR_INPUT = 1,    /**< bad content in an input file (file and line/byte named) */
  PF_ERROR_IO = 2,       /**< the operating system refused a file operation */
  PF_ERROR_OPTION = 3,   /**< an option has a value that cannot be used (option named) */
  PF_ERROR_ARGUMENT = 4, /**< a null pointer or an impossible argument to this interface */
  PF_ERROR_MEMORY = 5,   /**< out of memory */
  PF_ERROR_OTHER = 6     /**< any other failure of the library */
} pf_status;

/** Holds the last error message of the calls made with it. Opaque. */
typedef struct pf_context pf_context;
/** A table of tracer locations owned by the library. Opaque. */
typedef struct pf_locations pf_locations;

/** A new context; NULL if out of memory. Free with pf_context_free. */
PF_API pf_context* pf_context_new(void);
/** Frees a context (NULL is allowed). */
PF_API void pf_context_free(pf_context* context);
/** The message of the last failed call with `context` ("" after a success or for NULL). */
PF_API const char* pf_last_error(const pf_context* context);
/** The library version, e.g. "0.1.0". */
PF_API const char* pf_version(void);

/** Reconstruction methods. */
enum { PF_METHOD_BIRMINGHAM = 0, PF_METHOD_ROBUST = 1, PF_METHOD_MULTI = 2 };

/** Options of pf_reconstruct; fill with pf_reconstruct_options_default first. */
typedef struct pf_reconstruct_options {
  int method;         /**< PF_METHOD_*; default PF_METHOD_BIRMINGHAM */
  size_t sample_size; /**< LoRs per sample; default 200 */
  size_t overlap;     /**< LoRs shared by consecutive samples; default 0 */
  double fopt;        /**< Birmingham/robust: fraction of lines kept; default 0.5 */
  size_t tracers;     /**< multi: largest number of tracers per sample, 0 = as found */
  size_t threads;     /**< worker threads, 0 = all cores; default 0 */
} pf_reconstruct_options;

/** Sets the documented defaults (the library's ReconstructOptions; each field is the option of
 *  that name of `peptflow reconstruct`, checked as there). */
PF_API void pf_reconstruct_options_default(pf_reconstruct_options* options);

/** Reconstructs tracer locations from `n` LoRs stored row-major at `lors` (7 doubles per
 *  row: t, x1, y1, z1, x2, y2, z2; times non-decreasing), read in place. On PF_OK, *out is
 *  a new table (free with pf_locations_free); on failure *out is NULL. `options` NULL means
 *  the defaults. */
PF_API pf_status pf_reconstruct(pf_context* context, const double* lors, size_t n,
                                const pf_reconstruct_options* options, pf_locations** out);

/** The same with time of flight (Birmingham and robust; multi ignores the times):
 *  `tof_dt[i]` is t2 - t1 (ms) of LoR i (n values, read in place) and `tof_fwhm_ps` > 0 the
 *  camera's coincidence timing resolution (FWHM, ps), as `peptflow reconstruct
 *  --tof-fwhm-ps`; tof_fwhm_ps = 0 ignores tof_dt and gives pf_reconstruct's locations. */
PF_API pf_status pf_reconstruct_tof(pf_context* context, const double* lors, const double* tof_dt,
                                    size_t n, double tof_fwhm_ps,
                                    const pf_reconstruct_options* options, pf_locations** out);

/** Rows of the table. */
PF_API size_t pf_locations_rows(const pf_locations* locations);
/** Columns of the table: 6 (t, x, y, z, error, n_used) plus extras (multi: cluster). */
PF_API size_t pf_locations_columns(const pf_locations* locations);
/** Name of column `k` (NULL if out of range); owned by the table. */
PF_API const char* pf_locations_column_name(const pf_locations* locations, size_t k);
/** The values, row-major: element (i, k) at [i * columns + k]; owned by the table. */
PF_API const double* pf_locations_data(const pf_locations* locations);
/** Frees a table (NULL is allowed). */
PF_API void pf_locations_free(pf_locations* locations);

/** Number of power estimators (5): cellwise_all, cellwise_rising, cellwise_en_masse,
 *  lever_arm, energy. */
#define PF_ESTIMATORS 5
/** Name of estimator `k` ("cellwise_all", ...), NULL if k >= PF_ESTIMATORS. */
PF_API const char* pf_estimator_name(size_t k);

/** The outcome of pf_power. */
typedef struct pf_power_summary {
  double measured_w;                        /**< net power from the torque log (W) */
  double measured_stderr_w;                 /**< its block standard error (W) */
  double speed_rpm;                         /**< mill speed used by the estimators */
  int has_velocity;                         /**< 0: only lever_arm was computed */
  double estimator_w[PF_ESTIMATORS];        /**< net power per estimator (W) */
  double estimator_stderr_w[PF_ESTIMATORS]; /**< their standard errors (W) */
  int computed[PF_ESTIMATORS];              /**< 1 if the estimator was computed */
  int agrees[PF_ESTIMATORS];                /**< 1 if within 2 combined standard errors of
                                                 the measurement */
} pf_power_summary;

/** Runs the whole power chain of the experiment file `config_path` (as `peptflow power`).
 *  If `report_dir` is not NULL, also writes summary.json, report.html, estimators.csv and
 *  cells.csv there (atomically). Fills *summary on PF_OK. */
PF_API pf_status pf_power(pf_context* context, const char* config_path, const char* report_dir,
                          pf_power_summary* summary);

#ifdef __cplusplus
}
#endif

#endif /* PEPTFLOW_C_H */
