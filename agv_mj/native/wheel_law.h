// The thesis's wheel-ground force law, shared by the MuJoCo plugin (wheel_law.c)
// and the compiled analytic engine (analytic.c). The numpy reference is
// agv_mj/vehicle/wheel_law.py; every function here is written with the same
// operations in the same order, so the twins agree bit for bit.
//
// Low-speed regularisation (docs/model.md): with eps = v_eps,
//   compact: |x| -> (x^2 + eps^2) / (2 eps) and sign(x) -> (x/eps)(3 - (x/eps)^2)/2
//            below eps, the thesis's law exactly from eps on;
//   smooth:  |x| -> sqrt(x^2 + eps^2), sign(x) -> x / sqrt(x^2 + eps^2) everywhere.

#ifndef AGV_MJ_WHEEL_LAW_H_
#define AGV_MJ_WHEEL_LAW_H_

#include <math.h>

enum { AGV_LAW_COMPACT = 0, AGV_LAW_SMOOTH = 1 };

// Regularised sign(x).
static inline double agv_sat(double x, double eps, int law) {
  if (law == AGV_LAW_SMOOTH) return x / sqrt(x * x + eps * eps);
  double z = x / eps;
  if (fabs(z) >= 1.0) return z > 0 ? 1.0 : -1.0;
  return 0.5 * z * (3.0 - z * z);
}

// Regularised |x|.
static inline double agv_soft_abs(double x, double eps, int law) {
  if (law == AGV_LAW_SMOOTH) return sqrt(x * x + eps * eps);
  double ax = fabs(x);
  return ax >= eps ? ax : (x * x + eps * eps) / (2.0 * eps);
}

// Slip angle atan(v_lat / |v_long|), |.| regularised.
static inline double agv_slip_angle(double v_long, double v_lat, double eps, int law) {
  return atan(v_lat / agv_soft_abs(v_long, eps, law));
}

// The tyre's side force: -C alpha (mu = 0, the thesis's), else the brush model's in the slip angle (vehicle/wheel_law.py
// lateral_force): with x = C |alpha| / (3 mu F_z): -C alpha (1 - x + x^2 / 3) for x < 1, -mu F_z sgn(alpha) beyond.
// Magic Formula where mf_C > 0: -mu F_z sin(C atan(B alpha - E (B alpha - atan(B alpha)))), B = C_alpha / (C mu F_z0).
static inline double agv_tyre_force(double alpha, double cornering, double fz, double mu, double mf_C, double mf_E, double fz0) {
  if (!(mu > 0.0)) return -cornering * alpha;
  if (mf_C > 0.0) {
    if (!(fz0 > 0.0)) return 0.0;  // no static load: no stiffness to scale (docs/limits.md)
    const double Ba = cornering / (mf_C * mu * fz0) * alpha;
    return -mu * (fz > 0.0 ? fz : 0.0) * sin(mf_C * atan(Ba - mf_E * (Ba - atan(Ba))));
  }
  const double sigma = alpha, cap = mu * fz;
  if (!(cap > 0.0)) return 0.0;
  const double x = cornering * fabs(sigma) / (3.0 * cap);
  if (x >= 1.0) return -copysign(cap, sigma);
  return -cornering * sigma * (1.0 - x + x * x / 3.0);
}

// The brush tyre under combined slip (vehicle/wheel_law.py combined_brush): s = |(C_k kappa, C_a alpha)| / (3 mu F_z), the force
// G (s_x, -s_y) with G = mu F_z (3 - 3 s + s^2) below the slide, mu F_z / s beyond; nothing without load.
static inline void agv_combined_brush(double kappa, double alpha, double C_kappa, double C_alpha, double fz, double mu, double* Fx, double* Fy) {
  const double cap = mu * (fz > 0.0 ? fz : 0.0);
  const double sx = cap > 0.0 ? C_kappa * kappa / (3.0 * cap) : 0.0, sy = cap > 0.0 ? C_alpha * alpha / (3.0 * cap) : 0.0;
  const double sn = sqrt(sx * sx + sy * sy);
  const double G = sn < 1.0 ? cap * (3.0 - 3.0 * sn + sn * sn) : cap / sn;
  *Fx = G * sx;
  *Fy = -G * sy;
}

// A Magic Formula tyre's longitudinal and combined-slip coefficients per wheel (vehicle/arrays.py mf_x): C_x, E_x, r_Bx1, r_Bx2,
// r_Cx1, r_Ex1, r_By1, r_By2, r_Cy1, r_Ey1.
#define AGV_MF_X 10

// A Magic Formula combined-slip weighting (vehicle/wheel_law.py _weight): cos(C atan(B s - E (B s - atan(B s)))), at least 0.
static inline double agv_mf_weight(double s, double B, double C, double E) {
  const double Bs = B * s;
  const double G = cos(C * atan(E == 0.0 ? Bs : Bs - E * (Bs - atan(Bs))));  // (E = 0: the same number, one atan fewer)
  return G > 0.0 ? G : 0.0;
}

// The Magic Formula tyre under combined slip (vehicle/wheel_law.py magic_formula_combined): F_x = G_xa F_x0, F_y = G_yk F_y0;
// x = C_x, E_x, r_Bx1, r_Bx2, r_Cx1, r_Ex1, r_By1, r_By2, r_Cy1, r_Ey1.
static inline void agv_mf_combined(double kappa, double alpha, double C_kappa, double C_alpha, double fz, double mu, double mf_C, double mf_E, double fz0,
                                   const double* x, double* Fx, double* Fy) {
  const double Fy0 = agv_tyre_force(alpha, C_alpha, fz, mu, mf_C, mf_E, fz0);
  double Fx0 = 0.0;
  if (fz0 > 0.0 && mu > 0.0 && x[0] > 0.0) {
    const double Bk = C_kappa / (x[0] * mu * fz0) * kappa;
    Fx0 = mu * (fz > 0.0 ? fz : 0.0) * sin(x[0] * atan(x[1] == 0.0 ? Bk : Bk - x[1] * (Bk - atan(Bk))));
  }
  const double bk = x[3] * kappa, ba = x[7] * alpha;  // cos(atan(b)) = 1 / sqrt(1 + b^2)
  *Fx = agv_mf_weight(alpha, x[2] / sqrt(1.0 + bk * bk), x[4], x[5]) * Fx0;
  *Fy = agv_mf_weight(kappa, x[6] / sqrt(1.0 + ba * ba), x[8], x[9]) * Fy0;
}

// A slipping wheel's tyre force (vehicle/wheel_law.py combined_force): the Magic Formula's where mf_C > 0, else the brush's.
static inline void agv_slip_force(double kappa, double alpha, double C_kappa, double C_alpha, double fz, double mu, double mf_C, double mf_E, double fz0,
                                  const double* mf_x, double* Fx, double* Fy) {
  if (mf_C > 0.0)
    agv_mf_combined(kappa, alpha, C_kappa, C_alpha, fz, mu, mf_C, mf_E, fz0, mf_x, Fx, Fy);
  else
    agv_combined_brush(kappa, alpha, C_kappa, C_alpha, fz, mu, Fx, Fy);
}

// Longitudinal slip (R omega - v_long) / |v_long|, |.| regularised as in the slip angle.
static inline double agv_slip_ratio(double omega, double v_long, double radius, double eps, int law) {
  return (radius * omega - v_long) / agv_soft_abs(v_long, eps, law);
}

// The share of the brake torque an ideal anti-lock brake applies (vehicle/wheel_law.py abs_release): with the braking slip
// s = -kappa sat(v_long) (the wheel slower than the ground), 1 up to s = abs_slip, linearly to 0 at twice it; 1 for a wheel
// that spins faster than the ground (s <= 0) and without anti-lock (abs_slip 0).
static inline double agv_abs_release(double kappa, double v_long, double abs_slip, double eps, int law) {
  if (!(abs_slip > 0.0)) return 1.0;
  const double s = -kappa * agv_sat(v_long, eps, law);
  const double share = 2.0 - (s > 0.0 ? s : 0.0) / abs_slip;
  return share < 0.0 ? 0.0 : (share > 1.0 ? 1.0 : share);
}

// Brake torque on the wheel: -|T_b| sat(omega).
static inline double agv_brake_torque(double brake, double omega, double eps_omega, int law) { return -fabs(brake) * agv_sat(omega, eps_omega, law); }

// The friction coefficient at the world point (x, y) (vehicle/wheel_law.py floor_mu): the first of npatch rows [X_min, X_max,
// Y_min, Y_max, mu] that holds it gives its mu to a friction-limited tyre (mu > 0); else mu.
static inline double agv_floor_mu(double x, double y, double mu, int npatch, const double* patch) {
  if (!(mu > 0.0)) return mu;
  for (int k = 0; k < npatch; k++) {
    const double* p = patch + 5 * k;
    if (x >= p[0] && x < p[1] && y >= p[2] && y < p[3]) return p[4];
  }
  return mu;
}

// Lateral force: the tyre's plus Coulomb side friction -k_cn F_z sat(v_lat).
static inline double agv_lateral_force(double alpha, double cornering, double v_lat, double fz, double k_cn, double mu, double mf_C, double mf_E,
                                        double fz0, double eps, int law) {
  return agv_tyre_force(alpha, cornering, fz, mu, mf_C, mf_E, fz0) + -k_cn * fz * agv_sat(v_lat, eps, law);
}

// Rolling resistance -k1 (1 + k2 |v|) F_z sat(v_long).
static inline double agv_rolling_force(double v_long, double speed, double fz, double k1, double k2, double eps, int law) {
  return -(k1 * (1.0 + k2 * fabs(speed))) * fz * agv_sat(v_long, eps, law);
}

// Drive force at the contact of a current-driven DC motor (thesis eq. 4.13):
// (N / R) (K_T I - D N omega - T_f sat(N omega)); the rotor inertia is an added mass.
static inline double agv_motor_force(double current, double omega, double radius, double K_T, double N, double D, double T_f, double eps_omega, int law) {
  return (N / radius) * (K_T * current - D * N * omega - T_f * agv_sat(N * omega, eps_omega, law));
}

// Armature current of a voltage-driven motor, inductance neglected.
static inline double agv_voltage_to_current(double voltage, double omega, double N, double k_e, double resistance) {
  return (voltage - k_e * N * omega) / resistance;
}

// Steering servo: kp (target - angle) - kv rate, clipped to +-limit.
static inline double agv_servo_torque(double target, double angle, double rate, double kp, double kv, double limit) {
  double tau = kp * (target - angle) - kv * rate;
  return tau > limit ? limit : (tau < -limit ? -limit : tau);
}

#endif  // AGV_MJ_WHEEL_LAW_H_
