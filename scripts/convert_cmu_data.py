#!/usr/bin/env python3
"""Converts the CMU K10-mini smooth-wheel trials (data/cmu_smooth_wheel/) into roverlab's
measured-data CSV format (docs/file-formats.md "Measured data"), one row per trial.

Sign conventions: CMU's F_longitudinal_N is + forward thrust, i.e. drawbar pull (kept).
CMU's F_lateral_N is positive at positive slip angle; roverlab's lateral_force_N is the soil
force along the axle, which opposes the lateral velocity (negative for beta > 0), so the file
stores -F_lateral_N. Sinkage mm -> m. The vertical load is each trial's own F_normal_N.
Usage: convert_cmu_data.py  (writes data/cmu_smooth_wheel/cmu_smooth_trials_measured.csv)
"""
import csv
import pathlib

here = pathlib.Path(__file__).resolve().parent.parent / "data" / "cmu_smooth_wheel"
source = here / "cmu_k10mini_smooth_wheel_slip_angle_trials.csv"
target = here / "cmu_smooth_trials_measured.csv"

with source.open(newline="") as f_in, target.open("w", newline="") as f_out:
    reader = csv.DictReader(f_in)
    writer = csv.writer(f_out, lineterminator="\n")
    writer.writerow(["slip", "slip_angle_deg", "vertical_load_N", "drawbar_pull_N",
                     "lateral_force_N", "sinkage_m", "trial", "velocity_m_s", "wheel"])
    for row in reader:
        writer.writerow([
            row["slip_ratio"],
            row["slip_angle_deg_nominal"],
            row["F_normal_N"],
            row["F_longitudinal_N"],
            repr(-float(row["F_lateral_N"])),
            repr(float(row["sinkage_mm"]) / 1000.0),
            row["trial"],
            repr(float(row["carriage_speed_mm_s"]) / 1000.0),
            "k10mini_smooth",
        ])
print(f"wrote {target}")
