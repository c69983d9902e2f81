// The path-tracking controller (control.h), step for step as its readable twin
// agv_mj/control/tracker.py; the pseudo-inverses by one-sided Jacobi (numpy's
// pinv by LAPACK's SVD there: the twins agree to rounding, not bit for bit).

#include "control.h"
#include "state_index.h"

#include <math.h>
#include <string.h>


double agv_pymod(double a, double b) {
  double r = fmod(a, b);
  if (r != 0.0) {
    if ((b < 0) != (r < 0)) r += b;
  } else {
    r = copysign(0.0, b);
  }
  return r;
}

static double wrap(double a) { return agv_pymod(a + M_PI, 2.0 * M_PI) - M_PI; }

// ------------------------------------------------------- pseudo-inverses

// One-sided Jacobi (Hestenes): W = A V with orthogonal columns, A p x nc row-major (nc <= 4), V nc x nc.
// The singular values are the columns' norms, the right singular vectors V's columns.
static void jacobi(const double* A, int p, int nc, double* W, double* V, double* sigma2) {
  memcpy(W, A, sizeof(double) * p * nc);
  for (int i = 0; i < nc * nc; i++) V[i] = 0.0;
  for (int i = 0; i < nc; i++) V[i * nc + i] = 1.0;
  for (int sweep = 0; sweep < 60; sweep++) {
    int rotated = 0;
    for (int i = 0; i < nc - 1; i++)
      for (int j = i + 1; j < nc; j++) {
        double a = 0.0, b = 0.0, g = 0.0;
        for (int r = 0; r < p; r++) {
          const double wi = W[r * nc + i], wj = W[r * nc + j];
          a += wi * wi, b += wj * wj, g += wi * wj;
        }
        if (fabs(g) <= 1e-15 * sqrt(a * b) || g == 0.0) continue;
        rotated = 1;
        const double zeta = (b - a) / (2.0 * g);
        const double t = copysign(1.0, zeta) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
        const double cs = 1.0 / sqrt(1.0 + t * t), sn = cs * t;
        for (int r = 0; r < p; r++) {
          const double wi = W[r * nc + i], wj = W[r * nc + j];
          W[r * nc + i] = cs * wi - sn * wj, W[r * nc + j] = sn * wi + cs * wj;
        }
        for (int r = 0; r < nc; r++) {
          const double vi = V[r * nc + i], vj = V[r * nc + j];
          V[r * nc + i] = cs * vi - sn * vj, V[r * nc + j] = sn * vi + cs * vj;
        }
      }
    if (!rotated) break;
  }
  for (int j = 0; j < nc; j++) {
    double x = 0.0;
    for (int r = 0; r < p; r++) x += W[r * nc + j] * W[r * nc + j];
    sigma2[j] = x;
  }
}

// Which singular values numpy's pinv keeps: sigma > rcond * max(sigma).
static void kept(const double* sigma2, int nc, double rcond, int* keep) {
  double mx = 0.0;
  for (int j = 0; j < nc; j++) mx = sigma2[j] > mx ? sigma2[j] : mx;
  for (int j = 0; j < nc; j++) keep[j] = sqrt(sigma2[j]) > rcond * sqrt(mx);
}

// z = pinv(A) b for A (no x np) row-major with no <= 4: A^T = W V^T, so pinv(A) = W Sigma^-2 V^T.
static void pinv_rows(const double* A, int no, int np, double rcond, const double* b, double* z) {
  double At[4 * AGV_MAX_UNITS], W[4 * AGV_MAX_UNITS], V[16], s2[4];
  int keep[4];
  for (int r = 0; r < no; r++)
    for (int c = 0; c < np; c++) At[c * no + r] = A[r * np + c];
  jacobi(At, np, no, W, V, s2);
  kept(s2, no, rcond, keep);
  for (int c = 0; c < np; c++) z[c] = 0.0;
  for (int j = 0; j < no; j++) {
    if (!keep[j]) continue;
    double vb = 0.0;
    for (int r = 0; r < no; r++) vb += V[r * no + j] * b[r];
    for (int c = 0; c < np; c++) z[c] += W[c * no + j] * vb / s2[j];
  }
}

// G pinv(G) e for G (np x 3): the projection of e onto G's range (its kept singular directions).
static void project_range(const double* G, int np, double rcond, const double* e, double* out) {
  double W[3 * AGV_MAX_UNITS], V[9], s2[3];
  int keep[3];
  jacobi(G, np, 3, W, V, s2);
  kept(s2, 3, rcond, keep);
  for (int r = 0; r < np; r++) out[r] = 0.0;
  for (int j = 0; j < 3; j++) {
    if (!keep[j]) continue;
    double we = 0.0;
    for (int r = 0; r < np; r++) we += W[r * 3 + j] * e[r];
    for (int r = 0; r < np; r++) out[r] += W[r * 3 + j] * we / s2[j];
  }
}

// ------------------------------------------------------ inverse kinematics

// Steering angle and pure-rolling wheel speed of unit i for the body velocity (u, v, r) (vehicle/kinematics.py inverse_kinematics).
static void kinematics(const agv_tracker* c, int i, double u, double v, double r, double* steer, double* omega) {
  *steer = 0.0, *omega = 0.0;
  if (c->ik_kind[i] == AGV_IK_NONE) return;
  const double vx = u - r * c->y_A[i], vy = v + r * c->x_A[i];
  double d_eff = 0.0;
  if (c->ik_kind[i] != AGV_IK_FIXED) {
    const double amp = hypot(vx, vy);
    if (c->ik_kind[i] == AGV_IK_HEADING) {
      d_eff = atan2(vy, vx);
    } else {
      double ratio = r * c->ik_D[i] / (amp > 0 ? amp : 1.0);
      ratio = ratio < -1.0 ? -1.0 : (ratio > 1.0 ? 1.0 : ratio);
      d_eff = atan2(vy, vx) + asin(ratio);
    }
    d_eff = agv_pymod((amp > 0 ? d_eff : 0.0) + M_PI / 2, M_PI) - M_PI / 2;
    *steer = atan(tan(d_eff) / c->ik_cos_lam[i]);
  }
  double px = c->x_A[i], py = c->y_A[i];
  const double d = c->wc_d[i], cs = cos(d_eff), sn = sin(d_eff);
  if (d != 0.0) {
    if (c->wc_kind[i] == AGV_WC_CASTER) {
      px -= d * cs, py -= d * sn;
    } else if (c->wc_kind[i] == AGV_WC_A) {
      const double side = copysign(1.0, c->y_A[i]);
      px -= side * d * sn, py += side * d * cs;
    } else if (c->wc_kind[i] == AGV_WC_B) {
      px += d * cs, py += d * sn;
    }
  }
  *omega = (cs * (u - r * py) + sn * (v + r * px)) / c->radius[i];
}

// --------------------------------------------------------------- the tick

int agv_track_tick(const agv_model* m, const agv_tracker* c, agv_tracker_state* st, const agv_track_ref* r, int k, const double* q, double* steer,
                   double* current) {
  const int n = c->n, nd = c->ndrv, no = c->n_out;
  double zero[AGV_MAX_UNITS] = {0}, acc[AGV_MAX_K], out[AGV_NOUT * AGV_MAX_UNITS];
  int use[AGV_MAX_UNITS] = {0};
  int rc;
  // The wheels' rolling speeds over the ground at the steering last commanded.
  double omega[AGV_MAX_UNITS];
  if ((rc = agv_rolling_speeds(m, q, st->last_steer, omega))) return rc;
  // Kanayama's law on the tracked point.
  const double th = q[ITH], ct = cos(th), sth = sin(th);
  const double px = q[IX] + ct * c->x_P, py = q[IY] + sth * c->x_P;
  const double dx = r->x[k] - px, dy = r->y[k] - py;
  const double e_x = ct * dx + sth * dy, e_y = -sth * dx + ct * dy, e_th = wrap(r->heading[k] - th);
  const double v_r = r->speed[k], w_r = r->yaw_rate[k];
  const double v_c = v_r * cos(e_th) + c->k_x * e_x;
  st->e_y_int += e_y * c->dt * (v_r > 0);
  const double w_c = w_r + v_r * (c->k_y * (e_y + c->w_i * st->e_y_int) + c->k_th * sin(e_th));
  const double u = v_c, v = 0.0 - w_c * c->x_P, rr = w_c;
  // Inverse kinematics; a steered wheel whose joint would barely move keeps its angle.
  double omega_des[AGV_MAX_UNITS];
  for (int i = 0; i < n; i++) {
    kinematics(c, i, u, v, rr, &steer[i], &omega_des[i]);
    if (c->is_steered[i] && hypot(u - rr * m->ay[i], v + rr * m->ax[i]) < c->hold_mps) steer[i] = st->last_steer[i];
    st->last_steer[i] = steer[i];
  }
  // Feedforward: the currents whose accelerations are the reference's (least squares, a = a0 + B i).
  const double rates[4] = {r->accel[k], -r->yaw_accel[k] * c->x_P, 0.0, r->yaw_accel[k]};
  double a0[AGV_MAX_K], CB[4 * AGV_MAX_UNITS], rhs[4], z[AGV_MAX_UNITS];
  if ((rc = agv_outputs(m, q, steer, zero, zero, use, NULL, a0, out))) return rc;
  for (int j = 0; j < nd; j++) {
    double e[AGV_MAX_UNITS] = {0};
    e[c->driven[j]] = 1.0;
    if ((rc = agv_outputs(m, q, steer, e, zero, use, NULL, acc, out))) return rc;
    for (int o = 0; o < no; o++) CB[o * nd + j] = (acc[c->out_rows[o]] - a0[c->out_rows[o]]) * c->w_sqrt_inv[j];
  }
  for (int o = 0; o < no; o++) {
    const int row = c->out_rows[o];
    rhs[o] = (row == 0 ? rates[0] : row == 1 ? rates[1] : rates[3]) - a0[row];
  }
  pinv_rows(CB, no, nd, c->rcond_ff, rhs, z);
  // The wheel-speed errors a rigid motion can remove.
  double e_w[AGV_MAX_UNITS], ed[AGV_MAX_UNITS];
  for (int i = 0; i < n; i++) e_w[i] = 0.0;
  for (int j = 0; j < nd; j++) ed[j] = omega_des[c->driven[j]] - omega[c->driven[j]];
  if (nd > no) {
    double cc[AGV_MAX_UNITS], ss[AGV_MAX_UNITS], qx[AGV_MAX_UNITS], qy[AGV_MAX_UNITS], G[3 * AGV_MAX_UNITS], pr[AGV_MAX_UNITS];
    if ((rc = agv_contact_points(m, q, steer, cc, ss, qx, qy))) return rc;
    for (int j = 0; j < nd; j++) {
      const int i = c->driven[j];
      G[j * 3 + 0] = cc[i] / m->R[i], G[j * 3 + 1] = ss[i] / m->R[i], G[j * 3 + 2] = (cc[i] * -qy[i] + ss[i] * qx[i]) / m->R[i];
    }
    project_range(G, nd, c->rcond_rigid, ed, pr);
    for (int j = 0; j < nd; j++) ed[j] = pr[j];
  }
  for (int j = 0; j < nd; j++) e_w[c->driven[j]] = ed[j];
  // Feedforward plus the PI loops.
  for (int i = 0; i < n; i++) current[i] = 0.0;
  for (int j = 0; j < nd; j++) {
    const int i = c->driven[j];
    st->integral[i] += e_w[i] * c->dt;
    current[i] = c->w_sqrt_inv[j] * z[j] + c->K_p[i] * e_w[i] + c->K_i[i] * st->integral[i];
  }
  return AGV_OK;
}

// ------------------------------------------------------------- the metric

// The first index with S[i] >= x (numpy's searchsorted, side left) of a sorted S.
static int lower_bound(const double* S, int ns, double x) {
  int lo = 0, hi = ns;
  while (lo < hi) {
    const int mid = lo + (hi - lo) / 2;
    if (S[mid] < x) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

void agv_track_nearest(const agv_track_ref* r, double x, double y, double* s_out, double* e_out, double* h_out) {
  const int ns = r->ns;
  const double *S = r->s, *X = r->tx, *Y = r->ty, *H = r->th;
  // The window [s - w, s + w] (searchsorted, left), at least two samples.
  int i0 = lower_bound(S, ns, *s_out - r->window_m), i1 = lower_bound(S, ns, *s_out + r->window_m);
  if (i1 < i0 + 2) i1 = i0 + 2;
  if (i1 > ns) i1 = ns;
  int best_i = i0;
  double best_d = INFINITY;
  for (int i = i0; i < i1; i++) {
    const double d2 = (X[i] - x) * (X[i] - x) + (Y[i] - y) * (Y[i] - y);
    if (d2 < best_d) best_d = d2, best_i = i;
  }
  // Refine on the segment to the better neighbour: project the point onto it.
  double bd = INFINITY, bs = 0.0, bx = 0.0, by = 0.0, bh = 0.0;
  for (int side = 0; side < 2; side++) {
    const int a = side == 0 ? best_i - 1 : best_i, b = a + 1;
    if (a < 0 || b >= ns) continue;
    const double ex = X[b] - X[a], ey = Y[b] - Y[a], L2 = ex * ex + ey * ey;
    double tp = 0.0;
    if (L2 > 0) {
      tp = ((x - X[a]) * ex + (y - Y[a]) * ey) / L2;
      tp = tp < 0.0 ? 0.0 : (tp > 1.0 ? 1.0 : tp);
    }
    const double qx = X[a] + tp * ex, qy = Y[a] + tp * ey, d2 = (x - qx) * (x - qx) + (y - qy) * (y - qy);
    if (d2 < bd) bd = d2, bs = S[a] + tp * (S[b] - S[a]), bx = qx, by = qy, bh = H[a] + tp * (H[b] - H[a]);
  }
  *s_out = bs;
  *e_out = -sin(bh) * (x - bx) + cos(bh) * (y - by);
  *h_out = bh;
}

// --------------------------------------------------------- the analytic loop

static int all_finite(const double* q, int ns) {
  for (int l = 0; l < ns; l++)
    if (!isfinite(q[l])) return 0;
  return 1;
}

int agv_track_analytic(const agv_model* pm, const agv_model* m, const agv_tracker* c, const agv_track_ref* r, const agv_options* o,
                       const double* q0, agv_track_out* out) {
  const int n = m->n, ns = AGV_NBODY + 2 * m->nsw, nsp = ns + pm->nspin;  // the plant's state: the controller's, then the spins
  if (n != c->n || n > AGV_MAX_UNITS || c->n_out > 4 || c->ndrv > n || m->nspin) return AGV_BAD_MODEL;  // the tracker: wheels that roll
  if (pm->n != n || pm->nsw != m->nsw) return AGV_BAD_MODEL;
  // The held inputs: a constant signal per steered and per driven unit (engines/analytic.py's HeldSchedule).
  agv_signal sig_steer[AGV_MAX_UNITS], sig_current[AGV_MAX_UNITS], sig_none[AGV_MAX_UNITS];
  int use[AGV_MAX_UNITS] = {0};
  for (int i = 0; i < n; i++) {
    sig_steer[i] = (agv_signal){.kind = c->is_steered[i] ? AGV_SIG_CONSTANT : AGV_SIG_NONE};
    sig_current[i] = (agv_signal){.kind = m->is_driven[i] ? AGV_SIG_CONSTANT : AGV_SIG_NONE};
    sig_none[i] = (agv_signal){.kind = AGV_SIG_NONE};
  }
  const agv_schedule held = {.steer = sig_steer, .current = sig_current, .voltage = sig_none, .use_voltage = use, .jumps = NULL, .njumps = 0, .steer_jumps = NULL, .nsteer_jumps = 0};
  agv_options opt = *o;
  opt.output_dt = c->dt;
  agv_tracker_state st;
  memset(&st, 0, sizeof st);
  double q[AGV_MAX_STATE], steer_h[AGV_MAX_UNITS] = {0}, current_h[AGV_MAX_UNITS] = {0}, zero[AGV_MAX_UNITS] = {0};
  double steer[AGV_MAX_UNITS], current[AGV_MAX_UNITS], omega[AGV_MAX_UNITS], acc[AGV_MAX_K], outs[AGV_NOUT * AGV_MAX_UNITS];
  memcpy(q, q0, sizeof(double) * nsp);
  double s_guess = 0.0;
  int rc;
  out->last = r->nk - 1;
  out->reason = AGV_TRACK_DONE;
  for (int k = 0; k < r->nk; k++) {
    // Measure: the spins and loads at the inputs held over the last period (the loads are the static ones unless they transfer).
    if (pm == m) {
      if ((rc = agv_rolling_speeds(m, q, steer_h, omega))) return rc;
      if (m->dynamic && (rc = agv_outputs(m, q, steer_h, current_h, zero, use, NULL, acc, outs))) return rc;
    } else {  // a slipping wheel's spin is its state: the plant's outputs (engines/analytic.py's AnalyticPlant.measure)
      if ((rc = agv_outputs(pm, q, steer_h, current_h, zero, use, NULL, acc, outs))) return rc;
      for (int i = 0; i < n; i++) omega[i] = outs[4 * n + i];
    }
    if ((rc = agv_track_tick(m, c, &st, r, k, q, steer, current))) return rc;
    memcpy(out->Q + (size_t)k * nsp, q, sizeof(double) * nsp);
    for (int i = 0; i < n; i++) {
      out->S[(size_t)k * n + i] = steer[i], out->I[(size_t)k * n + i] = current[i];
      out->W[(size_t)k * n + i] = omega[i], out->Z[(size_t)k * n + i] = m->dynamic || pm != m ? outs[3 * n + i] : m->F_static[i];
    }
    const double px = q[IX] + cos(q[ITH]) * c->x_P, py = q[IY] + sin(q[ITH]) * c->x_P;
    out->P[2 * k] = px, out->P[2 * k + 1] = py;
    out->RP[2 * k] = r->x[k], out->RP[2 * k + 1] = r->y[k];
    double e, h;
    agv_track_nearest(r, px, py, &s_guess, &e, &h);
    out->E[k] = e, out->H[k] = wrap(q[ITH] - h);
    if (fabs(e) > r->diverged_m || !all_finite(q, nsp)) {
      out->last = k;
      out->reason = AGV_TRACK_DIVERGED;
      return AGV_OK;
    }
    if (k + 1 == r->nk) break;
    int changed = 0;
    for (int i = 0; i < n; i++) changed |= steer[i] != steer_h[i];
    if (changed && (rc = agv_steering_jump(pm, q, steer_h, steer))) return rc;
    for (int i = 0; i < n; i++) {
      steer_h[i] = steer[i], current_h[i] = current[i];
      sig_steer[i].p[0] = steer[i], sig_current[i].p[0] = current[i];
    }
    double clock[2] = {0.0, o->dt}, fail = 0.0, qn[AGV_MAX_STATE];
    if ((rc = agv_integrate(pm, &held, &opt, 0, 1, clock, q, qn, &fail))) {
      out->last = k;
      return rc;  // as the plant's integrate: non-finite or singular
    }
  }
  return AGV_OK;
}
