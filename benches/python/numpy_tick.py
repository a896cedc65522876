#!/usr/bin/env python3
"""Per-tick cost of the arm26 rigid-tendon model in plain Python/numpy: the peer-speed row of
BENCHMARKS.md next to OpenSim 4.6 and the Rust ElbowModel.

The tick is the same computation as nms-core's `ElbowModel::tick` with `Tendon::Rigid`
(spec: shared/spec/arm26-model.md): geometry from the uniform cubic B-splines of
crates/nms-core/data/arm26_geometry.toml (moment arm r = -dl_mt/dtheta), the Thelen/OpenSim curves
(active and passive force-length, force-velocity with v_max scaled by 0.25 + 0.75 a and
linear continuation past 0.95 Flen), constant fibre width, rigid tendon l_t = l_ts, fibre
velocity by backward difference over the 1 ms tick. Vectorised over the six muscles, as one
would write it in numpy.

Inputs: angles and activations of OpenSim's paper_flexion.csv (2001 ticks); it also prints
the Pearson r of the net moment against OpenSim's, which checks that this is the model and
not just something of the same cost (the spec expects 0.98..0.998 for a rigid tendon).

    python3 benches/python/numpy_tick.py [--reference-dir ../shared/reference/opensim] [--reps 7]
"""

import argparse
import json
import pathlib
import sys
import time
import tomllib

import numpy as np

MUSCLES = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"]
DT_S = 1e-3
REPO = pathlib.Path(__file__).resolve().parents[2]


def load_geometry(path):
    with open(path, "rb") as f:
        g = tomllib.load(f)
    coefficients = np.array([g["muscles"][m] for m in MUSCLES])
    intervals = int(g["intervals"])
    if coefficients.shape[1] != intervals + 3:
        sys.exit(f"{path}: each muscle needs intervals + 3 = {intervals + 3} coefficients")
    return float(g["angle_start_rad"]), float(g["knot_step_rad"]), intervals, coefficients


def load_params(path):
    with open(path) as f:
        muscles = json.load(f)["muscles"]
    p = {key: np.array([muscles[m][key] for m in MUSCLES], dtype=float) for key in [
        "max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
        "pennation_angle_at_optimal", "max_contraction_velocity", "FmaxMuscleStrain",
        "KshapeActive", "KshapePassive", "Af", "Flen", "fv_linear_extrap_threshold"]}
    return p


class RigidArm26:
    """State and constants of the six-muscle rigid-tendon model."""

    def __init__(self, geometry, p):
        self.start, self.step, self.intervals, self.coefficients = geometry
        self.f0 = p["max_isometric_force"]
        self.l_opt = p["optimal_fiber_length"]
        self.l_ts = p["tendon_slack_length"]
        self.width = self.l_opt * np.sin(p["pennation_angle_at_optimal"])
        self.v_max = p["max_contraction_velocity"] * self.l_opt
        self.k_active = p["KshapeActive"]
        self.k_passive = p["KshapePassive"]
        self.strain = p["FmaxMuscleStrain"]
        self.af = p["Af"]
        self.flen = p["Flen"]
        self.c = self.af * (self.flen - 1) / (2 + 2 * self.af)
        f_ext = p["fv_linear_extrap_threshold"] * self.flen
        self.v_ext = self.c * (f_ext - 1) / (self.flen - f_ext)
        self.f_ext = f_ext
        self.slope_ext = self.c * (self.flen - 1) / (self.v_ext + self.c) ** 2
        self.slope_short = self.af / (1 + self.af)
        self.previous_fiber = None

    def geometry(self, angle_rad):
        """(l_mt, r) of the six muscles: uniform cubic B-spline, linear outside the range."""
        u = (angle_rad - self.start) / self.step
        overshoot = 0.0
        if u < 0:
            overshoot, u = angle_rad - self.start, 0.0
        elif u > self.intervals:
            overshoot, u = angle_rad - (self.start + self.step * self.intervals), float(self.intervals)
        first = min(int(u), self.intervals - 1)
        t = u - first
        s = 1 - t
        value_w = np.array([s ** 3, 3 * t ** 3 - 6 * t ** 2 + 4, -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1, t ** 3]) / 6
        slope_w = np.array([-0.5 * s * s, 1.5 * t * t - 2 * t, -1.5 * t * t + t + 0.5, 0.5 * t * t]) / self.step
        c = self.coefficients[:, first:first + 4]
        slope = c @ slope_w
        return c @ value_w + slope * overshoot, -slope

    def force_velocity(self, v_n):
        shortening = (1 + v_n) / (1 - v_n / self.af)
        lengthening = (self.flen * v_n + self.c) / (v_n + self.c)
        extrapolated = self.f_ext + self.slope_ext * (v_n - self.v_ext)
        below = (v_n + 1) * self.slope_short
        return np.where(v_n < -1, below,
                        np.where(v_n <= 0, shortening,
                                 np.where(v_n > self.v_ext, extrapolated, lengthening)))

    def tick(self, angle_rad, activation):
        """Net elbow torque (N·m, flexion positive) for one 1 ms tick."""
        l_mt, moment_arm = self.geometry(angle_rad)
        a = np.clip(activation, 0.0, 1.0)
        along = l_mt - self.l_ts
        fiber = np.hypot(along, self.width)
        cos_phi = np.abs(along) / fiber
        velocity = np.zeros(6) if self.previous_fiber is None else (fiber - self.previous_fiber) / DT_S
        self.previous_fiber = fiber
        norm_length = fiber / self.l_opt
        f_active = np.exp(-(norm_length - 1) ** 2 / self.k_active)
        f_passive = np.where(norm_length > 1,
                             (np.exp(self.k_passive * (norm_length - 1) / self.strain) - 1)
                             / (np.exp(self.k_passive) - 1), 0.0)
        f_v = self.force_velocity(velocity / ((0.25 + 0.75 * a) * self.v_max))
        force = (a * f_active * f_v + f_passive) * self.f0 * cos_phi
        return float(moment_arm @ force)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference-dir", type=pathlib.Path,
                        default=REPO.parent / "shared" / "reference" / "opensim")
    parser.add_argument("--geometry", type=pathlib.Path, default=REPO / "crates" / "nms-core" / "data" / "arm26_geometry.toml")
    parser.add_argument("--reps", type=int, default=7)
    args = parser.parse_args()

    params_path = args.reference_dir / "arm26_params.json"
    flexion_path = args.reference_dir / "paper_flexion.csv"
    for path in (params_path, flexion_path, args.geometry):
        if not path.exists():
            sys.exit(f"SKIPPED: {path} not found")
    geometry = load_geometry(args.geometry)
    params = load_params(params_path)
    with open(flexion_path) as f:
        header = f.readline().strip().split(",")
    table = np.loadtxt(flexion_path, delimiter=",", skiprows=1)
    col = {name: k for k, name in enumerate(header)}
    angles = np.radians(table[:, col["elbow_angle_deg"]])
    activations = table[:, [col[f"{m}_activation"] for m in MUSCLES]]
    opensim_net = table[:, col["net_elbow_muscle_moment_Nm"]]

    # Correctness first: one pass against OpenSim's net moment.
    model = RigidArm26(geometry, params)
    net = np.array([model.tick(angles[k], activations[k]) for k in range(len(angles))])
    pearson_r = float(np.corrcoef(net, opensim_net)[0, 1])
    max_abs_diff = float(np.max(np.abs(net - opensim_net)))

    # Timing: each tick timed on its own; the pass median is the headline.
    per_tick_ns = []
    pass_us = []
    rows = [(float(angles[k]), activations[k].copy()) for k in range(len(angles))]
    for _ in range(args.reps):
        model = RigidArm26(geometry, params)
        start = time.perf_counter_ns()
        for angle, a in rows:
            t0 = time.perf_counter_ns()
            model.tick(angle, a)
            per_tick_ns.append(time.perf_counter_ns() - t0)
        pass_us.append((time.perf_counter_ns() - start) / 1e3 / len(rows))
    per_tick = np.array(per_tick_ns) / 1e3
    result = {
        "model": "arm26 rigid tendon, numpy, 6 muscles",
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "ticks_per_pass": len(rows),
        "reps": args.reps,
        "us_per_tick_pass_median": float(np.median(pass_us)),
        "us_per_tick_pass_min": float(np.min(pass_us)),
        "us_per_tick_p50": float(np.percentile(per_tick, 50)),
        "us_per_tick_p99": float(np.percentile(per_tick, 99)),
        "us_per_tick_max": float(np.max(per_tick)),
        "net_moment_pearson_r_vs_opensim": pearson_r,
        "net_moment_max_abs_diff_nm": max_abs_diff,
    }
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
