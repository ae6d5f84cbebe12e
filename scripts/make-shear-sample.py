#!/usr/bin/env python3
"""Generates data-samples/mill-shear/: a synthetic mill experiment that favours no estimator.

The bundled data-samples/mill/ scene turns its rising charge rigidly at Omega and slows its
cascade into the toe so that the cascade carries no net gravity torque: by construction the
seed paper's rising-cell sum then equals the lever arm. This scene does neither:
  - shear across the rising layer: a tracer on a layer of radius r rides from the toe
    (about -120 deg) to the shoulder (about 40 deg) at omega(r) = Omega (0.3 + 0.6 (r - 50)/90)
    (0.3 Omega at r = 50 mm, 0.9 Omega at the shell, as in the DEM charge of docs/dem.md);
  - a cascade that carries torque: back along the chord at a uniform 1.2 m/s, so the
    cascade's time-average X is (X_shoulder + X_toe)/2 > 0.
Everything else (mill, camera transformation, classes, sampling, noise, torque-log form) is
as in scripts/make-mill-sample.py. The torque log is made from the angular-momentum balance of
the noiseless paths: in steady state the shell supplies the charge's mean gravity torque,
P = Omega g sum_k M_k <X>_k, whatever the velocities. truth.json records that power and, for
the estimators that measure something else, the rate at which the rising charge gains
potential energy, g sum_k M_k <max(Vy, 0)>_k (what cellwise_rising and the potential part of
the energy route measure), per class and in total.
Run: python3 scripts/make-shear-sample.py data-samples/mill-shear
"""
import mill_scene  # the scene shared with the other sample (scripts/mill_scene.py)

OPTS = mill_scene.arguments("synthetic mill experiment that favours no estimator (shear, a cascade with torque)", "data-samples/mill-shear", 20261222)
CLASSES = [
    # name, bead mm, mass kg, layer radii (mm), tracers
    ("3mm", 3.0, 12.0, (50.0, 140.0), 3),
    ("6mm", 6.0, 15.0, (70.0, 140.0), 3),
]


def shear(r):
    """omega / Omega of the rising layer at radius r (mm): 0.3 at 50 mm, 0.9 at 140 mm."""
    return 0.3 + 0.6 * (r - 50.0) / 90.0


mill_scene.generate(mill_scene.Scene(OPTS, CLASSES, "make-shear-sample.py", "mill-shear",
                                     shear=shear, torque_free_cascade=False, energy_truth=True))
