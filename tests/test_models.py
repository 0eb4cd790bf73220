"""Tests for suspension_helpers.models against the paper's equations, typed here.

* eq. (2.7) and (2.11) entry by entry (2.11 with the typo corrected, docs/decisions.md §1: the x14dot
  line has ``+b*Ksr*x3 + b*Csr*x4`` and x4dot has ``+b*Ksr*x11``), with distinct front and rear
  values so that sign and index errors show;
* the PID terms of docs/decisions.md §4 (Fa = -(Kp s + Ki int s + Kd s'), +Fa on the body corner,
  -Fa on the wheel), typed by hand;
* undamped natural frequencies (analytic for the quarter car, M^-1 K from eq. 2.9 for the
  full car);
* the invariant point of the quarter car at omega = sqrt(kt/mu) (with ct = 0);
* validation of the design variables.
"""
from __future__ import annotations

import numpy as np
import pytest

from suspension_helpers import FullCarParameters, QuarterCarParameters, full_car, quarter_car

CORNERS = ("fl", "fr", "rl", "rr")
LOWER = np.array([15000.0, 400.0, 1.0, 1.0, 1.0])
UPPER = np.array([80000.0, 5500.0, 150000.0, 150000.0, 150000.0])

# Distinct values everywhere (front != rear, a != b, no value equal to Table 2's).
QC = QuarterCarParameters(ms=360.0, mu=47.0, ks=31000.0, cs=1300.0, kt=210000.0, ct=9.0)
FC = FullCarParameters(ms=1430.0, mu=53.0, ksf=33000.0, ksr=41000.0, csf=1250.0, csr=1730.0,
                       kt=205000.0, ct=7.0, ixx=510.0, iyy=2350.0, a=1.25, b=1.65, w=1.55)


# ---------------------------------------------------------------------------------------------
# matrices typed from the paper

def paper_qc_matrices(p):
    """Eq. (2.7): A (5x5) and B (5x2), inputs [Zr_dot, Fa]."""
    ms, mu, ks, cs, kt, ct = p.ms, p.mu, p.ks, p.cs, p.kt, p.ct
    A = np.array([
        [0, 1, 0, 0, 0],
        [-ks / ms, -cs / ms, ks / ms, cs / ms, 0],
        [0, 0, 0, 1, 0],
        [ks / mu, cs / mu, -(ks + kt) / mu, -(cs + ct) / mu, kt / mu],
        [0, 0, 0, 0, 0],
    ])
    B = np.array([[0, 0], [0, 1 / ms], [0, 0], [ct / mu, -1 / mu], [1, 0]])
    return A, B


def paper_fc_matrices(p):
    """Eq. (2.11), corrected; 1-based indices as printed. Inputs [Zr_dot fl..rr, Fa fl..rr]."""
    Ms, Mu, Ksf, Ksr, Csf, Csr = p.ms, p.mu, p.ksf, p.ksr, p.csf, p.csr
    Kt, Ct, Ixx, Iyy, a, b, w = p.kt, p.ct, p.ixx, p.iyy, p.a, p.b, p.w
    A = np.zeros((19, 19))                          # index 0 unused
    B = np.zeros((19, 9))

    def row(i, scale, terms):
        for j, v in terms.items():
            A[i, j] += scale * v

    for i in (1, 3, 5, 7, 9, 11, 13):
        A[i, i + 1] = 1.0
    row(2, 1 / Ms, {1: -2 * (Ksf + Ksr), 2: -2 * (Csf + Csr), 3: 2 * (a * Ksf - b * Ksr),
                    4: 2 * (a * Csf - b * Csr), 7: Ksf, 8: Csf, 9: Ksf, 10: Csf,
                    11: Ksr, 12: Csr, 13: Ksr, 14: Csr})
    row(4, 1 / Iyy, {1: 2 * (a * Ksf - b * Ksr), 2: 2 * (a * Csf - b * Csr),
                     3: -2 * (a ** 2 * Ksf + b ** 2 * Ksr), 4: -2 * (a ** 2 * Csf + b ** 2 * Csr),
                     7: -a * Ksf, 8: -a * Csf, 9: -a * Ksf, 10: -a * Csf,
                     11: +b * Ksr, 12: b * Csr, 13: b * Ksr, 14: b * Csr})   # '+' restored
    row(6, 1 / (2 * Ixx), {5: -w ** 2 * (Ksf + Ksr), 6: -w ** 2 * (Csf + Csr),
                           7: w * Ksf, 8: w * Csf, 9: -w * Ksf, 10: -w * Csf,
                           11: w * Ksr, 12: w * Csr, 13: -w * Ksr, 14: -w * Csr})
    row(8, 1 / Mu, {1: Ksf, 2: Csf, 3: -a * Ksf, 4: -a * Csf, 5: w / 2 * Ksf, 6: w / 2 * Csf,
                    7: -(Ksf + Kt), 8: -(Csf + Ct), 15: Kt})
    row(10, 1 / Mu, {1: Ksf, 2: Csf, 3: -a * Ksf, 4: -a * Csf, 5: -w / 2 * Ksf,
                     6: -w / 2 * Csf, 9: -(Ksf + Kt), 10: -(Csf + Ct), 16: Kt})
    row(12, 1 / Mu, {1: Ksr, 2: Csr, 3: b * Ksr, 4: b * Csr, 5: w / 2 * Ksr, 6: w / 2 * Csr,
                     11: -(Ksr + Kt), 12: -(Csr + Ct), 17: Kt})
    row(14, 1 / Mu, {1: Ksr, 2: Csr, 3: b * Ksr, 4: b * Csr,            # typo corrected
                     5: -w / 2 * Ksr, 6: -w / 2 * Csr, 13: -(Ksr + Kt), 14: -(Csr + Ct),
                     18: Kt})
    # road velocity inputs (columns 1..4): tyre damper and the road states
    for c, (vel_row, road_row) in enumerate(((8, 15), (10, 16), (12, 17), (14, 18)), start=1):
        B[vel_row, c] = Ct / Mu
        B[road_row, c] = 1.0
    # actuator force per corner (columns 5..8), docs/decisions.md §4: +Fa on the body corner
    # (eq. 2.12 lever arms), -Fa on the wheel
    pitch_arm = {1: -a, 2: -a, 3: b, 4: b}
    roll_arm = {1: w / 2, 2: -w / 2, 3: w / 2, 4: -w / 2}
    for c in range(1, 5):
        B[2, 4 + c] = 1 / Ms
        B[4, 4 + c] = pitch_arm[c] / Iyy
        B[6, 4 + c] = roll_arm[c] / Ixx
        B[6 + 2 * c, 4 + c] = -1 / Mu
    return A[1:, 1:], B[1:, 1:]


def test_quarter_car_passive_matrices_match_eq_2_7():
    system = quarter_car(QC)
    A, B = paper_qc_matrices(QC)
    assert system.state_names == ["zs", "zs_dot", "zu", "zu_dot", "zr_qc"]
    assert system.input_names == ["zr_dot_qc", "f_ext_qc"]
    assert system.A.shape == (1, 5, 5) and system.B.shape == (1, 5, 2)
    np.testing.assert_allclose(system.A[0], A, rtol=1e-14, atol=0)
    np.testing.assert_allclose(system.B[0], B, rtol=1e-14, atol=0)
    assert not system.active


def test_quarter_car_pid_matrices_by_hand():
    kp, ki, kd = 12225.0, 22241.0, 841.7
    system = quarter_car(QC, kp=kp, ki=ki, kd=kd)
    ms, mu, ks, cs, kt, ct = QC.ms, QC.mu, QC.ks, QC.cs, QC.kt, QC.ct
    # states zs, zs', zu, zu', zr, I ; Fa = -(kp (zs - zu) + ki I + kd (zs' - zu'))
    A = np.array([
        [0, 1, 0, 0, 0, 0],
        [-(ks + kp) / ms, -(cs + kd) / ms, (ks + kp) / ms, (cs + kd) / ms, 0, -ki / ms],
        [0, 0, 0, 1, 0, 0],
        [(ks + kp) / mu, (cs + kd) / mu, -(ks + kp + kt) / mu, -(cs + kd + ct) / mu, kt / mu,
         ki / mu],
        [0, 0, 0, 0, 0, 0],
        [1, 0, -1, 0, 0, 0],
    ])
    B = np.array([[0, 0], [0, 1 / ms], [0, 0], [ct / mu, -1 / mu], [1, 0], [0, 0]])
    assert system.state_names[-1] == "int_travel_qc" and system.active
    np.testing.assert_allclose(system.A[0], A, rtol=1e-14, atol=0)
    np.testing.assert_allclose(system.B[0], B, rtol=1e-14, atol=0)
    C, D = system.outputs["force_qc"]
    np.testing.assert_allclose(C[0], [-kp, -kd, kp, kd, 0, -ki], rtol=1e-15)
    np.testing.assert_array_equal(D[0], [0, 1])                # external force adds on
    C, D = system.outputs["travel_qc"]
    np.testing.assert_array_equal(C[0], [1, 0, -1, 0, 0, 0])
    C, D = system.outputs["tyre_deflection_qc"]
    np.testing.assert_array_equal(C[0], [0, 0, 1, 0, -1, 0])
    C, D = system.outputs["zs_acc"]
    np.testing.assert_allclose(C[0], A[1], rtol=1e-14)
    np.testing.assert_allclose(D[0], B[1], rtol=1e-14)
    # jerk = d/dt (zs_acc) with the input held: row_acc @ [A | B]
    C, D = system.outputs["zs_jerk"]
    np.testing.assert_allclose(C[0], A[1] @ A, rtol=1e-12)
    np.testing.assert_allclose(D[0], A[1] @ B, rtol=1e-12)


@pytest.mark.parametrize("params", [FC, FullCarParameters.from_table(),
                                    FullCarParameters.from_table(rear_spring="38000")],
                         ids=["distinct", "table2_3800", "table2_38000"])
def test_full_car_passive_matrices_match_eq_2_11(params):
    system = full_car(params)
    A, B = paper_fc_matrices(params)
    expected_states = (["z", "z_dot", "theta", "theta_dot", "phi", "phi_dot"]
                       + [s for c in CORNERS for s in (f"zu_{c}", f"zu_{c}_dot")]
                       + [f"zr_{c}" for c in CORNERS])
    assert system.state_names == expected_states
    assert system.input_names == [f"zr_dot_{c}" for c in CORNERS] + [f"f_ext_{c}"
                                                                      for c in CORNERS]
    assert system.A.shape == (1, 18, 18) and system.B.shape == (1, 18, 8)
    scale = np.abs(A).max()
    for i in range(18):
        for j in range(18):
            assert system.A[0, i, j] == pytest.approx(A[i, j], rel=1e-13, abs=1e-15 * scale), \
                f"A[x{i + 1}dot, x{j + 1}]"
        for j in range(8):
            assert system.B[0, i, j] == pytest.approx(B[i, j], rel=1e-13, abs=1e-15), \
                f"B[x{i + 1}dot, u{j + 1}]"


def test_full_car_output_rows_follow_eq_2_12():
    system = full_car(FC)
    a, b, h = FC.a, FC.b, FC.w / 2
    body = {"fl": (1, -a, h), "fr": (1, -a, -h), "rl": (1, b, h), "rr": (1, b, -h)}
    for i, c in enumerate(CORNERS):
        zs = np.zeros(18)
        zs[[0, 2, 4]] = body[c]
        np.testing.assert_allclose(system.outputs[f"zs_{c}"][0][0], zs, rtol=1e-15)
        travel = zs.copy()
        travel[6 + 2 * i] = -1.0
        np.testing.assert_allclose(system.outputs[f"travel_{c}"][0][0], travel, rtol=1e-15)
        tyre = np.zeros(18)
        tyre[6 + 2 * i] = 1.0
        tyre[14 + i] = -1.0
        np.testing.assert_array_equal(system.outputs[f"tyre_deflection_{c}"][0][0], tyre)
        force_c, force_d = system.outputs[f"force_{c}"]
        assert np.all(force_c == 0)                               # passive: no feedback
        np.testing.assert_array_equal(force_d[0], np.eye(8)[4 + i])


def test_full_car_pid_terms_by_hand():
    """Equal gains on an axle and Ki = 0 act exactly like stiffer springs and dampers."""
    kp = np.array([9000.0, 9000.0, 14000.0, 14000.0])
    kd = np.array([700.0, 700.0, 300.0, 300.0])
    active = full_car(FC, kp=kp, ki=0.0, kd=kd)
    stiffer = full_car(FC.replace(ksf=FC.ksf + 9000, ksr=FC.ksr + 14000, csf=FC.csf + 700,
                                  csr=FC.csr + 300))
    np.testing.assert_allclose(active.A[0, :18, :18], stiffer.A[0], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(active.B[0, :18], stiffer.B[0], rtol=1e-13, atol=0)


def test_full_car_integral_states_by_hand():
    ki = np.array([7261.0, 12257.0, 11848.0, 17675.0])
    kp = np.array([28001.0, 6793.0, 28162.0, 38241.0])
    kd = np.array([3587.0, 6802.0, 6694.0, 1673.0])
    system = full_car(FC, kp=kp, ki=ki, kd=kd)
    assert system.A.shape == (1, 22, 22) and system.B.shape == (1, 22, 8)
    assert system.state_names[18:] == [f"int_travel_{c}" for c in CORNERS]
    a, b, h = FC.a, FC.b, FC.w / 2
    pitch_arm = np.array([-a, -a, b, b])
    roll_arm = np.array([h, -h, h, -h])
    A = system.A[0]
    for c in range(4):
        col = np.zeros(22)            # generalised force of -ki * int(s_c)
        col[1] = -ki[c] / FC.ms
        col[3] = -ki[c] * pitch_arm[c] / FC.iyy
        col[5] = -ki[c] * roll_arm[c] / FC.ixx
        col[7 + 2 * c] = +ki[c] / FC.mu
        np.testing.assert_allclose(A[:, 18 + c], col, rtol=1e-14, atol=0)
        row = np.zeros(22)            # d/dt int(s_c) = s_c = zs_c - zu_c
        row[[0, 2, 4]] = [1.0, pitch_arm[c], roll_arm[c]]
        row[6 + 2 * c] = -1.0
        np.testing.assert_allclose(A[18 + c], row, rtol=1e-15)
        force = -(kp[c] * row + kd[c] * np.roll(row, 1))
        force[18:] = 0
        force[18 + c] = -ki[c]
        np.testing.assert_allclose(system.outputs[f"force_{CORNERS[c]}"][0][0], force,
                                   rtol=1e-14)
    # per-corner gains act on their own corner only: the fr stiffness term of x2dot
    np.testing.assert_allclose(A[1, 8], (FC.ksf + kp[1]) / FC.ms, rtol=1e-14)
    np.testing.assert_allclose(A[1, 9], (FC.csf + kd[1]) / FC.ms, rtol=1e-14)


# ---------------------------------------------------------------------------------------------
# undamped natural frequencies

# Real vehicles beside Table 2's car (issue 22: a range stops nonsense, not vehicles): the
# CTMS bus benchmark (University of Michigan "Control Tutorials for MATLAB": m1 2500 kg,
# m2 320 kg, k1 80000 N/m, b1 350 N s/m, k2 500000 N/m, b2 15020 N s/m), a heavy truck's
# drive axle (typical values: dual tyres on a tandem axle), a motorcycle and a race car.
PUBLISHED_VEHICLES = {
    "ctms_bus": dict(ms=2500.0, mu=320.0, ks=80000.0, cs=350.0, kt=500000.0, ct=15020.0),
    "heavy_truck": dict(ms=4500.0, mu=1100.0, ks=1.0e6, cs=15000.0, kt=3.5e6, ct=3000.0),
    "motorcycle": dict(ms=100.0, mu=15.0, ks=20000.0, cs=1500.0, kt=150000.0, ct=0.0),
    "race_car": dict(ms=200.0, mu=30.0, ks=2.0e5, cs=5000.0, kt=3.0e5, ct=100.0),
}


@pytest.mark.parametrize("params", [QuarterCarParameters.from_table(), QC,
                                    *(QuarterCarParameters.from_table(**v)
                                      for v in PUBLISHED_VEHICLES.values())],
                         ids=["table2", "distinct", *PUBLISHED_VEHICLES])
def test_quarter_car_undamped_frequencies(params):
    p = params.replace(cs=0.0, ct=0.0)
    ms, mu, ks, kt = p.ms, p.mu, p.ks, p.kt
    # det(K - w^2 M) = ms mu w^4 - (ms (ks + kt) + mu ks) w^2 + ks kt = 0
    qa, qb, qc = ms * mu, -(ms * (ks + kt) + mu * ks), ks * kt
    disc = np.sqrt(qb ** 2 - 4 * qa * qc)
    omega = np.sqrt(np.array([(-qb - disc) / (2 * qa), (-qb + disc) / (2 * qa)]))
    eig = quarter_car(p).eigenvalues()[0]
    assert eig.shape == (4,)
    assert np.abs(eig.real).max() < 1e-9 * omega.max()
    np.testing.assert_allclose(np.sort(eig.imag), [-omega[1], -omega[0], omega[0], omega[1]],
                               rtol=1e-10)
    # the body mode lies below the ride frequency sqrt(RR/ms) (1.4129 Hz for Table 2; the
    # wheel's mass can only lower it), and within 1 % of it where the tyre is much stiffer
    # than the spring (a road car; not the race car, whose spring is two thirds of its tyre)
    ride = np.sqrt(ks * kt / (ks + kt) / ms) / (2 * np.pi)
    assert omega[0] / (2 * np.pi) < ride
    if ks / kt <= 0.3:
        assert 0.99 * ride < omega[0] / (2 * np.pi)


def paper_fc_mass_stiffness(p):
    """M and K over q = [Z, theta, phi, Zu_fl, Zu_fr, Zu_rl, Zu_rr], typed from eq. (2.9)."""
    Ms, Mu, Ksf, Ksr, Kt, Ixx, Iyy, a, b, w = (p.ms, p.mu, p.ksf, p.ksr, p.kt, p.ixx, p.iyy,
                                               p.a, p.b, p.w)
    M = np.diag([Ms, Iyy, Ixx, Mu, Mu, Mu, Mu])
    # M q'' = -K q; each row is minus the displacement terms of one line of eq. (2.9)
    K = -np.array([
        [-(2 * Ksf + 2 * Ksr), 2 * a * Ksf - 2 * b * Ksr, 0, Ksf, Ksf, Ksr, Ksr],
        [2 * a * Ksf - 2 * b * Ksr, -(2 * a ** 2 * Ksf + 2 * b ** 2 * Ksr), 0,
         -a * Ksf, -a * Ksf, b * Ksr, b * Ksr],
        [0, 0, -0.25 * w ** 2 * (2 * Ksf + 2 * Ksr),
         0.5 * w * Ksf, -0.5 * w * Ksf, 0.5 * w * Ksr, -0.5 * w * Ksr],
        [Ksf, -a * Ksf, 0.5 * w * Ksf, -(Ksf + Kt), 0, 0, 0],
        [Ksf, -a * Ksf, -0.5 * w * Ksf, 0, -(Ksf + Kt), 0, 0],
        [Ksr, b * Ksr, 0.5 * w * Ksr, 0, 0, -(Ksr + Kt), 0],
        [Ksr, b * Ksr, -0.5 * w * Ksr, 0, 0, 0, -(Ksr + Kt)],
    ])
    return M, K


@pytest.mark.parametrize("params", [FullCarParameters.from_table(), FC,
                                    FullCarParameters.from_table(rear_spring="38000")],
                         ids=["table2_3800", "distinct", "table2_38000"])
def test_full_car_undamped_frequencies(params):
    p = params.replace(csf=0.0, csr=0.0, ct=0.0)
    M, K = paper_fc_mass_stiffness(p)
    assert np.allclose(K, K.T)
    omega2 = np.linalg.eigvals(np.linalg.solve(M, K)).real
    want = np.sort(np.repeat(np.sqrt(omega2), 2))
    eig = full_car(p).eigenvalues()[0]
    assert eig.shape == (14,)
    assert np.abs(eig.real).max() < 1e-8 * want.max()
    np.testing.assert_allclose(np.sort(np.abs(eig)), want, rtol=1e-9)


# ---------------------------------------------------------------------------------------------
# invariant point

def frequency_response(system, i, omega, output, input_index):
    """Complex gain of ``output`` per unit road *displacement* at omega (rad/s)."""
    A, B = system.A[i], system.B[i]
    C, D = system.outputs[output]
    n = A.shape[0]
    x = np.linalg.solve(1j * omega * np.eye(n) - A, B[:, input_index])
    per_velocity = C[i] @ x + D[i, input_index]
    return 1j * omega * per_velocity                          # Zr_dot = j omega Zr


def test_quarter_car_invariant_point():
    """With ct = 0, at omega = sqrt(kt/mu) the wheel's inertia cancels the tyre spring, so the
    whole suspension force is kt Zr and Zs''/Zr = kt/ms for every Cs, Ks and every PID."""
    p = QuarterCarParameters.from_table(ct=0.0)
    rng = np.random.default_rng(42)
    X = LOWER + (UPPER - LOWER) * rng.random((12, 5))
    omega = np.sqrt(p.kt / p.mu)
    systems = [quarter_car(p), quarter_car(p, cs=3000.0), quarter_car(p, ks=60000.0, cs=400.0),
               quarter_car(p, ks=X[:, 0], cs=X[:, 1], kp=X[:, 2], ki=X[:, 3], kd=X[:, 4])]
    values = []
    for system in systems:
        for i in range(system.n_designs):
            h = frequency_response(system, i, omega, "zs_acc", 0)
            assert abs(h) == pytest.approx(p.kt / p.ms, rel=1e-9)
            assert h.real == pytest.approx(p.kt / p.ms, rel=1e-9)      # in phase, even
            # a different frequency discriminates between the designs (the test can fail)
            values.append(abs(frequency_response(system, i, 0.7 * omega, "zs_acc", 0)))
    assert np.ptp(values) > 0.1 * np.mean(values)


def test_full_car_invariant_point():
    """The same cancellation per wheel: at omega = sqrt(kt/mu) (ct = 0) a road input at one
    wheel pushes the body with exactly kt Zr at that corner, whatever the suspension."""
    p = FC.replace(ct=0.0)
    omega = np.sqrt(p.kt / p.mu)
    a, b, h = p.a, p.b, p.w / 2
    arms = {"fl": (-a, h), "fr": (-a, -h), "rl": (b, h), "rr": (b, -h)}
    for system in (full_car(p), full_car(p, kp=[28001, 6793, 28162, 38241],
                                         ki=[7261, 12257, 11848, 17675],
                                         kd=[3587, 6802, 6694, 1673])):
        for c_index, c in enumerate(CORNERS):
            pitch_arm, roll_arm = arms[c]
            got = [frequency_response(system, 0, omega, name, c_index)
                   for name in ("z_acc", "theta_acc", "phi_acc")]
            want = [p.kt / p.ms, p.kt * pitch_arm / p.iyy, p.kt * roll_arm / p.ixx]
            np.testing.assert_allclose(got, want, rtol=1e-8)


# ---------------------------------------------------------------------------------------------
# design arrays and validation

def test_design_arrays_are_stacked():
    ks = np.array([20000.0, 35000.0, 50000.0])
    system = quarter_car(QC, ks=ks, kp=[1.0, 2.0, 3.0], ki=5.0)
    assert system.n_designs == 3
    for i in range(3):
        A, _ = paper_qc_matrices(QC.replace(ks=ks[i]))
        single = quarter_car(QC, ks=ks[i], kp=float(i + 1), ki=5.0)
        np.testing.assert_array_equal(system.design(i).A, single.A)
        # the passive part is eq. (2.7) with this Ks plus Kp
        np.testing.assert_allclose(system.A[i, 1, 0], A[1, 0] - (i + 1) / QC.ms, rtol=1e-14)
    fc = full_car(FC, ksf=[30000.0, 40000.0], kp=np.array([[1, 2, 3, 4], [5, 6, 7, 8.0]]))
    assert fc.n_designs == 2
    np.testing.assert_array_equal(fc.designs["kp"], [[1, 2, 3, 4], [5, 6, 7, 8]])
    np.testing.assert_array_equal(fc.designs["ksf"], [30000.0, 40000.0])
    np.testing.assert_array_equal(fc.designs["ki"], np.zeros((2, 4)))
    scalar = full_car(FC, kp=1000.0)
    np.testing.assert_array_equal(scalar.designs["kp"], [[1000.0] * 4])


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(ks=-1.0), r"'ks' must be in \[100, 1e7\] N/m; got \[-1.0\]"),
    (dict(ks=0.0), r"'ks' must be in \[100, 1e7\] N/m"),
    (dict(ks=[30000.0, -2.0]), r"'ks' must be in .*; got \[-2.0\]"),
    (dict(cs=-3.0), r"'cs' must be in \[0, 1e6\] N s/m"),
    (dict(kd=-5.0), r"'kd' must be in \[0, 1e6\] N s/m; got \[-5.0\]"),
    (dict(kp=[1.0, -1.0]), r"'kp' must be in \[0, 1e6\] N/m"),
    (dict(kp=6.8e29), r"'kp' must be in \[0, 1e6\] N/m; got \[6.8e\+29\]"),
    (dict(ki=np.nan), r"'ki' must be in \[0, 1e6\] N/\(m s\); got \[nan\]"),
    (dict(ks=np.inf), r"'ks' must be in .*; got \[inf\]"),
    (dict(ks=True), r"'ks' must be a number or an array of numbers; got True"),
    (dict(kp="12"), r"'kp' must be a number or an array of numbers; got '12'"),
    (dict(cs=[[1.0, 2.0]]), r"'cs' must be a scalar or a 1-D array"),
    (dict(ks=[20000.0, 30000.0], cs=[1.0, 2.0, 3.0]), r"disagree on the number of designs"),
    (dict(ks=[20000.0, 30000.0], kp=[1.0, 2.0, 3.0]), r"disagree.*'kp': 3"),
])
def test_quarter_car_rejects_bad_designs(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        quarter_car(**kwargs)


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(ksr=-1.0), r"'ksr' must be in \[100, 1e7\] N/m"),
    (dict(csf=-0.5), r"'csf' must be in \[0, 1e6\] N s/m"),
    (dict(kp=[1.0, 2.0, 3.0]), r"'kp' must hold one value per corner \(4\)"),
    (dict(ki=np.ones((2, 3))), r"'ki' must have shape \(N, 4\)"),
    (dict(kd=np.ones((2, 4, 1))), r"'kd' must have shape \(N, 4\)"),
    (dict(kd=[1.0, 2.0, -3.0, 4.0]), r"'kd' must be in \[0, 1e6\] N s/m; got \[-3.0\]"),
    (dict(kp=[1.0, np.nan, 1.0, 1.0]), r"'kp' must be in .*; got \[nan\]"),
    (dict(ksf=[30000.0, 40000.0], kp=np.ones((3, 4))), r"disagree on the number of designs"),
])
def test_full_car_rejects_bad_designs(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        full_car(**kwargs)


def test_cs_zero_and_zero_gains_are_allowed():
    assert quarter_car(cs=0.0).A.shape == (1, 5, 5)
    assert quarter_car(kp=0.0, ki=0.0, kd=0.0).active             # any gain given => active
    assert full_car(csf=0.0, csr=0.0).A.shape == (1, 18, 18)


def test_unknown_output_names_are_rejected():
    system = full_car()
    with pytest.raises(ValueError, match=r"unknown output\(s\) \['travel_qc'\]"):
        system.output_matrices(["z", "travel_qc"])
    C, D = system.output_matrices(["z", "travel_fl"])
    assert C.shape == (1, 2, 18) and D.shape == (1, 2, 8)


def test_design_with_negative_or_out_of_range_index():
    """Regression (fixed): LinearSystem.design(i) promises "the i-th design alone,
    as a LinearSystem with N = 1", but slices ``slice(i, i + 1)``: design(-1) gives slice(-1, 0)
    and so an EMPTY system (N = 0), and design(N) is silently empty instead of an IndexError."""
    system = quarter_car(ks=[30000.0, 40000.0, 50000.0])
    last = system.design(-1)
    assert last.n_designs == 1
    np.testing.assert_array_equal(last.A, system.design(2).A)
    with pytest.raises(IndexError):
        system.design(3)
