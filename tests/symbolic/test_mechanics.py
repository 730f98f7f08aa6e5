"""camber.symbolic.mechanics against independent derivations.

The reference for every system is ``sympy.physics.mechanics`` (dynamicsymbols, KanesMethod,
LagrangesMethod), built from the same springs, dampers, gravity and applied loads written out by
hand; its symbols are mapped onto camber's plain symbols and both are compared numerically at
random points.  The free rigid body is also checked term by term against Maalej (1988)
Eqs. 4.17-4.24 (digest maalej1988_part2.md §1.5).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
import sympy.physics.mechanics as me

from camber.symbolic.errors import CamberError
from camber.symbolic.mechanics import (Damper, Force, Frame, Gravity, LagrangesMethod, NewtonEulerMethod,
                                       Particle, Point, RigidBody, Spring, System, Torque, dot, inertia,
                                       time_derivative)
from camber.symbolic.vehicles import build

RNG = np.random.default_rng(1988)
METHODS = ("lagrange", "newton-euler")


def assert_close(actual, expected, rtol=1e-10):
    """Elementwise agreement to ``rtol`` relative to the largest entry (zeros compare to scale)."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert actual.shape == expected.shape
    scale = max(np.max(np.abs(expected)), 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale)


# --------------------------------------------------------------------------------------------
# vehicles vs sympy.physics.mechanics (KanesMethod)
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def vehicles():
    return {(name, m): build(name, method=m) for name in ("quarter_car", "half_car") for m in METHODS}


def _params(model):
    return {n: model.parameters[n].symbol for n in model.parameter_names}


def kane_quarter_car(model):
    """Quarter car by Kane's method: two particles on vertical lines, loads written by hand."""
    P = _params(model)
    zs, zu, us, uu = me.dynamicsymbols("zs zu us uu")
    z_r, F_a = sp.symbols("z_r F_a", real=True)
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    S = O.locatenew("S", zs * N.z)
    S.set_vel(N, us * N.z)
    U = O.locatenew("U", zu * N.z)
    U.set_vel(N, uu * N.z)
    body, wheel = me.Particle("body", S, P["m_s"]), me.Particle("wheel", U, P["m_u"])
    susp = P["k_s"] * (zu - zs) + P["c_s"] * (uu - us)          # compression force
    tyre = P["k_t"] * (z_r - zu)                                 # in contact (linear)
    loads = [(S, (susp - P["m_s"] * P["g"]) * N.z),
             (U, (-susp + tyre + F_a - P["m_u"] * P["g"]) * N.z)]
    kane = me.KanesMethod(N, q_ind=[zs, zu], u_ind=[us, uu], kd_eqs=[zs.diff() - us, zu.diff() - uu])
    kane.kanes_equations([body, wheel], loads)
    mapping = dict(zip([zs, zu, us, uu], model.states))
    return kane.mass_matrix, kane.forcing, mapping


def kane_half_car(model):
    """Half car by Kane's method: a pitching rigid body, forces applied at its attachment points."""
    P = _params(model)
    z, th, zf, zr, uz, w, uf, ur = me.dynamicsymbols("z th zf zr uz w uf ur")
    z_rf, z_rr = sp.symbols("z_rf z_rr", real=True)
    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", (th, N.y))
    B.set_ang_vel(N, w * N.y)
    O = me.Point("O")
    O.set_vel(N, 0)
    G = O.locatenew("G", z * N.z)
    G.set_vel(N, uz * N.z)
    F = G.locatenew("F", P["a"] * B.x)
    F.v2pt_theory(G, N, B)
    R = G.locatenew("R", -P["b"] * B.x)
    R.v2pt_theory(G, N, B)
    UF = O.locatenew("UF", zf * N.z)
    UF.set_vel(N, uf * N.z)
    UR = O.locatenew("UR", zr * N.z)
    UR.set_vel(N, ur * N.z)
    body = me.RigidBody("body", G, B, P["m"], (me.inertia(B, 0, P["I_y"], 0), G))
    wf, wr = me.Particle("wf", UF, P["m_uf"]), me.Particle("wr", UR, P["m_ur"])
    # suspension compressions and their rates from sympy's own kinematics
    d_f = zf - F.pos_from(O).dot(N.z)
    d_r = zr - R.pos_from(O).dot(N.z)
    dd_f = uf - F.vel(N).dot(N.z)
    dd_r = ur - R.vel(N).dot(N.z)
    Pf = P["k_sf"] * d_f + P["c_sf"] * dd_f
    Pr = P["k_sr"] * d_r + P["c_sr"] * dd_r
    g = P["g"]
    loads = [(G, -P["m"] * g * N.z), (F, Pf * N.z), (R, Pr * N.z),
             (UF, (-Pf + P["k_tf"] * (z_rf - zf) - P["m_uf"] * g) * N.z),
             (UR, (-Pr + P["k_tr"] * (z_rr - zr) - P["m_ur"] * g) * N.z)]
    q, u = [z, th, zf, zr], [uz, w, uf, ur]
    kane = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=[a.diff() - b for a, b in zip(q, u)])
    kane.kanes_equations([body, wf, wr], loads)
    mapping = dict(zip(q + u, model.states))
    return kane.mass_matrix, kane.forcing, mapping


def random_point(model, contact=True):
    """Random states, inputs (tyres compressed if ``contact``) and parameters (+-50 % of defaults)."""
    names = model.state_names
    x = RNG.uniform(-0.2, 0.2, len(names))
    x[[i for i, n in enumerate(names) if "dot" in n]] = RNG.uniform(-2, 2, sum("dot" in n for n in names))
    wheels = [names.index(n) for n in ("z_u", "z_uf", "z_ur") if n in names]
    road_of = {"z_r": "z_u", "z_rf": "z_uf", "z_rr": "z_ur"}
    inputs = []
    for n in model.input_names:
        if n in road_of:
            sign = 1 if contact else -1
            inputs.append(x[names.index(road_of[n])] + sign * RNG.uniform(1e-3, 0.05))
        else:
            inputs.append(RNG.uniform(-500, 500))
    p = model.parameter_values() * RNG.uniform(0.5, 1.5, len(model.parameter_names))
    assert wheels
    return x, np.array(inputs), p


def numeric(model, *exprs):
    args = model.states + model.inputs + model.parameter_symbols
    return sp.lambdify(args, list(exprs), modules="numpy")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name, reference", [("quarter_car", kane_quarter_car), ("half_car", kane_half_car)])
def test_vehicle_matches_sympy_kane(vehicles, name, reference, method):
    model = vehicles[name, method]
    M_ref, f_ref, mapping = reference(model)
    M_ref, f_ref = me.msubs(M_ref, mapping), me.msubs(f_ref, mapping)
    assert not any(isinstance(a, sp.Derivative) for a in f_ref.atoms(sp.Derivative))
    ours = numeric(model, model.mass_matrix, model.forcing)
    ref = numeric(model, M_ref, f_ref)
    for _ in range(6):
        x, w, p = random_point(model, contact=True)
        (M1, f1), (M2, f2) = ours(*x, *w, *p), ref(*x, *w, *p)
        assert_close(M1, M2)
        assert_close(np.ravel(f1), np.ravel(f2))


@pytest.mark.parametrize("name", ["quarter_car", "half_car"])
@pytest.mark.parametrize("contact", [True, False])
def test_lagrange_equals_newton_euler(vehicles, name, contact):
    lag, ne = vehicles[name, "lagrange"], vehicles[name, "newton-euler"]
    assert lag.states == ne.states and lag.inputs == ne.inputs
    f_lag = numeric(lag, lag.mass_matrix, lag.forcing)
    f_ne = numeric(ne, ne.mass_matrix, ne.forcing)
    for _ in range(6):
        x, w, p = random_point(lag, contact=contact)
        (M1, f1), (M2, f2) = f_lag(*x, *w, *p), f_ne(*x, *w, *p)
        assert_close(M1, M2, rtol=1e-12)
        assert_close(np.ravel(f1), np.ravel(f2), rtol=1e-12)


def test_slack_tyre_exerts_no_force(vehicles):
    """With the road below the wheel the tyre is slack: the wheel feels only gravity and suspension."""
    model = vehicles["quarter_car", "lagrange"]
    x, w, p = random_point(model, contact=False)
    w[model.input_names.index("F_a")] = 0.0
    f = np.ravel(numeric(model, model.forcing)(*x, *w, *p)[0])
    P = dict(zip(model.parameter_names, p))
    zs, zu, vs, vu = x
    susp = P["k_s"] * (zu - zs) + P["c_s"] * (vu - vs)
    assert_close(f, [susp - P["m_s"] * P["g"], -susp - P["m_u"] * P["g"]], rtol=1e-12)


# --------------------------------------------------------------------------------------------
# free rigid body in body-fixed quasi-velocities: Maalej Eqs. 4.17-4.24 and Kane
# --------------------------------------------------------------------------------------------

def free_body(gravity=False):
    psi, theta, phi, x, y, z = sp.symbols("psi theta phi x y z", real=True)
    U, V, W, p, q, r = sp.symbols("U V W p q r", real=True)
    m, Ix, Iy, Iz, Ixz, g = sp.symbols("M I_x I_y I_z I_xz g", positive=True)
    loads = sp.symbols("F_x F_y F_z M_x M_y M_z", real=True)
    N = Frame("N")
    B = N.floating("B", [psi, theta, phi], [p, q, r])
    G = Point.floating("G", B, [x, y, z], [U, V, W])
    # Maalej's I_xz is the product integral(x z dm); the tensor entry is -I_xz.
    body = RigidBody("body", m, G, B, inertia(Ix, Iy, Iz, izx=-Ixz))
    system = System("free body", N, [x, y, z, psi, theta, phi], speeds=[U, V, W, p, q, r],
                    kinematic_equations={**B.kinematic_equations, **G.kinematic_equations},
                    inputs=list(loads), gravity=Gravity(g) if gravity else None)
    system.add(body, Force(G, loads[:3], B, name="F"), Torque(B, loads[3:], B, name="T"))
    return system, dict(q=[x, y, z, psi, theta, phi], u=[U, V, W, p, q, r], m=m, I=(Ix, Iy, Iz, Ixz),
                        loads=loads, g=g, B=B, G=G)


def test_free_body_reproduces_maalej_euler_equations():
    system, s = free_body()
    M, f = NewtonEulerMethod(system).form_equations()
    U, V, W, p, q, r = s["u"]
    Ud, Vd, Wd, pd, qd, rd = (dot(v) for v in s["u"])
    m, (Ix, Iy, Iz, Ixz) = s["m"], s["I"]
    Fx, Fy, Fz, Mx, My, Mz = s["loads"]
    maalej = [m * (Ud + W * q - V * r) - Fx,                                   # 4.17
              m * (Vd + U * r - W * p) - Fy,                                   # 4.18
              m * (Wd + V * p - U * q) - Fz,                                   # 4.19
              Ix * pd - Ixz * rd + (Iz - Iy) * q * r - Ixz * p * q - Mx,       # 4.23
              Iy * qd + (Ix - Iz) * p * r + Ixz * (p**2 - r**2) - My,          # 4.23 (bis)
              Iz * rd - Ixz * pd + (Iy - Ix) * p * q + Ixz * q * r - Mz]       # 4.24
    ours = M * sp.Matrix([Ud, Vd, Wd, pd, qd, rd]) - f
    for i in range(6):
        assert sp.expand(ours[i] - maalej[i]) == 0, f"row {i}: {sp.expand(ours[i] - maalej[i])}"


def kane_free_body(s, gravity):
    """The same free body in sympy.physics.mechanics with the same generalised speeds."""
    qs = me.dynamicsymbols("x y z psi theta phi")
    us = me.dynamicsymbols("U V W p q r")
    x, y, z, psi, theta, phi = qs
    U, V, W, p, q, r = us
    m, (Ix, Iy, Iz, Ixz) = s["m"], s["I"]
    Fx, Fy, Fz, Mx, My, Mz = s["loads"]
    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Body", [psi, theta, phi], "ZYX")
    Bk = N.orientnew("Bk", "Body", [psi, theta, phi], "ZYX")  # angular velocity from q' (for the kdes)
    B.set_ang_vel(N, p * B.x + q * B.y + r * B.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    G = O.locatenew("G", x * N.x + y * N.y + z * N.z)
    vel = U * B.x + V * B.y + W * B.z
    G.set_vel(N, vel)
    w_kin = Bk.ang_vel_in(N) - (p * Bk.x + q * Bk.y + r * Bk.z)
    kd = [x.diff() - vel.dot(N.x), y.diff() - vel.dot(N.y), z.diff() - vel.dot(N.z),
          w_kin.dot(Bk.x), w_kin.dot(Bk.y), w_kin.dot(Bk.z)]
    body = me.RigidBody("body", G, B, m, (me.inertia(B, Ix, Iy, Iz, izx=-Ixz), G))
    force = Fx * B.x + Fy * B.y + Fz * B.z - (m * s["g"] * N.z if gravity else 0)
    loads = [(G, force), (B, Mx * B.x + My * B.y + Mz * B.z)]
    kane = me.KanesMethod(N, q_ind=qs, u_ind=us, kd_eqs=kd)
    kane.kanes_equations([body], loads)
    mapping = dict(zip(qs + us, s["q"] + s["u"]))
    kin = {me.msubs(k, mapping): me.msubs(v, mapping) for k, v in kane.kindiffdict().items()}
    return me.msubs(kane.mass_matrix, mapping), me.msubs(kane.forcing, mapping), kin, mapping


@pytest.mark.parametrize("gravity", [False, True])
def test_free_body_matches_sympy_kane(gravity):
    system, s = free_body(gravity)
    M, f = NewtonEulerMethod(system).form_equations()
    M_ref, f_ref, kin_ref, mapping = kane_free_body(s, gravity)
    # kinematic equations: qdot symbols of sympy are Derivative(x(t), t) -> map to camber's dot(x)
    kin_ref = {dot(mapping[k.args[0]]) if isinstance(k, sp.Derivative) else k: v for k, v in kin_ref.items()}
    args = s["q"] + s["u"] + list(s["loads"]) + [s["m"], *s["I"], s["g"]]
    ours = sp.lambdify(args, [M, f, system.qdot])
    ref = sp.lambdify(args, [M_ref, f_ref, sp.Matrix([kin_ref[dot(c)] for c in s["q"]])])
    for _ in range(5):
        point = np.concatenate([RNG.uniform(-1, 1, 3), RNG.uniform(-1.2, 1.2, 3), RNG.uniform(-3, 3, 6),
                                RNG.uniform(-100, 100, 6), RNG.uniform(1, 3, 4), RNG.uniform(0.1, 0.4, 1),
                                [9.81]])
        for a, b in zip(ours(*point), ref(*point)):
            assert_close(a, b)


def test_lagrange_refuses_quasi_velocities():
    system, _ = free_body()
    with pytest.raises(CamberError, match="Lagrange.*coordinate rates.*NewtonEulerMethod"):
        LagrangesMethod(system)


# --------------------------------------------------------------------------------------------
# Lagrange's method vs sympy LagrangesMethod
# --------------------------------------------------------------------------------------------

def test_pendulum_on_cart_matches_sympy_lagrange():
    x, th = sp.symbols("x theta", real=True)
    mc, m, L, J, k, c, ct, g = sp.symbols("m_c m L J k c c_t g", positive=True)
    F, T, Ft = sp.symbols("F T F_t", real=True)
    N = Frame("N")
    B = N.orient_body_fixed("B", [th], "y")
    C = Point.in_root("C", N, (x, 0, 0), [x])
    P = C.locate("P", (0, 0, -L), frame=B)
    tip = C.locate("tip", (0, 0, -2 * L), frame=B)
    system = System("cart", N, [x, th], inputs=[F, T, Ft], gravity=Gravity(g))
    system.add(Particle("cart", mc, C), RigidBody("rod", m, P, B, inertia(iyy=J)),
               Spring(k, x, name="cart spring"), Damper(c, x, name="cart damper"),
               Damper(ct, th, name="pivot damper"),
               Force(C, (F, 0, 0), N, name="push"), Torque(B, (0, T, 0), B, name="pivot torque"),
               Force(tip, (Ft, 0, 0), B, name="follower force"))
    M, f = LagrangesMethod(system).form_equations()
    M_ne, f_ne = NewtonEulerMethod(system).form_equations()

    xs, ths = me.dynamicsymbols("x theta")
    Nf = me.ReferenceFrame("N")
    Bf = Nf.orientnew("B", "Axis", (ths, Nf.y))
    O = me.Point("O")
    O.set_vel(Nf, 0)
    Cp = O.locatenew("C", xs * Nf.x)
    Cp.set_vel(Nf, xs.diff() * Nf.x)
    Pp = Cp.locatenew("P", -L * Bf.z)
    Pp.v2pt_theory(Cp, Nf, Bf)
    Tp = Cp.locatenew("tip", -2 * L * Bf.z)
    Tp.v2pt_theory(Cp, Nf, Bf)
    cart = me.Particle("cart", Cp, mc)
    rod = me.RigidBody("rod", Pp, Bf, m, (me.inertia(Bf, 0, J, 0), Pp))
    V = m * g * Pp.pos_from(O).dot(Nf.z) + k * xs**2 / 2
    Lag = me.Lagrangian(Nf, cart, rod) - V
    forces = [(Cp, (F - c * xs.diff()) * Nf.x), (Bf, (T - ct * ths.diff()) * Nf.y), (Tp, Ft * Bf.x)]
    lm = me.LagrangesMethod(Lag, [xs, ths], forcelist=forces, frame=Nf)
    lm.form_lagranges_equations()
    mapping = {xs.diff(): dot(x), ths.diff(): dot(th), xs: x, ths: th}
    M_ref, f_ref = me.msubs(lm.mass_matrix, mapping), me.msubs(lm.forcing, mapping)

    args = [x, th, dot(x), dot(th), F, T, Ft, mc, m, L, J, k, c, ct, g]
    ours, ref = sp.lambdify(args, [M, f]), sp.lambdify(args, [M_ref, f_ref])
    ne = sp.lambdify(args, [M_ne, f_ne])
    for _ in range(6):
        point = np.concatenate([RNG.uniform(-1, 1, 2) * [1, 3], RNG.uniform(-3, 3, 2), RNG.uniform(-50, 50, 3),
                                RNG.uniform(0.5, 3, 7), [9.81]])
        for a, b, c_ in zip(ours(*point), ref(*point), ne(*point)):
            assert_close(a, b)
            assert_close(c_, b)


@pytest.fixture(scope="module")
def spinning_top():
    """A rigid body pinned at a fixed point, yaw-pitch-roll angles, I_xz != 0, gravity and a torque."""
    psi, theta, phi = sp.symbols("psi theta phi", real=True)
    m, d, l, Ix, Iy, Iz, Ixz, g = sp.symbols("m d l I_x I_y I_z I_xz g", positive=True)
    T = sp.symbols("T_x T_y T_z", real=True)
    N = Frame("N")
    B = N.orient_body_fixed("B", [psi, theta, phi], "zyx")
    O = Point.fixed("O", N)
    P = O.locate("P", (d, 0, l), frame=B)
    system = System("top", N, [psi, theta, phi], inputs=list(T), gravity=Gravity(g))
    system.add(RigidBody("top", m, P, B, inertia(Ix, Iy, Iz, izx=-Ixz)), Torque(B, T, B, name="T"))
    args = [psi, theta, phi, dot(psi), dot(theta), dot(phi), *T, m, d, l, Ix, Iy, Iz, Ixz, g]
    return system, args


def random_top_point():
    return np.concatenate([RNG.uniform(-1, 1, 3), RNG.uniform(-2, 2, 3), RNG.uniform(-5, 5, 3),
                           RNG.uniform(0.5, 2, 3), RNG.uniform(2, 4, 3), RNG.uniform(0.1, 0.5, 1), [9.81]])


def test_spinning_top_matches_sympy_lagrange(spinning_top):
    system, args = spinning_top
    M, f = LagrangesMethod(system).form_equations()
    psi, theta, phi, *_ = args
    T, (m, d, l, Ix, Iy, Iz, Ixz, g) = args[6:9], args[9:]
    q = me.dynamicsymbols("psi theta phi")
    Nf = me.ReferenceFrame("N")
    Bf = Nf.orientnew("B", "Body", q, "ZYX")
    O = me.Point("O")
    O.set_vel(Nf, 0)
    P = O.locatenew("P", d * Bf.x + l * Bf.z)
    P.v2pt_theory(O, Nf, Bf)
    top = me.RigidBody("top", P, Bf, m, (me.inertia(Bf, Ix, Iy, Iz, izx=-Ixz), P))
    Lag = me.Lagrangian(Nf, top) - m * g * P.pos_from(O).dot(Nf.z)
    lm = me.LagrangesMethod(Lag, q, forcelist=[(Bf, T[0] * Bf.x + T[1] * Bf.y + T[2] * Bf.z)], frame=Nf)
    lm.form_lagranges_equations()
    mapping = {**{c.diff(): dot(s) for c, s in zip(q, (psi, theta, phi))}, **dict(zip(q, (psi, theta, phi)))}
    ours = sp.lambdify(args, [M, f])
    ref = sp.lambdify(args, [me.msubs(lm.mass_matrix, mapping), me.msubs(lm.forcing, mapping)])
    for _ in range(5):
        point = random_top_point()
        for a, b in zip(ours(*point), ref(*point)):
            assert_close(a, b)


def test_spinning_top_lagrange_equals_newton_euler(spinning_top):
    system, args = spinning_top
    lag = sp.lambdify(args, list(LagrangesMethod(system).form_equations()))
    ne = sp.lambdify(args, list(NewtonEulerMethod(system).form_equations()))
    for _ in range(5):
        point = random_top_point()
        for a, b in zip(lag(*point), ne(*point)):
            assert_close(a, b, rtol=1e-11)


# --------------------------------------------------------------------------------------------
# kinematics
# --------------------------------------------------------------------------------------------

def _rate_map(angles_dyn, angles):
    return {**{a.diff(): dot(s) for a, s in zip(angles_dyn, angles)}, **dict(zip(angles_dyn, angles))}


@pytest.mark.parametrize("sequence", ["zyx", "xyz", "zxz"])
def test_body_fixed_orientation_and_omega_match_sympy_vector(sequence):
    psi, theta, phi = sp.symbols("psi theta phi", real=True)
    N = Frame("N")
    B = N.orient_body_fixed("B", [psi, theta, phi], sequence)
    q = me.dynamicsymbols("psi theta phi")
    Nf = me.ReferenceFrame("N")
    Bf = Nf.orientnew("B", "Body", q, sequence.upper())
    mapping = _rate_map(q, (psi, theta, phi))
    omega_ref = me.msubs(Bf.ang_vel_in(Nf).to_matrix(Bf), mapping)
    dcm_ref = me.msubs(Nf.dcm(Bf), mapping)              # v_N = N.dcm(B) v_B
    assert sp.simplify(B.omega - omega_ref) == sp.zeros(3, 1)
    assert sp.simplify(B.dcm_root - dcm_ref) == sp.zeros(3, 3)
    # the same orientation built as a chain of single-axis frames gives the same omega
    A1 = N.orient_body_fixed("A1", [psi], sequence[0])
    A2 = A1.orient_body_fixed("A2", [theta], sequence[1])
    A3 = A2.orient_body_fixed("A3", [phi], sequence[2])
    assert sp.simplify(A3.omega - B.omega) == sp.zeros(3, 1)
    assert sp.simplify(A3.dcm_root - B.dcm_root) == sp.zeros(3, 3)
    # express() maps body coordinates to root coordinates and back
    v = sp.Matrix(sp.symbols("v1:4", real=True))
    fn = sp.lambdify([psi, theta, phi, *v], [N.express(v, A3), dcm_ref * v, A3.express(N.express(v, A3), N)])
    for _ in range(3):
        vals = RNG.uniform(-2, 2, 6)
        to_root, ref, back = fn(*vals)
        assert_close(to_root, ref, rtol=1e-13)
        assert_close(back, np.reshape(vals[3:], (3, 1)), rtol=1e-13)


def test_floating_frame_kinematic_equations_invert_omega():
    """The stored E^-1 turns body rates (p, q, r) back into angle rates with omega = (p, q, r)."""
    psi, theta, phi = sp.symbols("psi theta phi", real=True)
    p, q, r = sp.symbols("p q r", real=True)
    N = Frame("N")
    B = N.floating("B", [psi, theta, phi], [p, q, r])
    omega_from_rates = N.orient_body_fixed("B2", [psi, theta, phi], "zyx").omega
    back = omega_from_rates.xreplace(B.kinematic_equations)
    assert sp.simplify(back - sp.Matrix([p, q, r])) == sp.zeros(3, 1)


def test_point_velocities_are_derivatives_of_positions():
    x, y, z, s = sp.symbols("x y z s", real=True)
    psi, theta, phi = sp.symbols("psi theta phi", real=True)
    a, b, c = sp.symbols("a b c", real=True)
    N = Frame("N")
    B = N.orient_body_fixed("B", [psi, theta, phi], "zyx")
    O = Point.in_root("O", N, (x, y, z), [x, y, z])
    P = O.locate("P", (a + s, b, c * s**2), frame=B, coordinates=[s])   # slides along the body
    Q = P.locate("Q", (0, b, -c), frame=B)                                # fixed on the body
    coords = [x, y, z, psi, theta, phi, s]
    pairs = [(q, dot(q)) for q in coords]
    args = coords + [dot(q) for q in coords] + [a, b, c]
    for point in (P, Q):
        v_root = point.frame.dcm_root * point.velocity
        v_ref = time_derivative(point.position_root, pairs)
        assert v_root.shape == (3, 1)
        fn = sp.lambdify(args, [v_root, point.velocity_in(N), v_ref])
        for _ in range(5):
            v1, v2, v3 = fn(*RNG.uniform(-2, 2, len(args)))
            assert_close(v1, v3, rtol=1e-12)
            assert_close(v2, v3, rtol=1e-12)


# --------------------------------------------------------------------------------------------
# errors
# --------------------------------------------------------------------------------------------

def test_coordinate_without_speed_is_rejected():
    x, y, w = sp.symbols("x y w", real=True)
    with pytest.raises(CamberError, match=r"coordinate 'y' has neither a kinematic equation nor a speed"):
        System("bad", Frame("N"), [x, y], speeds=[dot(x), w])


def test_speed_count_mismatch_is_rejected():
    x, y = sp.symbols("x y", real=True)
    with pytest.raises(CamberError, match="2 coordinates but 1 speeds"):
        System("bad", Frame("N"), [x, y], speeds=[dot(x)])


def test_kinematic_equation_for_unknown_coordinate_is_rejected():
    x, y = sp.symbols("x y", real=True)
    with pytest.raises(CamberError, match="unknown coordinates: ydot"):
        System("bad", Frame("N"), [x], kinematic_equations={dot(y): x})


def _damped_mass(**damper):
    x = sp.Symbol("x", real=True)
    z_r, v_r = sp.symbols("z_r v_r", real=True)
    m, c = sp.symbols("m c", positive=True)
    N = Frame("N")
    system = System("damped", N, [x], inputs=[z_r, v_r])
    system.add(Particle("mass", m, Point.in_root("P", N, (x, 0, 0), [x])),
               Damper(c, x - z_r, name="road damper", **damper))
    return system, x, v_r, m, c


@pytest.mark.parametrize("method", [LagrangesMethod, NewtonEulerMethod])
def test_damper_on_input_needs_a_rate(method):
    system, *_ = _damped_mass()
    with pytest.raises(CamberError, match="damper 'road damper'.*input.*z_r.*rate"):
        method(system).form_equations()


@pytest.mark.parametrize("method", [LagrangesMethod, NewtonEulerMethod])
def test_damper_with_explicit_rate(method):
    x = sp.Symbol("x", real=True)
    v_r = sp.Symbol("v_r", real=True)
    system, x, v_r, m, c = _damped_mass(rate=dot(x) - v_r)
    M, f = method(system).form_equations()
    assert M == sp.Matrix([[m]])
    assert sp.expand(f[0] + c * (dot(x) - v_r)) == 0


def test_adding_unknown_item_is_rejected():
    system = System("s", Frame("N"), [sp.Symbol("x", real=True)])
    with pytest.raises(CamberError, match="cannot add"):
        system.add("not a body")
