/* tests/capi/capi_test.c - exercises libpeptflow_c.so through peptflow.h, compiled as C.
 *
 * Usage: capi_test DATA_DIR. Exit code 0 when every check passes; each failure prints one
 * line. Checks:
 *  1. a static tracer at P = (310, 240, 290) mm seen through LoRs that pass exactly through
 *     P plus a 1 mm (sigma) blur on every endpoint coordinate: each 200-LoR sample must
 *     locate P within 1 mm per axis (the expected spread is about sigma / sqrt(f N) = 0.1 mm
 *     per axis; 1 mm leaves room for the axis along the camera's z, which is worse);
 *  2. multi-tracer on the same LoRs gives P too;
 *  3. errors: an invalid option names the option and returns PF_ERROR_OPTION, NULL
 *     arguments give PF_ERROR_ARGUMENT, a missing configuration file PF_ERROR_IO;
 *  4. power from data-samples/mill/experiment.ini: the lever-arm estimate is within 4
 *     standard errors of the exact 63.056 W of the sample's truth.json (its 27 whole
 *     revolutions), and agrees with the measurement.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "peptflow.h"

static int failures = 0;
#define CHECK(cond)                                                            \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                              \
    }                                                                          \
  } while (0)

/* Deterministic uniform numbers in [0, 1) (64-bit LCG, top 53 bits). */
static unsigned long long state = 12345u;
static double uniform(void) {
  state = state * 6364136223846793005ull + 1442695040888963407ull;
  return (double)(state >> 11) / 9007199254740992.0;
}
static double gauss(void) { /* Box-Muller */
  double u = uniform(), v = uniform();
  if (u < 1e-300) u = 1e-300;
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: capi_test DATA_DIR\n");
    return 2;
  }
  const double P[3] = {310.0, 240.0, 290.0};
  const double sigma = 1.0;
  const size_t n = 2000;
  double* lors = malloc(n * 7 * sizeof(double));
  size_t i;
  for (i = 0; i < n; ++i) {
    /* A line through P from a point on the face z = 0 to the face z = 600. */
    const double x1 = 100.0 + 400.0 * uniform(), y1 = 50.0 + 400.0 * uniform();
    const double s = 600.0 / P[2]; /* the line P + (P - A) (s - 1) reaches z = 600 */
    double* r = lors + 7 * i;
    r[0] = (double)i * 0.05;
    r[1] = x1 + sigma * gauss();
    r[2] = y1 + sigma * gauss();
    r[3] = 0.0;
    r[4] = x1 + (P[0] - x1) * s + sigma * gauss();
    r[5] = y1 + (P[1] - y1) * s + sigma * gauss();
    r[6] = 600.0;
  }

  pf_context* ctx = pf_context_new();
  CHECK(ctx != NULL);
  CHECK(strlen(pf_version()) >= 5);

  /* 1. Birmingham method. */
  pf_reconstruct_options o;
  pf_reconstruct_options_default(&o);
  CHECK(o.sample_size == 200 && o.fopt == 0.5 && o.method == PF_METHOD_BIRMINGHAM);
  pf_locations* loc = NULL;
  CHECK(pf_reconstruct(ctx, lors, n, &o, &loc) == PF_OK);
  CHECK(loc != NULL);
  if (loc) {
    const size_t rows = pf_locations_rows(loc), cols = pf_locations_columns(loc);
    const double* d = pf_locations_data(loc);
    CHECK(rows == n / 200);
    CHECK(cols == 6);
    CHECK(strcmp(pf_locations_column_name(loc, 0), "t") == 0);
    CHECK(strcmp(pf_locations_column_name(loc, 5), "n_used") == 0);
    CHECK(pf_locations_column_name(loc, 6) == NULL);
    for (i = 0; i < rows; ++i) {
      CHECK(fabs(d[i * cols + 1] - P[0]) < 1.0);
      CHECK(fabs(d[i * cols + 2] - P[1]) < 1.0);
      CHECK(fabs(d[i * cols + 3] - P[2]) < 1.0);
      CHECK(d[i * cols + 5] == 100.0); /* floor(0.5 * 200) lines used */
      /* t = mean time of the lines used, within the sample's span */
      CHECK(d[i * cols + 0] >= (double)(i * 200) * 0.05 &&
            d[i * cols + 0] <= (double)(i * 200 + 199) * 0.05);
    }
    pf_locations_free(loc);
  }

  /* 2. Multi-tracer finds the single tracer too (extra column `cluster`). */
  o.method = PF_METHOD_MULTI;
  loc = NULL;
  CHECK(pf_reconstruct(ctx, lors, n, &o, &loc) == PF_OK);
  if (loc) {
    const size_t rows = pf_locations_rows(loc), cols = pf_locations_columns(loc);
    const double* d = pf_locations_data(loc);
    CHECK(rows >= n / 200 - 1);
    CHECK(cols == 7 && strcmp(pf_locations_column_name(loc, 6), "cluster") == 0);
    for (i = 0; i < rows; ++i) {
      CHECK(fabs(d[i * cols + 1] - P[0]) < 1.0);
      CHECK(fabs(d[i * cols + 3] - P[2]) < 1.0);
    }
    pf_locations_free(loc);
  }

  /* 2b. Time of flight: tof_dt = t2 - t1 places each line's point (core/tof.hpp); exact times
   * of P on the recorded line pull the fit towards P along the lines (mostly z). 0 ps ignores
   * the times: the same rows as pf_reconstruct. */
  {
    const double c_mm_per_ms = 299792458.0;
    double* tof = malloc(n * sizeof(double));
    double rms_plain = 0.0, rms_tof = 0.0;
    pf_locations *plain = NULL, *zero = NULL, *timed = NULL;
    for (i = 0; i < n; ++i) {
      const double* r = lors + 7 * i;
      double d[3], ap[3], len = 0.0, s1 = 0.0;
      int k;
      for (k = 0; k < 3; ++k) d[k] = r[4 + k] - r[1 + k], ap[k] = P[k] - r[1 + k];
      for (k = 0; k < 3; ++k) len += d[k] * d[k];
      len = sqrt(len);
      for (k = 0; k < 3; ++k) s1 += ap[k] * d[k] / len; /* P projected on the line */
      tof[i] = (len - 2.0 * s1) / c_mm_per_ms;
    }
    o.method = PF_METHOD_BIRMINGHAM;
    CHECK(pf_reconstruct(ctx, lors, n, &o, &plain) == PF_OK);
    CHECK(pf_reconstruct_tof(ctx, lors, tof, n, 0.0, &o, &zero) == PF_OK);
    CHECK(pf_reconstruct_tof(ctx, lors, tof, n, 10.0, &o, &timed) == PF_OK);
    if (plain && zero && timed) {
      const size_t rows = pf_locations_rows(plain);
      CHECK(pf_locations_rows(zero) == rows && pf_locations_rows(timed) == rows);
      CHECK(memcmp(pf_locations_data(plain), pf_locations_data(zero), rows * 6 * sizeof(double)) ==
            0);
      for (i = 0; i < rows; ++i) {
        const double zp = pf_locations_data(plain)[i * 6 + 3] - P[2];
        const double zt = pf_locations_data(timed)[i * 6 + 3] - P[2];
        rms_plain += zp * zp, rms_tof += zt * zt;
      }
      /* Lines through P blurred by 1 mm pin z to about 0.14 mm a sample; exact times of 10 ps
       * FWHM weigh each line's ToF point with sigma 0.64 mm (c * 4.2 ps / 2) against that blur:
       * z must be at least twice as good (0.018 mm seen). */
      CHECK(sqrt(rms_tof) < 0.5 * sqrt(rms_plain));
      CHECK(sqrt(rms_plain / (double)rows) < 0.5);
    }
    pf_locations_free(plain), pf_locations_free(zero), pf_locations_free(timed);
    timed = (pf_locations*)&o;
    CHECK(pf_reconstruct_tof(ctx, lors, NULL, n, 10.0, &o, &timed) == PF_ERROR_ARGUMENT);
    CHECK(timed == NULL && strstr(pf_last_error(ctx), "tof_dt") != NULL);
    CHECK(pf_reconstruct_tof(ctx, lors, tof, n, -5.0, &o, &timed) == PF_ERROR_OPTION);
    CHECK(strstr(pf_last_error(ctx), "tof_fwhm_ps") != NULL);
    /* without the times too: the bad FWHM is the error the caller must hear of */
    CHECK(pf_reconstruct_tof(ctx, lors, NULL, n, -5.0, &o, &timed) == PF_ERROR_OPTION);
    CHECK(timed == NULL && strstr(pf_last_error(ctx), "tof_fwhm_ps") != NULL);
    free(tof);
  }

  /* 3. Errors never escape as exceptions: codes and messages. */
  o.method = PF_METHOD_BIRMINGHAM;
  o.sample_size = 1;
  loc = (pf_locations*)&o; /* must be reset to NULL on failure */
  CHECK(pf_reconstruct(ctx, lors, n, &o, &loc) == PF_ERROR_OPTION);
  CHECK(loc == NULL);
  CHECK(strstr(pf_last_error(ctx), "sample_size") != NULL);
  o.sample_size = 200;
  o.method = 7;
  CHECK(pf_reconstruct(ctx, lors, n, &o, &loc) == PF_ERROR_OPTION);
  CHECK(strstr(pf_last_error(ctx), "method") != NULL);
  CHECK(pf_reconstruct(NULL, lors, n, NULL, &loc) == PF_ERROR_ARGUMENT);
  CHECK(pf_reconstruct(ctx, NULL, n, NULL, &loc) == PF_ERROR_ARGUMENT);
  CHECK(pf_reconstruct(ctx, lors, n, NULL, NULL) == PF_ERROR_ARGUMENT);
  pf_power_summary s;
  CHECK(pf_power(ctx, "/nonexistent/experiment.ini", NULL, &s) == PF_ERROR_IO);
  CHECK(strstr(pf_last_error(ctx), "/nonexistent/experiment.ini") != NULL);
  /* A success clears the message. */
  CHECK(pf_reconstruct(ctx, lors, n, NULL, &loc) == PF_OK);
  CHECK(strcmp(pf_last_error(ctx), "") == 0);
  pf_locations_free(loc);
  pf_locations_free(NULL);

  /* 4. Power from the sample experiment. */
  char path[4096];
  snprintf(path, sizeof path, "%s/mill/experiment.ini", argv[1]);
  memset(&s, 0, sizeof s);
  const pf_status st = pf_power(ctx, path, NULL, &s);
  if (st != PF_OK) fprintf(stderr, "pf_power: %s\n", pf_last_error(ctx));
  CHECK(st == PF_OK);
  CHECK(strcmp(pf_estimator_name(3), "lever_arm") == 0);
  CHECK(pf_estimator_name(PF_ESTIMATORS) == NULL);
  CHECK(s.computed[3] == 1);
  CHECK(s.estimator_stderr_w[3] > 0.0);
  CHECK(fabs(s.estimator_w[3] - 63.05568182347823) < 4.0 * s.estimator_stderr_w[3]);
  CHECK(s.agrees[3] == 1);
  CHECK(fabs(s.speed_rpm - 55.0) < 1e-9);
  CHECK(s.measured_w > 0.0 && s.measured_stderr_w > 0.0);
  CHECK(s.has_velocity == 1);

  pf_context_free(ctx);
  free(lors);
  if (failures)
    fprintf(stderr, "%d check(s) failed\n", failures);
  else
    printf("capi_test: all checks passed\n");
  return failures ? 1 : 0;
}
