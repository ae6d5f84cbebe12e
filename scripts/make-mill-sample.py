#!/usr/bin/env python3
"""Generates the synthetic mill experiment in data-samples/mill/ (standard library only).

Scene (mill frame of lib/include/peptflow/grid/mill_frame.hpp: the shell turns
counter-clockwise about +Z, X > 0 where the charge rises, Y up; mm, ms):
  - mill D = 300 mm, L = 280 mm at 55 rpm; its axis (0.2, 0, 1) is tilted against the
    camera's z axis, the centre is at (300, 250, 356) mm in the camera frame and the
    rotation is 'cw' about that axis, so every part of the camera->mill transformation
    (centre, tilt, sense of rotation) is exercised;
  - two size classes (3 mm: 12 kg, 6 mm: 15 kg), three tracers each, 30 s (27.5 revolutions,
    of which the 27 whole ones, 0-29.4545 s, are analysed);
  - each tracer loops: it rides with the shell in rigid rotation (omega = Omega) on a layer
    of radius r (drawn per loop; the 6 mm beads sit further out) from the toe angle
    (about -120 deg) to the shoulder angle (about 40 deg), then cascades back to the toe
    along the straight chord (1.2 m/s on average, slowing into the toe so that the
    cascade's time-average X is zero); Z oscillates slowly along the axis;
  - samples every 4-6 ms (irregular, as a camera gives them), positions with 0.5 mm
    Gaussian noise, velocities (exact derivative + 0.02 m/s noise) in the camera frame;
  - the torque log (100 Hz) is T = P / Omega + T_empty + an 8-lifter ripple + noise,
    with P the lever-arm power of the noiseless trajectories,
    P = Omega g sum_k M_k <X>_k (<X>_k: mean over the class's tracers of their time-average
    X), integrated on a 0.1 ms grid over the whole recording. truth.json records P and its
    parts over the analysed whole revolutions (and, when the recording is not whole
    revolutions, span_s and the recording's torque_log_power_W).
Run: python3 scripts/make-mill-sample.py data-samples/mill (the scene itself: scripts/mill_scene.py)
Options change the scene for campaigns (data-samples/campaign/ is made with them): --rpm, --seconds,
--shoulder-deg (the mean shoulder angle), --seed, and --experiment, which also writes the
experiment.ini of the run (the same keys as data-samples/mill/experiment.ini).
"""
import mill_scene  # the scene shared with the other sample (scripts/mill_scene.py)

OPTS = mill_scene.arguments("synthetic mill experiment with known lever-arm power", "data-samples/mill", 20261214)
CLASSES = [
    # name, bead mm, mass kg, layer radii (mm), tracers
    ("3mm", 3.0, 12.0, (55.0, 140.0), 3),
    ("6mm", 6.0, 15.0, (80.0, 141.0), 3),
]


mill_scene.generate(mill_scene.Scene(OPTS, CLASSES, "make-mill-sample.py", "mill"))
