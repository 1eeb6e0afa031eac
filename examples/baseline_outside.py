#!/usr/bin/env python3
"""Raven's LQR baseline re-implemented outside Raven, from its design as raven.Env gives it.

    PYTHONPATH=build/worlds/python /usr/bin/python3 examples/baseline_outside.py [WORLD.yaml]

The law reads K_x, the predictor's matrices and the trim through ``env.design(0)`` and the loop's start
through ``env.loop_state(0)``, and flies vehicle 0 at ``collective_and_torques``; the built-in baseline
flies the same world through an Env at ``builtin``. Prints the largest differences of position [m] and
attitude [rad] over the run (tests/worlds/test_python.py, Python.Env, holds them within 1e-6).
"""

import math
import os
import sys

import numpy as np

import raven


def baseline(env):
    """Raven's baseline re-implemented from its design as read through the API (K_x, the predictor's
    matrices, the trim), flown at collective_and_torques: a closure obs -> U."""
    d, s0 = env.design(0), env.loop_state(0)
    K, Phi_p, G_u, G_r = d["K_x"], d["Phi_p"], d["G_u"], d["G_r"]
    Phi, Gam, Gam_r = d["Phi"], d["Gam"], d["Gam_r"]
    p, n_w, dT = d["p"], d["n_w"], d["dT"]
    mg, c = d["mass_kg"] * d["g_mps2"], d["drag_torque_ratio_m"]
    st = {"int_xy": s0["int_xy_W"].copy(), "int_zpsi": s0["x"][14:16].copy(), "w": s0["w_hat"].copy(),
          "u_buf": s0["u_buf"].copy(), "k": int(s0["k"]), "trim": np.zeros(2), "sum": np.zeros(2), "n": 0,
          "t": 0.0}

    def control(o):
        t = st["t"]
        st["t"] = t + dT
        pos, vel, rpy, w_B, cmd, cmd_v = o[0:3], o[3:6], o[6:9], o[9:12], o[12:16], o[16:18]
        calibrating = d["calibration_s"] > 0 and t < d["calibration_s"] - 1e-9
        if calibrating:
            st["sum"] += rpy[:2]
            st["n"] += 1
        elif d["calibration_s"] > 0 and st["n"] > 0:
            st["trim"], st["n"] = st["sum"] / st["n"], 0
        cy, sy = math.cos(rpy[2]), math.sin(rpy[2])
        RT = np.array([[cy, sy], [-sy, cy]])
        e_W = pos[:2] - cmd[:2]
        e_h = RT @ e_W
        v_h = RT @ (vel[:2] - cmd_v if d["command_velocity"] else vel[:2])
        psi = cmd[3] + math.remainder(rpy[2] - cmd[3], 2 * math.pi)
        r = np.array([0.0, 0.0, cmd[2], cmd[3]])
        st["int_xy"] = st["int_xy"] + dT * e_W
        st["int_zpsi"] = st["int_zpsi"] + dT * np.array([pos[2] - cmd[2], psi - cmd[3]])
        x = np.array([e_h[0], v_h[0], e_h[1], v_h[1], pos[2], vel[2], rpy[0] - st["trim"][0], w_B[0],
                      rpy[1] - st["trim"][1], w_B[1], psi, w_B[2], *(RT @ st["int_xy"]), *st["int_zpsi"]])
        z = np.concatenate([x, st["w"]]) if n_w else x
        if not d["predictive"]:
            return np.array([mg, 0.0, 0.0, 0.0]) + np.array([1.0, 1.0, 1.0, c]) * (K @ z)
        k, P = st["k"], p + 1
        x_law = Phi_p @ z + G_r @ r
        for i in range(p):
            x_law = x_law + G_u[:, 4 * i:4 * i + 4] @ st["u_buf"][:, (k - p + i + P) % P]
        u = K @ x_law
        U = np.array([mg + u[0], u[1], u[2], c * u[3]])
        st["u_buf"][:, k % P] = [U[0] - mg, U[1], U[2], U[3] / c]
        if n_w:
            u_now = st["u_buf"][:, (k + 1) % P]
            st["w"] = Phi[-n_w:] @ z + Gam[-n_w:] @ u_now + Gam_r[-n_w:] @ r
        st["k"] = k + 1
        return U

    return control


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "worlds",
                                                              "ch3_hover_failure.yaml")
    flights = []
    for level in ("builtin", "collective_and_torques"):
        env = raven.Env(path, level=level, vehicles=[0])
        obs, info = env.reset()
        law = baseline(env) if level != "builtin" else (lambda o: [])
        rows, done = [info["true"][0, :9]], False
        while not done:
            obs, _, terminated, truncated, info = env.step(law(obs[0]) if level != "builtin" else [])
            rows.append(info["true"][0, :9])
            done = terminated or truncated
        flights.append(np.array(rows))
    want, got = flights
    print(f"{len(got)} steps: max |dp| {np.abs(got[:, :3] - want[:, :3]).max():.3g} m, "
          f"max |d angle| {np.abs(got[:, 6:9] - want[:, 6:9]).max():.3g} rad")


if __name__ == "__main__":
    main()
