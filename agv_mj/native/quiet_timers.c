// MuJoCo's profiler timers off while agv-mj's C loops step (run_mujoco.c, track_mujoco.c).
//
// MuJoCo reads a clock twice per timed stage of every step when mjcb_time is set (engine_macro.h's TM_START / TM_END), and
// the Python bindings set it to their own clock: a fifth of a small vehicle's step here (3.75 -> 2.99 us, docs/performance.md).
// The timers only fill d->timer, which nothing in agv-mj reads and which feeds nothing back: the states are the same bit for
// bit. The loops clear mjcb_time and put it back when the last loop running on any thread ends (a count under a lock, so that
// loops on several threads restore the caller's clock once). A clock installed while a loop runs is replaced by the one from
// before it.

#include <pthread.h>

#include <mujoco/mujoco.h>

#include "quiet_timers.h"

#define EXPORT __attribute__((visibility("default")))  // also for the Python loops (mujoco/native_run.py quiet_timers)

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static int running = 0;         // the loops stepping now, on any thread
static mjfTime saved = NULL;    // the clock from before the first of them

EXPORT void agv_timers_off(void) {
  pthread_mutex_lock(&lock);
  if (running++ == 0) {
    saved = mjcb_time;
    mjcb_time = NULL;
  }
  pthread_mutex_unlock(&lock);
}

EXPORT void agv_timers_on(void) {
  pthread_mutex_lock(&lock);
  if (--running == 0) mjcb_time = saved;
  pthread_mutex_unlock(&lock);
}
