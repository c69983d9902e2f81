// A C host for the agv-mj wheel-law plugin, without Python: loads each MJCF
// file given, makes its data and steps it. Built by tests/test_sanitizer.py
// with -fsanitize=address,undefined together with agv_mj/native/wheel_law.c
// (which registers the plugin from a constructor), so the sanitizers watch
// the plugin's parsing, init, compute, copy, reset and destroy.
//
//   driver STEPS FILE...     prints one line per file: "<file> ok <qpos0>" or
//                            "<file> refused <MuJoCo's message>"; exit 0.
//   driver --time N FILE     prints the nanoseconds per mj_step over N steps.

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

static char last_warning[1000];

static void on_warning(const char* msg) {
  strncpy(last_warning, msg, sizeof(last_warning) - 1);
  last_warning[sizeof(last_warning) - 1] = 0;
}

static void on_error(const char* msg) {
  fprintf(stderr, "mju_error: %s\n", msg);  // the plugin must never get here
  exit(3);
}

// One line: newlines become spaces.
static const char* flat(char* s) {
  for (char* p = s; *p; p++)
    if (*p == '\n' || *p == '\r') *p = ' ';
  return s;
}

static double now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e9 + ts.tv_nsec;
}

int main(int argc, char** argv) {
  mju_user_warning = on_warning;
  mju_user_error = on_error;
  if (argc < 3) {
    fprintf(stderr, "usage: driver STEPS FILE... | driver --time N FILE\n");
    return 2;
  }
  const int timing = !strcmp(argv[1], "--time");
  const int first = timing ? 3 : 2;
  const int steps = atoi(argv[timing ? 2 : 1]);
  for (int i = first; i < argc; i++) {
    char err[1000] = "";
    last_warning[0] = 0;
    mjModel* m = mj_loadXML(argv[i], NULL, err, sizeof(err));
    if (!m) {  // compiling runs the plugin's init: its warning says why
      printf("%s refused %s | %s\n", argv[i], flat(err), flat(last_warning));
      continue;
    }
    mjData* d = mj_makeData(m);
    if (!d) {
      printf("%s refused %s\n", argv[i], flat(last_warning));
      mj_deleteModel(m);
      continue;
    }
    for (int k = 0; k < m->nu; k++) d->ctrl[k] = 1.0;
    double t0 = now_ns();
    for (int s = 0; s < steps; s++) mj_step(m, d);
    double t1 = now_ns();
    // Copy and reset exercise the plugin's copy and reset callbacks.
    mjData* d2 = mj_copyData(NULL, m, d);
    mj_step(m, d2);
    mj_resetData(m, d2);
    mj_step(m, d2);
    if (timing) {
      printf("%.1f\n", (t1 - t0) / steps);
    } else {
      printf("%s ok %.17g\n", argv[i], d->qpos[0]);
    }
    mj_deleteData(d2);
    mj_deleteData(d);
    mj_deleteModel(m);
  }
  return 0;
}
