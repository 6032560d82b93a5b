#!/usr/bin/env python3
"""The peer of issue #11: agritrain's harmonic run written the way a user would write it
without the project: sympy.physics.mechanics (KanesMethod), lambdified, integrated by
SciPy's solve_ivp (DOP853 or RK45).

The model is docs/model.md's, written here from its definitions: the tractor JD 8345R,
the loaded hopper JD 1910 and the seeder JD 1840 of scenarios/harmonic-steer.toml (the
body-frame geometry below is that file's, as `engine params` prints it), Krylov angles
R = R_Y(β) R_X(α) R_Z(γ), the same coordinates and independent speeds (tractor q =
(X, Y, Z, α, β, γ), u = (v_Bx, v_Bz, ω_x, ω_y); each trailer q = (α, β, γ), u = (ω_x,
ω_y)), constraints N1, N2, N3 and the spherical hitches imposed by writing the velocities
in the independent speeds, wheels as spinning rigid bodies whose spin the rolling
constraint fixes, tyre springs and dampers N = max(0, c (r0 − Z) − k Ż), rolling
resistance f N tanh(v / 0.05), the PI governor with its torque and power limits and
anti-windup, the seeder's draft w (A + B s²) tanh(v / 0.05), gravity; steering ψ = 0.1 sin
0.5 t with Ackermann front wheels; start on undeformed tyres at 3 m/s.

Usage (venv with sympy, scipy, numpy):
  python bench/sympy_peer.py --duration 60 --method DOP853 --rtol 1e-8 --compare ref.csv
where ref.csv is `engine csv` (dynamics/benches/engine.rs): the project's CM of every unit
every 0.05 s of a Dormand–Prince run at rtol = atol = 1e-10.
"""

import argparse
import inspect
import math
import pickle
import sys
import time

import numpy as np
import scipy
import sympy as sm
import sympy.physics.mechanics as me
from scipy.integrate import solve_ivp

G = 9.81
SMOOTH = 0.05  # m/s, sign smoothing of resistance and draft

# ---------------------------------------------------------------- the train (body frames,
# metres from each unit's CM; x forward, y left, z up)
TRACTOR = dict(
    mass=13500.0, J=(12000.0, 35000.0, 35000.0),
    rear_axle=(-1.24, 0.0, -0.25), front_axle=(1.81, 0.0, -0.45),
    rear_hitch=(-2.44, 0.0, -0.75),
    # centre, r0, c, k, f, I_w, I_t, steer (+1 left, -1 right, 0 none), driven
    wheels=[((1.81, 0.965, -0.45), 0.80, 600e3, 4e3, 0.08, 40.0, 20.0, +1, False),
            ((1.81, -0.965, -0.45), 0.80, 600e3, 4e3, 0.08, 40.0, 20.0, -1, False),
            ((-1.24, 0.965, -0.25), 1.00, 800e3, 4e3, 0.08, 120.0, 60.0, 0, True),
            ((-1.24, -0.965, -0.25), 1.00, 800e3, 4e3, 0.08, 120.0, 60.0, 0, True)],
    drive=dict(set_speed=3.0, kp=2e4, ki=5e3, max_power=257e3, max_torque=100e3),
)
HOPPER = dict(
    mass=15604.0, J=(30000.0, 60000.0, 60000.0),
    front_hitch=(4.2, 0.0, -1.5), axle=(-0.3, 0.0, -1.17), rear_hitch=(-1.8, 0.0, -1.4),
    wheels=[((-0.3, 1.5, -1.17), 0.83, 1000e3, 6e3, 0.08, 90.0, 45.0, 0, False),
            ((-0.3, -1.5, -1.17), 0.83, 1000e3, 6e3, 0.08, 90.0, 45.0, 0, False)],
    draft=None,
)
SEEDER = dict(
    mass=9000.0, J=(100000.0, 20000.0, 110000.0),
    front_hitch=(3.5, 0.0, -0.3), axle=(-0.5, 0.0, -0.4), rear_hitch=None,
    wheels=[((-0.5, y, -0.4), 0.50, 300e3, 3e3, 0.08, 10.0, 5.0, 0, False)
            for y in (3.5, 1.2, -1.2, -3.5)],
    draft=dict(width=12.2, a=1500.0, b=10.0, tool=(1.0, 0.0, -0.9)),
)
AMPLITUDE, OMEGA = 0.1, 0.5  # ψ = 0.1 sin 0.5 t
SPEED = 3.0


def vec(frame, p):
    return p[0] * frame.x + p[1] * frame.y + p[2] * frame.z


def build():
    """Kane's equations of the train: M(q, t) u̇ = f(q, u, t, F_drive), q̇ = B u + β."""
    t = me.dynamicsymbols._t
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    X, Y, Z = me.dynamicsymbols("X Y Z")
    ang = [me.dynamicsymbols(f"alpha{i} beta{i} gamma{i}") for i in range(3)]
    vbx, vbz = me.dynamicsymbols("v_Bx v_Bz")
    w = [me.dynamicsymbols(f"wx{i} wy{i}") for i in range(3)]
    f_drive = sm.Symbol("F_drive")
    q = [X, Y, Z, *ang[0], *ang[1], *ang[2]]
    u = [vbx, vbz, *w[0], *w[1], *w[2]]
    kd, bodies, loads = [], [], []
    wheel_z, wheel_zdot, wheel_vh, cms, specified, tyres = [], [], [], [], [], []
    tool_v = []

    def frame(i):
        a, b, g = ang[i]
        F = me.ReferenceFrame(f"B{i}")
        F.orient_body_fixed(N, (b, a, g), "YXZ")  # R = R_Y(β) R_X(α) R_Z(γ)
        return F

    def angle_kd(i, wz):
        # Krylov angle rates from the body angular velocity (docs/model.md §1).
        a, b, g = ang[i]
        wx, wy = w[i]
        da = wx * sm.cos(g) - wy * sm.sin(g)
        db = (wx * sm.sin(g) + wy * sm.cos(g)) / sm.cos(a)
        dg = wz + db * sm.sin(a)
        kd.extend([a.diff(t) - da, b.diff(t) - db, g.diff(t) - dg])

    def wheels(spec, F, C, omega, steer_angles):
        for k, (centre, r0, c, kdamp, fres, iw, it, steer, driven) in enumerate(spec["wheels"]):
            P = me.Point(f"P{F.name}{k}")
            P.set_pos(C, vec(F, centre))
            P.v2pt_theory(C, N, F)
            delta = steer_angles(steer)
            W = me.ReferenceFrame(f"W{F.name}{k}")
            W.orient_axis(F, F.z, delta)
            h, a = W.x, W.y  # heading and axle
            zc = P.pos_from(O).dot(N.z)
            vc = P.vel(N)
            rolling = vc.dot(h) / zc  # eq. 15
            spin = rolling - omega.dot(a)
            W.set_ang_vel(N, omega + delta.diff(t) * F.z + spin * a)
            bodies.append(me.RigidBody(f"wheel{F.name}{k}", P, W, 0,
                                       (me.inertia(W, it, iw, it), P)))
            zdot = vc.dot(N.z)
            # The tyre load and the resistance's size enter as symbols, computed per
            # right-hand side from the kinematics (sympy's assumptions on tanh and max of
            # these expressions recurse without end inside KanesMethod).
            n_k, r_k = sm.symbols(f"N_{F.name}{k} R_{F.name}{k}")
            loads.append((P, n_k * N.z - r_k * h))
            specified.extend([n_k, r_k])
            tyres.append((r0, c, kdamp, fres))
            wheel_z.append(zc)
            wheel_zdot.append(zdot)
            wheel_vh.append(vc.dot(h))
            if driven:
                torque = f_drive * zc / 2 * a  # two driven wheels
                loads.append((W, torque))
                loads.append((F, -torque))

    # Tractor (docs/model.md §3: N1, N2).
    B0 = frame(0)
    psi = AMPLITUDE * sm.sin(OMEGA * t)
    s, c = sm.sin(psi), sm.cos(psi)
    d = [TRACTOR["front_axle"][j] - TRACTOR["rear_axle"][j] for j in range(3)]
    wx, wy = w[0]
    wz = (s * vbx + d[2] * (c * wx + s * wy)) / (d[0] * c + d[1] * s)
    omega0 = wx * B0.x + wy * B0.y + wz * B0.z
    B0.set_ang_vel(N, omega0)
    C0 = me.Point("C0")
    C0.set_pos(O, X * N.x + Y * N.y + Z * N.z)
    v_c0 = vbx * B0.x + vbz * B0.z - omega0.cross(vec(B0, TRACTOR["rear_axle"]))
    C0.set_vel(N, v_c0)
    kd.extend([X.diff(t) - v_c0.dot(N.x), Y.diff(t) - v_c0.dot(N.y), Z.diff(t) - v_c0.dot(N.z)])
    angle_kd(0, wz)
    bodies.append(me.RigidBody("tractor", C0, B0, TRACTOR["mass"],
                               (me.inertia(B0, *TRACTOR["J"]), C0)))
    loads.append((C0, -TRACTOR["mass"] * G * N.z))
    track = TRACTOR["wheels"][0][0][1] - TRACTOR["wheels"][1][0][1]
    mu = track / (2 * d[0])

    def ackermann(side):
        if side == 0:
            return sm.Integer(0)
        tau = sm.tan(psi)
        return sm.atan(tau / (1 - side * mu * tau))  # tan ψ11 = tan ψ/(1 − μ tan ψ)

    wheels(TRACTOR, B0, C0, omega0, ackermann)
    cms.append(C0)
    hitch = me.Point("D0")
    hitch.set_pos(C0, vec(B0, TRACTOR["rear_hitch"]))
    hitch.v2pt_theory(C0, N, B0)

    # Trailers (N3, spherical hitch).
    for i, spec in ((1, HOPPER), (2, SEEDER)):
        Bi = frame(i)
        e = [spec["axle"][j] - spec["front_hitch"][j] for j in range(3)]
        wx, wy = w[i]
        v_d = hitch.vel(N)
        wz = (wx * e[2] - v_d.dot(Bi.y)) / e[0]
        omega = wx * Bi.x + wy * Bi.y + wz * Bi.z
        Bi.set_ang_vel(N, omega)
        angle_kd(i, wz)
        Ci = me.Point(f"C{i}")
        Ci.set_pos(hitch, -vec(Bi, spec["front_hitch"]))
        Ci.v2pt_theory(hitch, N, Bi)
        bodies.append(me.RigidBody(f"trailer{i}", Ci, Bi, spec["mass"],
                                   (me.inertia(Bi, *spec["J"]), Ci)))
        loads.append((Ci, -spec["mass"] * G * N.z))
        wheels(spec, Bi, Ci, omega, lambda side: sm.Integer(0))
        cms.append(Ci)
        if spec["draft"]:
            dr = spec["draft"]
            T = me.Point("tool")
            T.set_pos(Ci, vec(Bi, dr["tool"]))
            T.v2pt_theory(Ci, N, Bi)
            hx, hy = Bi.x.dot(N.x), Bi.x.dot(N.y)
            norm = sm.sqrt(hx**2 + hy**2)
            heading = (hx * N.x + hy * N.y) / norm
            tool_v.append(T.vel(N).dot(heading))
            d_sym = sm.Symbol("D_draft")
            loads.append((T, -d_sym * heading))
            specified.append(d_sym)
        if spec["rear_hitch"]:
            nxt = me.Point(f"D{i}")
            nxt.set_pos(Ci, vec(Bi, spec["rear_hitch"]))
            nxt.v2pt_theory(Ci, N, Bi)
            hitch = nxt

    kane = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kd)
    kane.kanes_equations(bodies, loads)
    mass, forcing = kane.mass_matrix, kane.forcing
    qdot = kane.kindiffdict()
    qdot_rhs = sm.Matrix([qdot[x.diff(t)] for x in q])
    cm_pos = sm.Matrix([[p.pos_from(O).dot(ax) for ax in (N.x, N.y, N.z)] for p in cms])
    kin = sm.Matrix(wheel_z + wheel_zdot + wheel_vh + tool_v)
    return t, q, u, [f_drive] + specified, mass, forcing, qdot_rhs, kin, cm_pos, tyres


def lambdified(cache):
    """The equations as Python functions; the formed expressions are kept in `cache`
    (forming them takes minutes)."""
    qs = sm.symbols("q0:12")
    us = sm.symbols("u0:8")
    ts = sm.Symbol("t")
    try:
        with open(cache, "rb") as f:
            spec, mass, forcing, qdot_rhs, kin, cm_pos, tyres = pickle.load(f)
        print(f"equations read from {cache}", flush=True)
    except (OSError, EOFError):
        t, q, u, spec, mass, forcing, qdot_rhs, kin, cm_pos, tyres = build()
        # Replace the functions of time by plain symbols for lambdify.
        sub = dict(zip(q, qs)) | dict(zip(u, us))
        fix = lambda e: me.msubs(e, sub).subs(t, ts)
        mass, forcing, qdot_rhs, kin, cm_pos = map(fix, (mass, forcing, qdot_rhs, kin, cm_pos))
        try:
            with open(cache, "wb") as f:
                pickle.dump((spec, mass, forcing, qdot_rhs, kin, cm_pos, tyres), f)
        except Exception as e:  # the run goes on without the cache
            print(f"not cached: {e}", flush=True)
    # lambdify with common subexpressions takes as long again: its Python source is
    # kept beside the cache and read back.
    source = cache + ".py"
    names = ("mass", "forcing", "qdot", "kin", "cm")
    try:
        with open(source) as f:
            code = f.read()
        print(f"functions read from {source}", flush=True)
    except OSError:
        args = (ts, qs, us)
        exprs = (mass, forcing, qdot_rhs, kin, cm_pos)
        code = "from math import *\n"
        for name, e in zip(names, exprs):
            a = (ts, qs, us, spec) if name == "forcing" else args
            # A flat list: lambdify leaves a nested one without common subexpressions
            # (31 MB of source, 0.3 s per right-hand side).
            f = sm.lambdify(a, list(e), modules="math", cse=True)
            code += inspect.getsource(f).replace("def _lambdifygenerated(", f"def {name}(") + "\n"
        with open(source, "w") as f:
            f.write(code)
    env = {}
    exec(compile(code, source, "exec"), env)
    shapes = [m.shape for m in (mass, forcing, qdot_rhs, kin, cm_pos)]

    def shaped(f, shape):
        return lambda *a: np.reshape(np.array(f(*a), dtype=float), shape)

    return tuple(shaped(env[n], sh) for n, sh in zip(names, shapes)) + (tyres,)


def drive_force(v, xi, radius):
    """The PI governor (docs/model.md §4): force and the rate of its integral."""
    dr = TRACTOR["drive"]
    demand = dr["kp"] * (dr["set_speed"] - v) + dr["ki"] * xi
    limit = min(dr["max_power"] / max(abs(v), 0.5), dr["max_torque"] / radius)
    limit = max(limit, 0.0)
    force = min(max(demand, -limit), limit)
    error = dr["set_speed"] - v
    rate = 0.0 if (abs(demand) > limit and error * force > 0) else error
    return force, rate


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--method", default="DOP853")
    ap.add_argument("--rtol", type=float, nargs="+", default=[1e-4, 1e-6, 1e-8])
    ap.add_argument("--max-step", type=float, default=0.05)
    ap.add_argument("--compare", help="the project's CM csv (engine csv)")
    ap.add_argument("--cache", default="/tmp/sympy_peer_equations.pkl",
                    help="where the formed equations are kept between runs")
    args = ap.parse_args()
    print(f"python {sys.version.split()[0]}, sympy {sm.__version__}, scipy {scipy.__version__}, "
          f"numpy {np.__version__}")
    began = time.perf_counter()
    fmass, fforce, fqdot, fkin, fcm, tyres = lambdified(args.cache)
    print(f"equations ready in {time.perf_counter() - began:.1f} s", flush=True)
    nw = len(tyres)
    dr = SEEDER["draft"]

    nfev = [0]

    def rhs(tt, y):
        nfev[0] += 1
        q, u, xi = y[:12], y[12:20], y[20]
        kin = fkin(tt, q, u).ravel()
        z, zdot, vh = kin[:nw], kin[nw:2 * nw], kin[2 * nw:3 * nw]
        radius = (z[2] + z[3]) / 2  # the driven rear wheels of the tractor
        force, xi_rate = drive_force(u[0], xi, radius)
        spec = [force]
        for (r0, c, k, f), zi, zd, v in zip(tyres, z, zdot, vh):
            d = r0 - zi
            load = max(0.0, c * d - k * zd) if d > 0 else 0.0  # docs/model.md §4
            spec += [load, f * load * math.tanh(v / SMOOTH)]
        v = kin[3 * nw]
        sp = 3.6 * v
        spec.append(dr["width"] * (dr["a"] + dr["b"] * sp * sp) * math.tanh(v / SMOOTH))
        m = np.array(fmass(tt, q, u), dtype=float)
        f = np.array(fforce(tt, q, u, spec), dtype=float).ravel()
        qd = np.array(fqdot(tt, q, u), dtype=float).ravel()
        ud = np.linalg.solve(m, f)
        return np.concatenate([qd, ud, [xi_rate]])

    # Start on undeformed tyres (the project's start, `engine params`): tractor CM at the
    # front tyres' free radius above its centre, level, B at 3 m/s along the heading;
    # the governor integral balancing resistance and draft at 3 m/s.
    y0 = np.zeros(21)
    y0[2] = 0.80 + 0.45
    y0[12] = SPEED
    y0[20] = 12.486819839999999
    # Time of one right-hand side by itself, at the start state.
    began, cpu = time.perf_counter(), time.process_time()
    for _ in range(200):
        rhs(0.0, y0)
    print(f"one right-hand side: {(time.perf_counter() - began) / 200 * 1e6:.0f} µs wall, "
          f"{(time.process_time() - cpu) / 200 * 1e6:.0f} µs on CPU (mean of 200 at the start "
          f"state)", flush=True)
    ref = None
    if args.compare:
        ref = np.loadtxt(args.compare, delimiter=",", skiprows=1)
        ref = ref[ref[:, 0] <= args.duration + 1e-9]
    for rtol in args.rtol:
        nfev[0] = 0
        began, cpu = time.perf_counter(), time.process_time()
        sol = solve_ivp(rhs, (0.0, args.duration), y0, method=args.method, rtol=rtol,
                        atol=rtol, max_step=args.max_step, dense_output=ref is not None)
        wall, cpu = time.perf_counter() - began, time.process_time() - cpu
        line = (f"{args.method} rtol = atol = {rtol:g}: {sol.t.size - 1} steps, {nfev[0]} RHS, "
                f"{wall:.2f} s wall, {cpu:.2f} s on CPU, {cpu / nfev[0] * 1e6:.0f} µs on CPU "
                f"per RHS, status {sol.status}")
        cm_end = np.array(fcm(args.duration, sol.y[:12, -1], sol.y[12:20, -1]), dtype=float)
        line += f"; CM at the end {cm_end.round(6).tolist()}"
        if ref is not None:
            worst = 0.0
            for row in ref:
                y = sol.sol(row[0])
                cm = np.array(fcm(row[0], y[:12], y[12:20]), dtype=float)
                worst = max(worst, np.max(np.linalg.norm(cm - row[1:].reshape(3, 3), axis=1)))
            end = np.max(np.linalg.norm(cm_end - ref[-1, 1:].reshape(3, 3), axis=1))
            line += f"; largest CM distance from the project's run {worst:.2e} m (at the end {end:.2e} m)"
        print(line, flush=True)


if __name__ == "__main__":
    main()
