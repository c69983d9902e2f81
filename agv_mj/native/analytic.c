// The compiled analytic engine (analytic.h): the right-hand side of the
// thesis's vehicle model and its RK4 / Dormand-Prince integrators, one
// vehicle per call; batches run as calls on several threads.
//
// The wheel law is wheel_law.h, the same source the MuJoCo plugin compiles.
// Each function follows its numpy twin (agv_mj/analytic/model.py and
// integrate.py) step for step; the twins agree to rounding (1e-12 relative,
// tests/test_compiled.py), not bit for bit: sums run in another order.

#include "analytic.h"

#include <math.h>
#include <string.h>

#include "state_index.h"
#include "wheel_law.h"


// ------------------------------------------------------------------ inputs

double agv_signal_value(const agv_signal* g, double t) {
  const double* p = g->p;
  switch (g->kind) {
    case AGV_SIG_CONSTANT:
      return p[0];
    case AGV_SIG_STEP:
      return t < p[0] ? p[1] : p[2];
    case AGV_SIG_RAMP: {
      double s = (t - p[0]) / (p[1] - p[0]);
      s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
      return p[2] + s * (p[3] - p[2]);
    }
    case AGV_SIG_TABLE: {  // numpy.interp
      const double *x = g->tt, *y = g->tv;
      int n = g->ntab;
      if (n <= 0) return 0.0;
      if (!(t >= x[0])) return t < x[0] ? y[0] : t;  // NaN passes through
      if (t >= x[n - 1]) return y[n - 1];
      int lo = 0, hi = n - 1;  // x[lo] <= t < x[hi]
      while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (x[mid] <= t) lo = mid;
        else hi = mid;
      }
      double slope = (y[hi] - y[lo]) / (x[hi] - x[lo]);
      return slope * (t - x[lo]) + y[lo];
    }
    case AGV_SIG_SINE: {
      double w = 2.0 * M_PI * p[1];
      double v = p[3] + p[0] * sin(w * t + p[2]);
      return t < p[4] ? p[3] : v;
    }
    default:
      return 0.0;
  }
}

// The right derivative of a signal at t (signals.py Signal.rate): a step's jump is an impulse, not a rate.
double agv_signal_rate(const agv_signal* g, double t) {
  const double* p = g->p;
  switch (g->kind) {
    case AGV_SIG_RAMP:
      return t >= p[0] && t < p[1] ? (p[3] - p[2]) / (p[1] - p[0]) : 0.0;
    case AGV_SIG_TABLE: {
      const double *x = g->tt, *y = g->tv;
      int n = g->ntab;
      if (n < 2 || !(t >= x[0]) || t >= x[n - 1]) return 0.0;
      int lo = 0, hi = n - 1;  // x[lo] <= t < x[hi]
      while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (x[mid] <= t) lo = mid;
        else hi = mid;
      }
      return (y[hi] - y[lo]) / (x[hi] - x[lo]);
    }
    case AGV_SIG_SINE: {
      double w = 2.0 * M_PI * p[1];
      return t < p[4] ? 0.0 : p[0] * w * cos(w * t + p[2]);
    }
    default:
      return 0.0;
  }
}

// The steering angles' rates at t; returns whether any is non-zero.
static int steer_rates(const agv_model* m, const agv_schedule* s, double t, double* rate) {
  int any = 0;
  for (int i = 0; i < m->n; i++) {
    rate[i] = m->is_ideal[i] ? agv_signal_rate(s->steer + i, t) : 0.0;
    any |= rate[i] != 0.0;
  }
  return any;
}

void agv_inputs(const agv_model* m, const agv_schedule* s, double t, double* steer, double* current, double* voltage) {
  for (int i = 0; i < m->n; i++) {
    steer[i] = agv_signal_value(s->steer + i, t);
    current[i] = agv_signal_value(s->current + i, t);
    voltage[i] = agv_signal_value(s->voltage + i, t);
  }
}

// The brake torques at t (0 without brakes).
static void brakes(const agv_model* m, const agv_schedule* s, double t, double* brake) {
  for (int i = 0; i < m->n; i++) brake[i] = s->brake ? agv_signal_value(s->brake + i, t) : 0.0;
}

// The last double before t: a step ending at t sees the inputs' left limit.
static double just_before(double t) { return nextafter(t, -INFINITY); }

// -------------------------------------------------------------- geometry

// Headings and contact points of every unit. A unit whose heading is fixed or
// commanded is recomputed only when its steering input changes (a run keeps one
// Geometry: inputs change at their jumps, not every stage); state units always.
typedef struct {
  double psi[AGV_MAX_UNITS], c[AGV_MAX_UNITS], s[AGV_MAX_UNITS];
  double ox[AGV_MAX_UNITS], oy[AGV_MAX_UNITS], px[AGV_MAX_UNITS], py[AGV_MAX_UNITS];
  // The wheel centre (its mass): the contact point but on an exactly read Type B column.
  double mx[AGV_MAX_UNITS], my[AGV_MAX_UNITS], mpx[AGV_MAX_UNITS], mpy[AGV_MAX_UNITS];
  double sd[AGV_MAX_UNITS];  // sin(delta) of an exactly read Type B column (its axle's a_z = -sin(lambda) sin(delta)), else 0
  double psidot[AGV_MAX_UNITS];
  double steer[AGV_MAX_UNITS];  // the steering input the headings are for
  int col[AGV_MAX_UNITS];       // column of the unit's own rate in w, -1: none
  int valid;
} Geometry;

static void place(const agv_model* m, Geometry* g, int i, double psi) {
  const double c = cos(psi), s = sin(psi), d = m->d[i];
  g->psi[i] = psi;
  g->c[i] = c;
  g->s[i] = s;
  if (m->exact_b[i]) {  // the real inclined axis: the column angle from the heading, tan(psi) = cos(lambda) tan(delta)
    const double cl = m->cos_lam[i], den = sqrt(cl * cl * c * c + s * s);
    // B's ground point (the wheel's mass), then the cambered rim's lowest point: -R sin(lambda) sin(delta) along (-s, c).
    g->sd[i] = s / den;
    g->mx[i] = m->b_foot[i] + m->b_arm[i] * cl * (cl * c / den);
    g->my[i] = m->b_arm[i] * (s / den);
    g->ox[i] = g->mx[i] + m->b_rim[i] * s * (s / den);
    g->oy[i] = g->my[i] - m->b_rim[i] * c * (s / den);
  } else {
    g->sd[i] = 0.0;
    g->ox[i] = g->mx[i] = d * (m->c1[i] * c - m->c2[i] * s);
    g->oy[i] = g->my[i] = d * (m->c1[i] * s + m->c2[i] * c);
  }
  g->px[i] = m->ax[i] + g->ox[i];
  g->py[i] = m->ay[i] + g->oy[i];
  g->mpx[i] = m->ax[i] + g->mx[i];
  g->mpy[i] = m->ay[i] + g->my[i];
}

static void geometry(const agv_model* m, const double* q, const double* steer, Geometry* g) {
  const int n = m->n, nsw = m->nsw;
  if (!g->valid) {
    for (int i = 0; i < n; i++) g->col[i] = -1;
    for (int j = 0; j < nsw; j++) g->col[m->sw_idx[j]] = 4 + j;
  }
  for (int i = 0; i < n; i++) {
    if (g->col[i] >= 0) continue;
    if (g->valid && !(m->is_ideal[i] && steer[i] != g->steer[i])) continue;
    place(m, g, i, m->is_ideal[i] ? atan(m->cos_lam[i] * tan(steer[i])) : m->psi0[i]);
    g->psidot[i] = 0.0;
    g->steer[i] = steer[i];
  }
  for (int j = 0; j < nsw; j++) {
    const int i = m->sw_idx[j];
    place(m, g, i, q[AGV_NBODY + j]);
    g->psidot[i] = q[AGV_NBODY + nsw + j];
  }
  g->valid = 1;
}

// Unit i's partial velocities, sparse: entries idx[0..ne) of its wheel centre's
// velocity (ex, ey) per generalised speed, and g = c ex + s ey along its heading.
typedef struct {
  int ne, idx[4];
  double ex[4], ey[4], g[4];
  double mx[4], my[4];  // the same for the wheel centre (its mass)
} Partials;

static void partials(const Geometry* g, int i, Partials* e) {
  const double c = g->c[i], s = g->s[i];
  e->ne = g->col[i] >= 0 ? 4 : 3;
  e->idx[0] = 0, e->ex[0] = 1.0, e->ey[0] = 0.0;
  e->idx[1] = 1, e->ex[1] = 0.0, e->ey[1] = 1.0;
  e->idx[2] = 3, e->ex[2] = -g->py[i], e->ey[2] = g->px[i];
  if (e->ne == 4) e->idx[3] = g->col[i], e->ex[3] = -g->oy[i], e->ey[3] = g->ox[i];
  for (int a = 0; a < e->ne; a++) e->g[a] = c * e->ex[a] + s * e->ey[a];
  for (int a = 0; a < e->ne; a++) e->mx[a] = e->ex[a], e->my[a] = e->ey[a];
  e->mx[2] = -g->mpy[i], e->my[2] = g->mpx[i];
  if (e->ne == 4) e->mx[3] = -g->my[i], e->my[3] = g->mx[i];
}

// The spin-yaw coupling I_B a_z / R of a cambered axle (exact Type B), else 0.
static double camber_coupling(const agv_model* m, const Geometry* g, int i) { return m->exact_b[i] ? -m->b_cam[i] * g->sd[i] : 0.0; }

// M += m_w Em^T Em + k_spin g g^T of one unit (Em: the wheel centre's partials); a cambered axle turns with the yaw,
// I_B (omega + a_z r)^2 / 2: + cc (e_r g^T + g e_r^T) + I_B a_z^2 e_r e_r^T.
static void add_unit_mass(const agv_model* m, const Geometry* g, int i, const Partials* e, double* M) {
  const int k = m->k;
  const double mw = m->m_w[i], ks = m->k_spin[i];
  for (int a = 0; a < e->ne; a++)
    for (int b = 0; b < e->ne; b++) M[e->idx[a] * k + e->idx[b]] += mw * (e->mx[a] * e->mx[b] + e->my[a] * e->my[b]) + ks * e->g[a] * e->g[b];
  if (m->exact_b[i]) {
    const double cc = camber_coupling(m, g, i);
    for (int a = 0; a < e->ne; a++) {
      M[3 * k + e->idx[a]] += cc * e->g[a];
      M[e->idx[a] * k + 3] += cc * e->g[a];
    }
    M[3 * k + 3] += m->b_cam2[i] * g->sd[i] * g->sd[i];
  }
}

// M += the rolled sprung body's terms beyond the constant ones at phi = 0 (vehicle/mass.py add_roll_mass).
static void add_roll_mass(const agv_model* m, double phi, double* M) {
  const int k = m->k;
  const double sp = sin(phi), cp = cos(phi), ms_hs = m->ms * m->hs;
  M[0 * k + 3] += ms_hs * sp;
  M[3 * k + 0] += ms_hs * sp;
  M[3 * k + 3] += m->K_roll * sp * sp;
  M[1 * k + 2] += ms_hs * (1.0 - cp);
  M[2 * k + 1] += ms_hs * (1.0 - cp);
  M[2 * k + 3] += m->Ixz * (1.0 - cp);
  M[3 * k + 2] += m->Ixz * (1.0 - cp);
}

// An ideally steered unit turned at rate (its column angle's): the heading's rate and the contact point's
// (vehicle/arrays.py steering_rates, the same arithmetic).
static void steering_rate(const agv_model* m, const Geometry* g, int i, double rate, double* psid, double* oxd, double* oyd) {
  const double c = g->c[i], s = g->s[i], cl = m->cos_lam[i];
  const double den = sqrt(cl * cl * c * c + s * s), sd = s / den, cd = cl * c / den;
  *psid = rate * cl / (cd * cd + cl * cl * sd * sd);
  if (m->exact_b[i]) {  // the offset swings about the inclined axis, the rim point with the camber
    *oxd = rate * (-m->b_arm[i] * cl * sd + m->b_rim[i] * cd * s) + *psid * m->b_rim[i] * sd * c;
    *oyd = rate * (m->b_arm[i] * cd - m->b_rim[i] * cd * c) + *psid * m->b_rim[i] * sd * s;
  } else {  // an offset that turns with the heading
    *oxd = -g->oy[i] * *psid;
    *oyd = g->ox[i] * *psid;
  }
}

// ------------------------------------------------------------ linear solve

// Solve A x = b (A nf x nf row-major, destroyed) by Gaussian elimination with
// partial pivoting, like LAPACK's getrf/getrs; returns 0 when A is singular.
static int solve(int nf, double* A, double* b) {
  for (int c = 0; c < nf; c++) {
    int piv = c;
    for (int r = c + 1; r < nf; r++)
      if (fabs(A[r * nf + c]) > fabs(A[piv * nf + c])) piv = r;
    if (A[piv * nf + c] == 0.0) return 0;  // (NaN passes: the run reports a non-finite state)
    if (piv != c) {
      for (int l = 0; l < nf; l++) {
        double t = A[c * nf + l];
        A[c * nf + l] = A[piv * nf + l];
        A[piv * nf + l] = t;
      }
      double t = b[c];
      b[c] = b[piv];
      b[piv] = t;
    }
    for (int r = c + 1; r < nf; r++) {
      double f = A[r * nf + c] / A[c * nf + c];
      for (int l = c; l < nf; l++) A[r * nf + l] -= f * A[c * nf + l];
      b[r] -= f * b[c];
    }
  }
  for (int c = nf - 1; c >= 0; c--) {
    double x = b[c];
    for (int l = c + 1; l < nf; l++) x -= A[c * nf + l] * b[l];
    b[c] = x / A[c * nf + c];
  }
  return 1;
}

// Solve M a = f over the free columns; a is zero elsewhere. The columns of the
// unit angles (4..k) couple only with the body's (no two units share a column),
// so their block is diagonal: eliminate them first (M is positive definite: no
// pivoting needed there), solve the body's few columns, substitute back.
static int solve_free(const agv_model* m, const double* M, const double* f, double* a) {
  const int k = m->k;
  int body[4], nb = 0;
  for (int r = 0; r < m->nfree; r++)
    if (m->free_idx[r] < 4) body[nb++] = m->free_idx[r];
  double A[16], b[4];
  for (int r = 0; r < nb; r++) {
    b[r] = f[body[r]];
    for (int c = 0; c < nb; c++) A[r * nb + c] = M[body[r] * k + body[c]];
  }
  for (int j = 4; j < k; j++) {
    const double djj = M[j * k + j];
    if (djj <= 0.0) return 0;
    for (int r = 0; r < nb; r++) {
      const double lr = M[body[r] * k + j] / djj;
      b[r] -= lr * f[j];
      for (int c = 0; c < nb; c++) A[r * nb + c] -= lr * M[j * k + body[c]];
    }
  }
  if (!solve(nb, A, b)) return 0;
  for (int l = 0; l < k; l++) a[l] = 0.0;
  for (int r = 0; r < nb; r++) a[body[r]] = b[r];
  for (int j = 4; j < k; j++) {
    double x = f[j];
    for (int r = 0; r < nb; r++) x -= M[j * k + body[r]] * b[r];
    a[j] = x / M[j * k + j];
  }
  return 1;
}

// --------------------------------------------------------------- dynamics

// Accelerations a (k) at the geometry g for loads Fz; with out != NULL also the per-unit outputs, with spin_dot != NULL the
// spin states' derivatives (brake: per-unit torques or NULL).
static int accelerations(const agv_model* m, const Geometry* g, const double* q, const double* steer, const double* steer_rate, const double* current_in,
                         const double* voltage, const int* use_voltage, const double* brake, const double* Fz, double* a, double* out, double* spin_dot) {
  const int n = m->n, k = m->k, law = m->law;
  const double eps = m->v_eps;
  const double u = q[IU], v = q[IV], p = q[IP], r = q[IR], phi = q[IPHI];
  double f[AGV_MAX_K], M[AGV_MAX_K * AGV_MAX_K];
  double a_l0[AGV_MAX_UNITS], F_h[AGV_MAX_UNITS];
  int spin_col[AGV_MAX_UNITS];  // the unit's spin state in q, -1: it rolls without slip
  Partials e;
  for (int i = 0; i < n; i++) spin_col[i] = -1;
  for (int j = 0; j < m->nspin; j++) spin_col[m->spin_idx[j]] = AGV_NBODY + 2 * m->nsw + j;
  const double cth = m->npatch ? cos(q[ITH]) : 1.0, sth = m->npatch ? sin(q[ITH]) : 0.0;
  memcpy(M, m->M0, sizeof(double) * k * k);
  for (int l = 0; l < k; l++) f[l] = 0.0;
  for (int i = 0; i < n; i++) {
    const double c = g->c[i], s = g->s[i], pd = g->psidot[i];
    // Inertial velocity of the contact point (body axes); the arm turns at r + psi'.
    const double vx = u - r * g->py[i] - pd * g->oy[i];
    const double vy = v + r * g->px[i] + pd * g->ox[i];
    const double v_long = c * vx + s * vy, v_lat = -s * vx + c * vy;
    const double speed = sqrt(vx * vx + vy * vy);
    const double alpha = agv_slip_angle(v_long, v_lat, eps, law);
    // The floor's friction at the contact point's world position (its patches), else the tyre's.
    const double mu = m->npatch ? agv_floor_mu(q[IX] + (cth * g->px[i] - sth * g->py[i]), q[IY] + (sth * g->px[i] + cth * g->py[i]), m->mu[i], m->npatch, m->patch)
                                : m->mu[i];
    double F_roll = agv_rolling_force(v_long, speed, Fz[i], m->k1[i], m->k2[i], eps, law);
    const int sc = spin_col[i];
    // The side-force law (a slipping wheel's side force is its tyre's under combined slip, below).
    double F_n = sc >= 0 ? 0.0 : agv_lateral_force(alpha, m->C_alpha[i], v_lat, Fz[i], m->k_cn[i], mu, m->mf_C[i], m->mf_E[i], m->F_static[i], eps, law);
    const double omega = sc >= 0 ? q[sc] : v_long / m->R[i];
    double current = current_in[i];
    if (use_voltage[i]) current = agv_voltage_to_current(voltage[i], omega, m->N[i], m->k_e[i], m->R_a[i]);
    double F_drive = m->is_driven[i] ? agv_motor_force(current, omega, m->R[i], m->K_T[i], m->N[i], m->D[i], m->T_f[i], m->omega_eps, law) : 0.0;
    if (brake && sc < 0) F_drive = F_drive + agv_brake_torque(brake[i], omega, m->omega_eps, law) / m->R[i];  // at the contact
    if (sc >= 0) {  // a slipping wheel: the tyre's force on the vehicle, the motor and brake on the spin (vehicle/wheel_law.py)
      double Fx, Fy;
      const double kappa = agv_slip_ratio(omega, v_long, m->R[i], eps, law);
      agv_slip_force(kappa, alpha, m->C_kappa[i], m->C_alpha[i], Fz[i], mu, m->mf_C[i], m->mf_E[i], m->F_static[i], m->mf_x + AGV_MF_X * i, &Fx, &Fy);
      double torque = F_drive * m->R[i] - m->R[i] * Fx + m->R[i] * F_roll;  // the rolling couple acts on the wheel (as MuJoCo's)
      if (brake) torque = torque + agv_brake_torque(brake[i] * agv_abs_release(kappa, v_long, m->abs_slip[i], eps, law), omega, m->omega_eps, law);
      if (spin_dot) spin_dot[sc - AGV_NBODY - 2 * m->nsw] = torque / m->J_spin[i];
      F_n = Fy + -m->k_cn[i] * Fz[i] * agv_sat(v_lat, eps, law);
      F_drive = Fx;
      F_roll = 0.0;
    }
    // Velocity part of the wheel centre's acceleration and of the spin rate's rate.
    const double spin = 2.0 * r * pd + pd * pd;
    const double a0x = -r * v - r * r * g->px[i] - spin * g->ox[i];
    const double a0y = r * u - r * r * g->py[i] - spin * g->oy[i];
    const double m0x = -r * v - r * r * g->mpx[i] - spin * g->mx[i];  // the wheel centre's
    const double m0y = r * u - r * r * g->mpy[i] - spin * g->my[i];
    a_l0[i] = c * a0x + s * a0y + (r + pd) * v_lat;
    if (steer_rate && steer_rate[i] != 0.0) {
      // An ideally steered wheel turned at a rate keeps rolling: its spin follows v_long of the turning heading
      // (the limit of the steering jump's impulse; vehicle/arrays.py steering_rates).
      double psid, oxd, oyd;
      steering_rate(m, g, i, steer_rate[i], &psid, &oxd, &oyd);
      a_l0[i] += psid * v_lat + r * (s * oxd - c * oyd);
    }
    F_h[i] = F_drive + F_roll;
    const double Fx = c * F_h[i] - s * F_n, Fy = s * F_h[i] + c * F_n;
    const double mw = m->m_w[i], ks = m->k_spin[i];
    // Generalised forces of the contact force, the wheel's own inertia, the spin's.
    partials(g, i, &e);
    for (int l = 0; l < e.ne; l++) f[e.idx[l]] += e.ex[l] * Fx + e.ey[l] * Fy - mw * (e.mx[l] * m0x + e.my[l] * m0y) - ks * e.g[l] * a_l0[i];
    add_unit_mass(m, g, i, &e, M);
    if (m->exact_b[i]) f[3] -= camber_coupling(m, g, i) * a_l0[i];
    if (out) {
      out[0 * n + i] = alpha;
      out[1 * n + i] = F_n;
      out[3 * n + i] = Fz[i];
      out[4 * n + i] = omega;
      out[5 * n + i] = g->psi[i];
      out[6 * n + i] = current;
    }
    if (g->col[i] >= 0) {  // steering servo
      const double target = atan(m->cos_lam[i] * tan(steer[i]));
      f[g->col[i]] += agv_servo_torque(target, g->psi[i], pd, m->kp[i], m->kv[i], m->tau_max[i]);
    }
  }
  // The rigid part (velocity terms), roll.
  f[0] += m->m_R * r * v + r * r * m->Sx;
  f[1] += -m->m_R * r * u + r * r * m->Sy;
  f[2] += -m->Cphi * phi - m->Lp * p;
  f[3] += -r * (m->Sx * u + m->Sy * v);
  if (m->ms > 0) {  // the sprung body rolled by phi, exactly (docs/model.md; eq. 3.14 is its phi -> 0 limit)
    const double sp = sin(phi), cp = cos(phi), ms_hs = m->ms * m->hs, K = m->K_roll;
    f[0] += -2.0 * ms_hs * cp * r * p;
    f[1] += -ms_hs * sp * (p * p + r * r);
    f[2] += ms_hs * m->gravity * sp + ms_hs * cp * r * u + K * r * r * sp * cp;
    f[3] += ms_hs * sp * r * v - 2.0 * K * sp * cp * r * p - m->Ixz * sp * p * p;
    add_roll_mass(m, phi, M);
  }
  if (!solve_free(m, M, f, a)) return AGV_SINGULAR;
  if (out) {
    // Longitudinal ground force: drive and rolling resistance less what spins the wheel up.
    for (int i = 0; i < n; i++) {
      partials(g, i, &e);
      double al = a_l0[i];
      for (int l = 0; l < e.ne; l++) al += e.g[l] * a[e.idx[l]];
      out[2 * n + i] = F_h[i] - m->k_spin[i] * al;
      if (m->exact_b[i]) out[2 * n + i] -= camber_coupling(m, g, i) * a[3];
    }
  }
  return AGV_OK;
}

// Loads with transfer from the body accelerations a (clamped at 0).
static void transferred_loads(const agv_model* m, const double* q, const double* a, double* Fz) {
  const double a_x = a[0] - q[IR] * q[IV], a_y = a[1] + q[IR] * q[IU];
  const double mx = m->load_mh * a_x, my = m->load_mh * a_y + m->load_sprung * sin(q[IPHI]);
  for (int i = 0; i < m->n; i++) {
    const double F = m->F_static[i] + mx * m->P[2 * i] + my * m->P[2 * i + 1];
    Fz[i] = F > 0.0 ? F : 0.0;
  }
}

// The model's load rule: static loads, or one fixed-point pass of load transfer.
static int evaluate(const agv_model* m, Geometry* g, const double* q, const double* steer, const double* steer_rate, const double* current, const double* voltage,
                    const int* use_voltage, const double* brake, double* a, double* out, double* spin_dot) {
  geometry(m, q, steer, g);
  const int last = !m->dynamic;
  int rc = accelerations(m, g, q, steer, steer_rate, current, voltage, use_voltage, brake, m->F_static, a, last ? out : NULL, last ? spin_dot : NULL);
  if (rc != AGV_OK || last) return rc;
  double Fz[AGV_MAX_UNITS];
  transferred_loads(m, q, a, Fz);
  return accelerations(m, g, q, steer, steer_rate, current, voltage, use_voltage, brake, Fz, a, out, spin_dot);
}

static int bad_model(const agv_model* m) {
  return m->n > AGV_MAX_UNITS || m->n < 0 || m->nsw < 0 || m->k != 4 + m->nsw || m->nfree > m->k || m->nspin < 0 || m->nspin > m->n;
}

int agv_outputs(const agv_model* m, const double* q, const double* steer, const double* current, const double* voltage, const int* use_voltage,
                const double* brake, double* acc, double* out) {
  if (bad_model(m)) return AGV_BAD_MODEL;
  Geometry g = {.valid = 0};
  return evaluate(m, &g, q, steer, NULL, current, voltage, use_voltage, brake, acc, out, NULL);
}

int agv_contact_points(const agv_model* m, const double* q, const double* steer, double* c, double* s, double* px, double* py) {
  if (bad_model(m)) return AGV_BAD_MODEL;
  Geometry g = {.valid = 0};
  geometry(m, q, steer, &g);
  for (int i = 0; i < m->n; i++) c[i] = g.c[i], s[i] = g.s[i], px[i] = g.px[i], py[i] = g.py[i];
  return AGV_OK;
}

int agv_rolling_speeds(const agv_model* m, const double* q, const double* steer, double* omega) {
  if (bad_model(m)) return AGV_BAD_MODEL;
  Geometry g = {.valid = 0};
  geometry(m, q, steer, &g);
  const double u = q[IU], v = q[IV], r = q[IR];
  for (int i = 0; i < m->n; i++) {  // as accelerations(): the contact point's velocity along the heading, over R
    const double pd = g.psidot[i], vx = u - r * g.py[i] - pd * g.oy[i], vy = v + r * g.px[i] + pd * g.ox[i];
    omega[i] = (g.c[i] * vx + g.s[i] * vy) / m->R[i];
  }
  return AGV_OK;
}

static int rhs_g(const agv_model* m, Geometry* g, const double* q, const double* steer, const double* steer_rate, const double* current, const double* voltage,
                 const int* use_voltage, const double* brake, double* dq) {
  double a[AGV_MAX_K];
  int rc = evaluate(m, g, q, steer, steer_rate, current, voltage, use_voltage, brake, a, NULL, dq + AGV_NBODY + 2 * m->nsw);
  if (rc != AGV_OK) return rc;
  const int nsw = m->nsw;
  const double th = q[ITH], u = q[IU], v = q[IV];
  dq[IX] = u * cos(th) - v * sin(th);
  dq[IY] = u * sin(th) + v * cos(th);
  dq[ITH] = q[IR];
  dq[IPHI] = q[IP];
  for (int l = 0; l < 4; l++) dq[IU + l] = a[l];
  for (int j = 0; j < nsw; j++) {
    dq[AGV_NBODY + j] = q[AGV_NBODY + nsw + j];
    dq[AGV_NBODY + nsw + j] = a[4 + j];
  }
  return AGV_OK;
}

int agv_rhs(const agv_model* m, const double* q, const double* steer, const double* current, const double* voltage, const int* use_voltage, const double* brake,
            double* dq) {
  if (bad_model(m)) return AGV_BAD_MODEL;
  Geometry g = {.valid = 0};
  return rhs_g(m, &g, q, steer, NULL, current, voltage, use_voltage, brake, dq);
}

// ------------------------------------------------------------ steering jump

int agv_steering_jump(const agv_model* m, double* q, const double* steer_before, const double* steer_after) {
  if (bad_model(m)) return AGV_BAD_MODEL;
  const int n = m->n, k = m->k, nsw = m->nsw;
  Geometry g0 = {.valid = 0}, g1 = {.valid = 0};
  int changed = 0;
  geometry(m, q, steer_before, &g0);
  geometry(m, q, steer_after, &g1);
  for (int i = 0; i < n; i++) changed |= g0.psi[i] != g1.psi[i];
  if (!changed) return AGV_OK;
  double w[AGV_MAX_K], M[AGV_MAX_K * AGV_MAX_K], rhs[AGV_MAX_K], w1[AGV_MAX_K];
  Partials e0, e1;
  for (int l = 0; l < 4; l++) w[l] = q[IU + l];
  for (int j = 0; j < nsw; j++) w[4 + j] = q[AGV_NBODY + nsw + j];
  // M w+ = M w- + sum k g+ (g- - g+) . w-, M at the new headings.
  memcpy(M, m->M0, sizeof(double) * k * k);
  for (int i = 0; i < n; i++) {
    partials(&g1, i, &e1);
    add_unit_mass(m, &g1, i, &e1, M);
  }
  if (m->ms > 0) add_roll_mass(m, q[IPHI], M);
  for (int a = 0; a < k; a++) {
    rhs[a] = 0.0;
    for (int b = 0; b < k; b++) rhs[a] += M[a * k + b] * w[b];
  }
  for (int i = 0; i < n; i++) {
    if (g0.psi[i] == g1.psi[i]) continue;
    partials(&g0, i, &e0);
    partials(&g1, i, &e1);  // the same entries (idx) as e0
    double dw = 0.0;
    for (int l = 0; l < e1.ne; l++) dw += (e0.g[l] - e1.g[l]) * w[e1.idx[l]];
    for (int l = 0; l < e1.ne; l++) rhs[e1.idx[l]] += m->k_spin[i] * e1.g[l] * dw;
    if (m->exact_b[i]) rhs[3] += camber_coupling(m, &g1, i) * dw;  // the spin's impulse reaches the yaw through a cambered axle
  }
  if (!solve_free(m, M, rhs, w1)) return AGV_SINGULAR;
  // Columns that are not free keep their value.
  int is_free[AGV_MAX_K] = {0};
  for (int r = 0; r < m->nfree; r++) is_free[m->free_idx[r]] = 1;
  for (int l = 0; l < k; l++)
    if (!is_free[l]) w1[l] = w[l];
  for (int l = 0; l < 4; l++) q[IU + l] = w1[l];
  for (int j = 0; j < nsw; j++) q[AGV_NBODY + nsw + j] = w1[4 + j];
  return AGV_OK;
}

// ------------------------------------------------------------ integrators

typedef struct {
  const agv_model* m;
  const agv_schedule* s;
  double steer[AGV_MAX_UNITS], current[AGV_MAX_UNITS], voltage[AGV_MAX_UNITS], steer_rate[AGV_MAX_UNITS], brake[AGV_MAX_UNITS];
  double t_inputs;
  int have_inputs, have_rates;
  Geometry geo;  // kept across stages and steps
} Run;

// dq/dt at time t (the inputs of the last time are reused: RK4 asks twice).
static int f_at(Run* run, double t, const double* q, double* dq) {
  if (!run->have_inputs || run->t_inputs != t) {
    agv_inputs(run->m, run->s, t, run->steer, run->current, run->voltage);
    run->have_rates = steer_rates(run->m, run->s, t, run->steer_rate);
    brakes(run->m, run->s, t, run->brake);
    run->t_inputs = t;
    run->have_inputs = 1;
  }
  return rhs_g(run->m, &run->geo, q, run->steer, run->have_rates ? run->steer_rate : NULL, run->current, run->voltage, run->s->use_voltage,
               run->s->brake ? run->brake : NULL, dq);
}

static int rk4_step(Run* run, double* q, int ns, double t, double dt, double t_next) {
  double k1[AGV_MAX_STATE], k2[AGV_MAX_STATE], k3[AGV_MAX_STATE], k4[AGV_MAX_STATE];
  double y[AGV_MAX_STATE];
  int rc;
  if ((rc = f_at(run, t, q, k1))) return rc;
  for (int l = 0; l < ns; l++) y[l] = q[l] + dt / 2 * k1[l];
  if ((rc = f_at(run, t + dt / 2, y, k2))) return rc;
  for (int l = 0; l < ns; l++) y[l] = q[l] + dt / 2 * k2[l];
  if ((rc = f_at(run, t + dt / 2, y, k3))) return rc;
  for (int l = 0; l < ns; l++) y[l] = q[l] + dt * k3[l];
  if ((rc = f_at(run, just_before(t_next), y, k4))) return rc;
  for (int l = 0; l < ns; l++) q[l] = q[l] + dt / 6 * (k1[l] + 2 * k2[l] + 2 * k3[l] + k4[l]);
  return AGV_OK;
}

static int is_steer_jump(const agv_schedule* s, double t) {
  if (!(t > 0)) return 0;
  for (int i = 0; i < s->nsteer_jumps; i++)
    if (s->steer_jumps[i] == t) return 1;
  return 0;
}

static int steering_jump_at(Run* run, double* q, double t) {
  double sb[AGV_MAX_UNITS], sa[AGV_MAX_UNITS], c[AGV_MAX_UNITS], v[AGV_MAX_UNITS];
  agv_inputs(run->m, run->s, just_before(t), sb, c, v);
  agv_inputs(run->m, run->s, t, sa, c, v);
  return agv_steering_jump(run->m, q, sb, sa);
}

// Dormand-Prince 5(4).
static const double DP_C[7] = {0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1, 1};
static const double DP_A[7][6] = {
    {0},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
};
static const double DP_B5[7] = {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0};
static const double DP_B4[7] = {5179.0 / 57600, 0, 7571.0 / 16695, 393.0 / 640, -92097.0 / 339200, 187.0 / 2100, 1.0 / 40};

static int dp_step(Run* run, const double* q, int ns, double t, double dt, double* q5, double* err) {
  double ks[7][AGV_MAX_STATE], y[AGV_MAX_STATE];
  int rc;
  for (int i = 0; i < 7; i++) {
    for (int l = 0; l < ns; l++) {
      double acc = 0.0;
      for (int j = 0; j < i; j++) acc += DP_A[i][j] * ks[j][l];
      y[l] = i ? q[l] + dt * acc : q[l];
    }
    double ti = DP_C[i] == 1 ? just_before(t + dt) : t + DP_C[i] * dt;
    if ((rc = f_at(run, ti, y, ks[i]))) return rc;
  }
  for (int l = 0; l < ns; l++) {
    double s5 = 0.0, s4 = 0.0;
    for (int i = 0; i < 7; i++) {
      s5 += DP_B5[i] * ks[i][l];
      s4 += DP_B4[i] * ks[i][l];
    }
    q5[l] = q[l] + dt * s5;
    err[l] = q5[l] - (q[l] + dt * s4);
  }
  return AGV_OK;
}

static int all_finite(const double* q, int ns) {
  for (int l = 0; l < ns; l++)
    if (!isfinite(q[l])) return 0;
  return 1;
}

int agv_integrate(const agv_model* m, const agv_schedule* s, const agv_options* o, int j0, int j1, double* clock, double* q, double* Q, double* fail_t) {
  if (bad_model(m)) return AGV_BAD_MODEL;
  const int ns = AGV_NBODY + 2 * m->nsw + m->nspin;
  Run run = {.m = m, .s = s, .have_inputs = 0};
  run.geo.valid = 0;
  double h = clock[1];
  int rc;
  for (int j = j0 + 1; j <= j1; j++) {
    const double t0 = (double)(j - 1) * o->output_dt, t_end = (double)j * o->output_dt;
    if (o->method == AGV_RK4) {
      // Steps of dt on the grid t0 + k (t_end - t0) / steps, split where an input jumps inside.
      const double nsteps = floor(o->output_dt / o->dt + 0.5);
      if (!(nsteps <= 1e9)) return AGV_BAD_MODEL;  // the caller limits runs to far fewer steps
      int steps = nsteps < 1 ? 1 : (int)nsteps;
      int kk = 0, ji = 0;
      double t = t0;
      while (t < t_end) {
        const double grid = kk + 1 < steps ? t0 + (kk + 1) * (t_end - t0) / steps : t_end;
        while (ji < s->njumps && s->jumps[ji] <= t) ji++;
        const double jump = ji < s->njumps && s->jumps[ji] < t_end ? s->jumps[ji] : INFINITY;
        const double t_next = grid < jump ? grid : jump;
        if (is_steer_jump(s, t) && (rc = steering_jump_at(&run, q, t))) return rc;
        if ((rc = rk4_step(&run, q, ns, t, t_next - t, t_next))) return rc;
        if (t_next == grid) kk++;
        t = t_next;
      }
    } else {
      double t = t0, matched = -1.0;
      double q5[AGV_MAX_STATE], err[AGV_MAX_STATE];
      while (t < t_end - 1e-14) {
        if (t != matched && is_steer_jump(s, t)) {
          if ((rc = steering_jump_at(&run, q, t))) return rc;
          matched = t;
        }
        double stop = t_end;
        for (int i = 0; i < s->njumps; i++)
          if (s->jumps[i] > t0 && s->jumps[i] < t_end && s->jumps[i] > t + 1e-14 && s->jumps[i] < stop) stop = s->jumps[i];
        const double hh = h < stop - t ? h : stop - t;
        if ((rc = dp_step(&run, q, ns, t, hh, q5, err))) return rc;
        double e = 0.0;
        for (int l = 0; l < ns; l++) {
          const double sc = o->atol + o->rtol * fmax(fabs(q[l]), fabs(q5[l]));
          const double x = fabs(err[l]) / sc;
          if (x > e || isnan(x)) e = x;
        }
        if (isnan(e)) {
          memcpy(Q + (size_t)(j - j0 - 1) * ns, q5, sizeof(double) * ns);
          *fail_t = t_end;
          return AGV_NONFINITE;
        }
        if (e <= 1.0 || hh < 1e-10) {
          t = hh == stop - t ? stop : t + hh;
          memcpy(q, q5, sizeof(double) * ns);
        }
        double fac = 0.9 * pow(e + 1e-16, -0.2);
        fac = fac > 0.2 ? fac : 0.2;
        fac = fac < 5.0 ? fac : 5.0;
        h = hh * fac;
      }
    }
    memcpy(Q + (size_t)(j - j0 - 1) * ns, q, sizeof(double) * ns);
    if (!all_finite(q, ns)) {
      *fail_t = t_end;
      clock[0] = t_end;
      clock[1] = h;
      return AGV_NONFINITE;
    }
  }
  clock[0] = (double)j1 * o->output_dt;
  clock[1] = h;
  return AGV_OK;
}

int agv_trace(const agv_model* m, const agv_schedule* s, const double* t, const double* Q, int ns, double* out) {
  if (bad_model(m)) return AGV_BAD_MODEL;
  const int nst = AGV_NBODY + 2 * m->nsw + m->nspin;
  double steer[AGV_MAX_UNITS], current[AGV_MAX_UNITS], voltage[AGV_MAX_UNITS], rate[AGV_MAX_UNITS], brake[AGV_MAX_UNITS], a[AGV_MAX_K];
  Geometry g = {.valid = 0};
  int rc;
  for (int j = 0; j < ns; j++) {
    agv_inputs(m, s, t[j], steer, current, voltage);
    const int any = steer_rates(m, s, t[j], rate);
    brakes(m, s, t[j], brake);
    if ((rc = evaluate(m, &g, Q + (size_t)j * nst, steer, any ? rate : NULL, current, voltage, s->use_voltage, s->brake ? brake : NULL, a,
                       out + (size_t)j * AGV_NOUT * m->n, NULL)))
      return rc;
  }
  return AGV_OK;
}
