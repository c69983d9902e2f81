// An open-loop MuJoCo run without Python per step (mujoco/native_run.py):
// the controls and ideal steering angles of every step are computed before
// the run; this steps a stretch of them, turning each ideally steered fork in
// the model to its angle before the step (simulator.py's IdealForks.set), and
// keeps the output steps' full physics states (before the step) and sensors
// (computed in it). It is the loop of MuJoCo's rollout (python/mujoco/
// rollout.cc: ctrl set, mj_step, warnings counted from the stretch's start)
// without a call per fork change, so the trace is the chunked rollout's bit
// for bit (tests/test_plugin.py).

#include <math.h>
#include <mujoco/mujoco.h>

#include "quiet_timers.h"

#define EXPORT __attribute__((visibility("default")))

typedef struct {
  int nu, nforks, per_out;
  const double* ctrl;       // (K + 1) x nu: the actuator controls of each step
  const double* ideal;      // (K + 1) x nforks: the ideal steering angles of each step
  const int* fork_body;     // nforks: the forks' bodies
  const double* fork_axis;  // nforks x 3: their unit steering axes (parent frame)
  int nwarn;                // the warnings that stop a run (runner.py's WARNINGS)
  const int* warn;
  double* state;  // (n_out + 1) x mj_stateSize(FULLPHYSICS): the state before each output step
  double* sens;   // (n_out + 1) x nsensordata: the sensors of each output step
} agv_open_loop;

// Steps k0 .. k1 - 1. Returns k1, or k + 1 when step k raised one of the stopping warnings. The sensors are computed only in
// the output steps (mjDSBL_SENSOR in the others: they feed nothing back, so the states are the same bit for bit); MuJoCo's
// profiler timers are off (quiet_timers.c).
EXPORT int agv_run_mujoco(mjModel* m, mjData* d, const agv_open_loop* r, int k0, int k1) {
  const int nstate = mj_stateSize(m, mjSTATE_FULLPHYSICS), ns = m->nsensordata, flags = m->opt.disableflags;
  int done = k1;
  for (int i = 0; i < mjNWARNING; i++) d->warning[i].number = 0;
  agv_timers_off();
  for (int k = k0; k < k1 && done == k1; k++) {
    for (int f = 0; f < r->nforks; f++) {  // build.py's axis_angle_quat, the same operations
      const double h = 0.5 * r->ideal[(size_t)k * r->nforks + f], s = sin(h);
      const double* ax = r->fork_axis + 3 * f;
      mjtNum* q = m->body_quat + 4 * r->fork_body[f];
      q[0] = cos(h), q[1] = s * ax[0], q[2] = s * ax[1], q[3] = s * ax[2];
    }
    for (int a = 0; a < r->nu; a++) d->ctrl[a] = r->ctrl[(size_t)k * r->nu + a];
    const int out = k % r->per_out == 0;
    if (out) mj_getState(m, d, r->state + (size_t)(k / r->per_out) * nstate, mjSTATE_FULLPHYSICS);
    m->opt.disableflags = out ? flags : flags | mjDSBL_SENSOR;
    mj_step(m, d);
    m->opt.disableflags = flags;
    if (out) mju_copy(r->sens + (size_t)(k / r->per_out) * ns, d->sensordata, ns);
    for (int j = 0; j < r->nwarn; j++)
      if (d->warning[r->warn[j]].number) done = k + 1;
  }
  agv_timers_on();
  return done;
}
