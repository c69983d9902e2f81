// The closed loop on MuJoCo without Python per tick: each control period the
// tracker (control.c) reads the state from the sensors as engines/mujoco.py's
// MujocoPlant.measure does, holds its commands in the controls and the ideal
// forks, and mj_step runs the period (the wheel law is the native plugin).
// The addresses come from Python (control/native.py), named from the model once.

#include <math.h>
#include <mujoco/mujoco.h>
#include <string.h>

#include "control.h"
#include "quiet_timers.h"
#include "state_index.h"

#define EXPORT __attribute__((visibility("default")))

// Where the loop reads and writes in mjModel / mjData (-1: none).
typedef struct {
  int nstep;                                           // mj_steps per control period
  int pos, quat, lin, ang, roll_angle, roll_rate;      // sensordata addresses
  const int* spin;                                     // n: each wheel's spin sensor
  const int *sw_qpos, *sw_dof;                         // nsw: the state steering joints
  const int *drive_act, *steer_act;                    // n: actuators
  int nforks;                                          // ideally steered units
  const int *fork_unit, *fork_body;                    // nforks
  const double* fork_axis;                             // nforks x 3
  const int* load;                                     // n: the law's cached loads in plugin_state
  int nwarn;                                           // the warnings that stop a run
  const int* warn;
} agv_mj_io;

// The analytic model's state from MuJoCo's sensors and joints (after mj_forward).
static void measure(const mjModel* mm, mjData* d, const agv_model* m, const agv_mj_io* io, double* q, double* omega, double* Fz) {
  mj_forward(mm, d);
  const double* sd = d->sensordata;
  const double *pos = sd + io->pos, *qu = sd + io->quat, *lin = sd + io->lin, *ang = sd + io->ang;
  const double w = qu[0], x = qu[1], y = qu[2], z = qu[3];
  const double yaw = atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  double roll = atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)), p = 0.0;
  if (io->roll_angle >= 0) {
    roll += sd[io->roll_angle];
    p = sd[io->roll_rate];
  }
  const int nsw = m->nsw;
  for (int l = 0; l < AGV_NBODY + 2 * nsw; l++) q[l] = 0.0;
  const double cy = cos(yaw), sy = sin(yaw);
  q[IX] = pos[0], q[IY] = pos[1], q[ITH] = yaw, q[IPHI] = roll;
  q[IU] = cy * lin[0] + sy * lin[1], q[IV] = -sy * lin[0] + cy * lin[1], q[IP] = p, q[IR] = ang[2];
  for (int j = 0; j < nsw; j++) {
    q[AGV_NBODY + j] = d->qpos[io->sw_qpos[j]];
    q[AGV_NBODY + nsw + j] = d->qvel[io->sw_dof[j]];
  }
  for (int i = 0; i < m->n; i++) {
    omega[i] = sd[io->spin[i]];
    Fz[i] = d->plugin_state[io->load[i]];
  }
}

static int track(mjModel* mm, mjData* d, const agv_model* m, const agv_tracker* c, const agv_track_ref* r, const agv_mj_io* io,
                 agv_track_out* out) {
  const int n = m->n, ns = AGV_NBODY + 2 * m->nsw;
  if (n != c->n || n > AGV_MAX_UNITS || c->n_out > 4 || c->ndrv > n || m->nspin) return AGV_BAD_MODEL;  // the tracker: wheels that roll
  agv_tracker_state st;
  memset(&st, 0, sizeof st);
  double q[AGV_NBODY + 2 * AGV_MAX_UNITS], omega[AGV_MAX_UNITS], Fz[AGV_MAX_UNITS], steer[AGV_MAX_UNITS], current[AGV_MAX_UNITS];
  double s_guess = 0.0;
  int rc;
  out->last = r->nk - 1;
  out->reason = AGV_TRACK_DONE;
  for (int k = 0; k < r->nk; k++) {
    measure(mm, d, m, io, q, omega, Fz);
    if ((rc = agv_track_tick(m, c, &st, r, k, q, steer, current))) return rc;
    memcpy(out->Q + (size_t)k * ns, q, sizeof(double) * ns);
    memcpy(out->QP + (size_t)k * mm->nq, d->qpos, sizeof(double) * mm->nq);
    for (int i = 0; i < n; i++) {
      out->S[(size_t)k * n + i] = steer[i], out->I[(size_t)k * n + i] = current[i];
      out->W[(size_t)k * n + i] = omega[i], out->Z[(size_t)k * n + i] = Fz[i];
    }
    const double px = q[IX] + cos(q[ITH]) * c->x_P, py = q[IY] + sin(q[ITH]) * c->x_P;
    out->P[2 * k] = px, out->P[2 * k + 1] = py;
    out->RP[2 * k] = r->x[k], out->RP[2 * k + 1] = r->y[k];
    double e, h;
    agv_track_nearest(r, px, py, &s_guess, &e, &h);
    out->E[k] = e, out->H[k] = agv_pymod(q[ITH] - h + M_PI, 2.0 * M_PI) - M_PI;
    int finite = 1;
    for (int l = 0; l < ns; l++) finite &= isfinite(q[l]) != 0;
    if (fabs(e) > r->diverged_m || !finite) {
      out->last = k;
      out->reason = AGV_TRACK_DIVERGED;
      return AGV_OK;
    }
    if (k + 1 == r->nk) break;
    // Hold the commands (simulator.py's Simulator.hold) and step the period.
    for (int i = 0; i < n; i++) {
      if (io->drive_act[i] >= 0) d->ctrl[io->drive_act[i]] = current[i];
      if (io->steer_act[i] >= 0) d->ctrl[io->steer_act[i]] = steer[i];
    }
    for (int f = 0; f < io->nforks; f++) {
      const double hh = 0.5 * steer[io->fork_unit[f]], sn = sin(hh);
      mjtNum* quat = mm->body_quat + 4 * io->fork_body[f];
      quat[0] = cos(hh), quat[1] = sn * io->fork_axis[3 * f], quat[2] = sn * io->fork_axis[3 * f + 1], quat[3] = sn * io->fork_axis[3 * f + 2];
    }
    const int flags = mm->opt.disableflags;  // the period's steps without sensors: only measure reads them (after mj_forward)
    mm->opt.disableflags = flags | mjDSBL_SENSOR;
    for (int s = 0; s < io->nstep; s++) mj_step(mm, d);
    mm->opt.disableflags = flags;
    for (int j = 0; j < io->nwarn; j++) {
      const mjWarningStat* ws = d->warning + io->warn[j];
      if (ws->number) {
        out->last = k;
        out->reason = AGV_TRACK_WARNING;
        out->warning = io->warn[j], out->warning_number = ws->number, out->warning_info = ws->lastinfo;
        return AGV_OK;
      }
    }
  }
  return AGV_OK;
}

// The closed loop with MuJoCo's profiler timers off (quiet_timers.c).
EXPORT int agv_track_mujoco(mjModel* mm, mjData* d, const agv_model* m, const agv_tracker* c, const agv_track_ref* r, const agv_mj_io* io,
                            agv_track_out* out) {
  agv_timers_off();
  const int rc = track(mm, d, m, c, r, io, out);
  agv_timers_on();
  return rc;
}
