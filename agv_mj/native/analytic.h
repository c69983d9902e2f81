// The compiled analytic engine: the thesis's vehicle model (Kane's equations,
// docs/model.md) and its integrators, the whole run in C. The numpy reference
// is agv_mj/analytic/model.py and integrate.py; agv_mj/analytic/compiled.py
// fills these structures from the same VehicleArrays and checks the twins.
//
// State (ISO 8855 body frame): q = [X, Y, theta, phi, u, v, p, r,
// psi_1..psi_nsw, psi'_1..psi'_nsw, omega_1..omega_nspin]; generalised speeds w = (u, v, p, r,
// psi'_1..); accelerations a solve M a = f over the free columns. omega_j: the
// spin of a wheel whose tyre has longitudinal slip (docs/limits.md).

#ifndef AGV_MJ_ANALYTIC_H_
#define AGV_MJ_ANALYTIC_H_

#define AGV_MAX_UNITS 64
#define AGV_NBODY 8
#define AGV_MAX_K (4 + AGV_MAX_UNITS)
#define AGV_MAX_STATE (AGV_NBODY + 3 * AGV_MAX_UNITS)
#define AGV_NOUT 7  // per-unit outputs: slip, F_lat, F_long, F_z, omega, steer, current

enum { AGV_OK = 0, AGV_NONFINITE = 1, AGV_SINGULAR = 2, AGV_BAD_MODEL = 3 };
enum { AGV_RK4 = 0, AGV_RK45 = 1 };
enum { AGV_SIG_NONE = 0, AGV_SIG_CONSTANT, AGV_SIG_STEP, AGV_SIG_RAMP, AGV_SIG_TABLE, AGV_SIG_SINE };

// One vehicle's constants (agv_mj/vehicle/arrays.py): per-unit arrays of length n.
typedef struct {
  int n, nsw, k, nfree, dynamic, law;
  double v_eps, omega_eps;
  double m_R, Sx, Sy, ms, hs, Cphi, Lp;  // rigid part, roll
  double K_roll, Ixz;                    // the rolled sprung body: m_s h_s^2 + I_yy - I_zz, the roll-yaw product
  double load_mh, load_sprung;           // load transfer: m h_g, m_s g h_s
  double gravity;                        // g [m/s^2], the spec's (agv_mj.formats.vehicle.GRAVITY_MPS2)
  const int* free_idx;                   // nfree columns of a that are free
  const int* sw_idx;                     // nsw units whose angle is a state
  const int* is_driven;
  const int* is_ideal;                   // steered units that take the commanded angle
  const double *ax, *ay, *d, *c1, *c2, *cos_lam, *R;
  const double *C_alpha, *k_cn, *k1, *k2;
  const double *K_T, *N, *D, *T_f, *k_e, *R_a;
  const double *k_spin, *m_w, *kp, *kv, *tau_max;
  const double *F_static, *psi0;
  const double* P;   // load transfer matrix, n x 2 row-major
  const double* M0;  // constant part of the mass matrix, k x k row-major
  const int* exact_b;                    // Type B read exactly: the offset b_arm swings about the column's foot b_foot ahead of A
  const double *b_foot, *b_arm, *b_rim;  // b_rim = R sin(lambda): the cambered rim's contact point inwards of B
  const double *b_cam, *b_cam2;          // I_B sin(lambda) / R and I_B sin^2(lambda): the cambered axle's spin-yaw coupling
  const double *mu, *mf_C, *mf_E;        // friction-limited tyre: mu (0: the linear law); Magic Formula C (0: brush) and E
  int nspin;                             // wheels whose spin is a state (longitudinal slip)
  const int *spin_idx, *has_spin;        // their units; per unit 0/1
  const double *C_kappa, *J_spin;        // longitudinal slip stiffness [N], the spin's inertia with the rotor's [kg m^2]
  const double* abs_slip;                // anti-lock brakes: the slip they hold (0: none)
  int npatch;                            // the floor's patches: npatch rows [X_min, X_max, Y_min, Y_max, mu] (world frame)
  const double* patch;
  const double* mf_x;                    // n x AGV_MF_X (wheel_law.h): a Magic Formula tyre's longitudinal and combined-slip coefficients (vehicle/arrays.py)
} agv_model;

// An input signal (agv_mj/formats/signals.py): p holds the shape's numbers.
//   constant: p0 = value; step: p0 time, p1 before, p2 after;
//   ramp: p0 start, p1 end, p2 from, p3 to; table: tt, tv of ntab samples;
//   sine: p0 amplitude, p1 frequency_hz, p2 phase, p3 offset, p4 start.
typedef struct {
  int kind, ntab;
  double p[5];
  const double *tt, *tv;
} agv_signal;

// One run's inputs: three signals per unit, the times where any input jumps
// (steps end there) and those where a steering input jumps (spin re-matched).
typedef struct {
  const agv_signal *steer, *current, *voltage;
  const int* use_voltage;  // per unit: the voltage drives the motor
  const double* jumps;
  int njumps;
  const double* steer_jumps;
  int nsteer_jumps;
  const agv_signal* brake;  // per unit: the brake torque [N m]; NULL: no brakes
} agv_schedule;

typedef struct {
  int method;  // AGV_RK4 or AGV_RK45
  double dt, rtol, atol, output_dt;
} agv_options;

// dq/dt at q under the given inputs (length n each); returns AGV_OK or AGV_SINGULAR.
// brake: per-unit brake torques, or NULL for none.
int agv_rhs(const agv_model* m, const double* q, const double* steer, const double* current, const double* voltage, const int* use_voltage, const double* brake,
            double* dq);

// Accelerations (k) and the per-unit outputs (AGV_NOUT x n, row per output) at q.
int agv_outputs(const agv_model* m, const double* q, const double* steer, const double* current, const double* voltage, const int* use_voltage,
                const double* brake, double* acc, double* out);

// Every unit's heading (cos, sin) and contact point in the body frame at q and the steering inputs.
int agv_contact_points(const agv_model* m, const double* q, const double* steer, double* c, double* s, double* px, double* py);

// Every wheel's rolling speed v_long / R [rad/s] at q and the steering inputs (the outputs' omega row, without the dynamics).
int agv_rolling_speeds(const agv_model* m, const double* q, const double* steer, double* omega);

// The state after ideal steering angles jump from steer_before to steer_after (q updated in place).
int agv_steering_jump(const agv_model* m, double* q, const double* steer_before, const double* steer_after);

// Integrate over output samples j0+1 .. j1 (t_j = j output_dt): clock = [t, h]
// (h: rk45's next trial step) and q are carried in and out; Q receives
// (j1 - j0) states. On a non-finite state returns AGV_NONFINITE with *fail_t.
int agv_integrate(const agv_model* m, const agv_schedule* s, const agv_options* o, int j0, int j1, double* clock, double* q, double* Q, double* fail_t);

// Per-unit outputs of ns sampled states: out is ns x AGV_NOUT x n.
int agv_trace(const agv_model* m, const agv_schedule* s, const double* t, const double* Q, int ns, double* out);

// The inputs at time t (steer, current, voltage: n each).
void agv_inputs(const agv_model* m, const agv_schedule* s, double t, double* steer, double* current, double* voltage);

// One signal at time t.
double agv_signal_value(const agv_signal* g, double t);
double agv_signal_rate(const agv_signal* g, double t);  // its right derivative (0 for constants and steps)

#endif  // AGV_MJ_ANALYTIC_H_
