// The path-tracking controller in C: agv_mj/control/tracker.py's law, tick for
// tick (its readable twin; tests/test_compiled_track.py holds them equal), and
// the closed loop on the compiled analytic engine. The constants (gains,
// inverse kinematics, outputs) are computed once in Python (control/native.py)
// from the same Tracker; the reference's samples at every tick are computed
// there too (it does not depend on the state).

#ifndef AGV_MJ_CONTROL_H_
#define AGV_MJ_CONTROL_H_

#include "analytic.h"

enum { AGV_IK_NONE = 0, AGV_IK_FIXED, AGV_IK_HEADING, AGV_IK_OFFSET };  // caster; not steered; steered A (or no offset); B with offset
enum { AGV_WC_AT = 0, AGV_WC_CASTER, AGV_WC_A, AGV_WC_B };                // where the wheel centre is (formats/vehicle.py wheel_centre_xy)
enum { AGV_TRACK_DONE = 0, AGV_TRACK_DIVERGED = 10, AGV_TRACK_WARNING = 11 };

// The controller's constants (control/tracker.py Tracker, control/inverse.py InverseDynamics).
typedef struct {
  int n, n_out, ndrv;
  double k_x, k_y, k_th, w_i, dt, x_P, hold_mps, rcond_ff, rcond_rigid;
  const int* out_rows;       // n_out rows of the accelerations the currents produce (u' 0, v' 1, r' 3)
  const int* driven;         // ndrv units with a motor
  const double* w_sqrt_inv;  // ndrv: 1/sqrt of the current weights
  const double *K_p, *K_i;   // n: the wheel-speed PI gains (0 on undriven units)
  const int* is_steered;     // n
  const int *ik_kind, *wc_kind;
  const double *x_A, *y_A;  // n: the unit's attachment point (its position in the file)
  const double *ik_D, *ik_cos_lam, *wc_d, *radius;
} agv_tracker;

// What the controller carries from tick to tick.
typedef struct {
  double integral[AGV_MAX_UNITS], last_steer[AGV_MAX_UNITS], e_y_int;
} agv_tracker_state;

// The reference at every tick and the path's table (for the cross-track error).
typedef struct {
  int nk;                                                          // ticks 0..nk-1
  const double *x, *y, *heading, *speed, *accel, *yaw_rate, *yaw_accel;  // nk each
  int ns;
  const double *s, *tx, *ty, *th;  // the track by arc length: ns samples
  double window_m, diverged_m;
} agv_track_ref;

// A closed-loop run's records, nk rows each (row-major); the run's last row and why it ended.
typedef struct {
  double *Q, *S, *I, *W, *Z, *P, *RP, *E, *H, *QP;  // QP: MuJoCo's qpos (NULL on the analytic engine)
  int last, reason, warning, warning_number, warning_info;
} agv_track_out;

// One tick of the controller: steering angles and currents (n) from the state q at tick k.
int agv_track_tick(const agv_model* m, const agv_tracker* c, agv_tracker_state* st, const agv_track_ref* r, int k, const double* q, double* steer,
                   double* current);

// The signed distance of (x, y) from the path near s (left positive): *s, *e and the path's heading *h.
void agv_track_nearest(const agv_track_ref* r, double x, double y, double* s, double* e, double* h);

// The whole closed loop on the compiled analytic engine from q0 (RK4/RK45 of o over each control period): the plant pm, the
// controller's model m (the same, or the plant's rolling twin: pm's wheels that slip roll in m, their spins after m's state).
int agv_track_analytic(const agv_model* pm, const agv_model* m, const agv_tracker* c, const agv_track_ref* r, const agv_options* o,
                       const double* q0, agv_track_out* out);

// Python's a % b (the sign of b).
double agv_pymod(double a, double b);

#endif  // AGV_MJ_CONTROL_H_
