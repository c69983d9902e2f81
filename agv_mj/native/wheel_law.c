// agv-mj wheel law as a native MuJoCo engine plugin ("agv_mj.wheel_law").
//
// The same force law as agv_mj/mujoco_engine.py (WheelLaw, the Python
// reference that the twin tests run beside this plugin):
//   lateral      -C_alpha * atan(v_lat / sqrt(v_long^2 + eps^2))
//                or Coulomb -k_cn * F_z * sat(v_lat)            (casters)
//   rolling      moment R * (-f_r F_z sat(v_long)) about the spin axis,
//                f_r = k1 (1 + k2 |v|)
//   longitudinal -c_slip * (slip velocity of the contact material point)
// applied at the contact point below each wheel centre into qfrc_passive.
//
// Normal loads: "prescribed" (attribute fz) or "contact": the wheel's normal
// contact force, read in the advance callback (after the step's solver) and
// cached in plugin_state for the next step's passive stage.
//
// Capabilities: passive. State: one mjtNum per wheel (the cached load), so
// mj_copyData, reset and rollout are correct.

#define _POSIX_C_SOURCE 200809L  // strtok_r

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#define PLUGIN_NAME "agv_mj.wheel_law"
#define MAX_WHEELS 64

// Attribute keys.
static const char* const kWheels = "wheels";
static const char* const kRadius = "radius";
static const char* const kCornering = "cornering";
static const char* const kKcn = "k_cn";
static const char* const kK1 = "k1";
static const char* const kK2 = "k2";
static const char* const kCslip = "c_slip";
static const char* const kFz = "fz";
static const char* const kLoad = "load";
static const char* const kVeps = "v_eps";

static const char* const kAttributes[] = {"wheels", "radius", "cornering", "k_cn", "k1", "k2", "c_slip", "fz", "load", "v_eps"};
enum { kNumAttributes = sizeof(kAttributes) / sizeof(kAttributes[0]) };

// Configuration parsed once per instance and model. mujoco.rollout may step one
// mjData with several models of the same size (parameter sweeps), so the
// parsed copy remembers its model and is parsed again when the model changes.
typedef struct {
  const mjModel* model;
  int n;
  int body[MAX_WHEELS];
  mjtNum radius[MAX_WHEELS], cornering[MAX_WHEELS], k_cn[MAX_WHEELS];
  mjtNum k1[MAX_WHEELS], k2[MAX_WHEELS], c_slip[MAX_WHEELS], fz[MAX_WHEELS];
  int contact_load;
  mjtNum v_eps;
} Config;

static const char* attr(const mjModel* m, int instance, const char* key) {
  const char* v = mj_getPluginConfig(m, instance, key);
  if (!v || !v[0]) {
    mju_error("%s: attribute '%s' is missing; give %s=\"...\" on the instance (agv-mj writes it)", PLUGIN_NAME, key, key);
  }
  return v;
}

// Parse a list of numbers; exactly n of them when n > 0; returns the count.
static int parse_numbers(const char* key, const char* text, mjtNum* out, int n, int must_be_positive) {
  int count = 0;
  const char* p = text;
  while (*p) {
    while (*p == ' ' || *p == '\t') p++;
    if (!*p) break;
    char* end = NULL;
    double v = strtod(p, &end);
    if (end == p || (*end && *end != ' ' && *end != '\t') || !isfinite(v)) {
      mju_error("%s: attribute '%s' = \"%s\": '%.32s' is not a finite number", PLUGIN_NAME, key, text, p);
    }
    if (must_be_positive && !(v > 0)) {
      mju_error("%s: attribute '%s' = \"%s\": values must be > 0, got %g", PLUGIN_NAME, key, text, v);
    }
    if (!must_be_positive && v < 0) {
      mju_error("%s: attribute '%s' = \"%s\": values must be >= 0, got %g", PLUGIN_NAME, key, text, v);
    }
    if (count >= MAX_WHEELS) {
      mju_error("%s: attribute '%s': more than %d values", PLUGIN_NAME, key, MAX_WHEELS);
    }
    out[count++] = v;
    p = end;
  }
  if (n > 0 && count != n) {
    mju_error("%s: attribute '%s' has %d values but 'wheels' names %d bodies; give one value per wheel", PLUGIN_NAME, key, count, n);
  }
  return count;
}

static void parse_config(const mjModel* m, int instance, Config* c) {
  memset(c, 0, sizeof(*c));
  c->model = m;
  // Wheel body names, space separated.
  const char* names = attr(m, instance, kWheels);
  char buf[64 * MAX_WHEELS];
  if (strlen(names) >= sizeof(buf)) mju_error("%s: attribute 'wheels' is too long", PLUGIN_NAME);
  strcpy(buf, names);
  char* save = NULL;  // strtok_r: rollout threads may parse at the same time
  for (char* tok = strtok_r(buf, " \t", &save); tok; tok = strtok_r(NULL, " \t", &save)) {
    if (c->n >= MAX_WHEELS) mju_error("%s: attribute 'wheels': more than %d wheels", PLUGIN_NAME, MAX_WHEELS);
    int id = mj_name2id(m, mjOBJ_BODY, tok);
    if (id < 0) mju_error("%s: attribute 'wheels': no body named '%s' in the model", PLUGIN_NAME, tok);
    c->body[c->n++] = id;
  }
  if (c->n == 0) mju_error("%s: attribute 'wheels' names no body", PLUGIN_NAME);
  parse_numbers(kRadius, attr(m, instance, kRadius), c->radius, c->n, 1);
  parse_numbers(kCornering, attr(m, instance, kCornering), c->cornering, c->n, 0);
  parse_numbers(kKcn, attr(m, instance, kKcn), c->k_cn, c->n, 0);
  parse_numbers(kK1, attr(m, instance, kK1), c->k1, c->n, 0);
  parse_numbers(kK2, attr(m, instance, kK2), c->k2, c->n, 0);
  parse_numbers(kCslip, attr(m, instance, kCslip), c->c_slip, c->n, 1);
  parse_numbers(kFz, attr(m, instance, kFz), c->fz, c->n, 0);
  const char* load = attr(m, instance, kLoad);
  if (!strcmp(load, "prescribed")) {
    c->contact_load = 0;
  } else if (!strcmp(load, "contact")) {
    c->contact_load = 1;
  } else {
    mju_error("%s: attribute 'load' = \"%s\" is not a valid choice; valid choices: prescribed, contact", PLUGIN_NAME, load);
  }
  mjtNum eps[1];
  parse_numbers(kVeps, attr(m, instance, kVeps), eps, 1, 1);
  c->v_eps = eps[0];
}

static int nstate(const mjModel* m, int instance) {
  Config c;
  parse_config(m, instance, &c);
  return c.n;
}

static int init(const mjModel* m, mjData* d, int instance) {
  Config* c = (Config*)malloc(sizeof(Config));
  if (!c) return -1;
  parse_config(m, instance, c);
  d->plugin_data[instance] = (uintptr_t)c;
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  for (int i = 0; i < c->n; i++) state[i] = c->fz[i];
  return 0;
}

static void destroy(mjData* d, int instance) {
  free((void*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  (void)m;
  Config* c = (Config*)malloc(sizeof(Config));
  memcpy(c, (const void*)src->plugin_data[instance], sizeof(Config));
  dest->plugin_data[instance] = (uintptr_t)c;
}

static void reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)m;
  (void)instance;
  const Config* c = (const Config*)plugin_data;
  for (int i = 0; i < c->n; i++) plugin_state[i] = c->fz[i];
}

static mjtNum sat(mjtNum x, mjtNum eps) { return x / sqrt(x * x + eps * eps); }

// Passive stage: add the wheel forces to qfrc_passive.
static const Config* config_for(const mjModel* m, mjData* d, int instance) {
  Config* c = (Config*)d->plugin_data[instance];
  if (c->model != m) parse_config(m, instance, c);
  return c;
}

static void compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  if (!(capability_bit & mjPLUGIN_PASSIVE)) return;
  const Config* c = config_for(m, d, instance);
  const mjtNum* Fz = d->plugin_state + m->plugin_stateadr[instance];
  const mjtNum eps = c->v_eps;
  for (int i = 0; i < c->n; i++) {
    const int b = c->body[i];
    const mjtNum* xpos = d->xpos + 3 * b;
    const mjtNum* xmat = d->xmat + 9 * b;
    // Spin axis (local y) in world; heading h = axis x up, lateral n = up x h.
    const mjtNum axis[3] = {xmat[1], xmat[4], xmat[7]};
    mjtNum h[3] = {axis[1], -axis[0], 0};
    mjtNum hn = sqrt(h[0] * h[0] + h[1] * h[1]);
    h[0] /= hn;
    h[1] /= hn;
    const mjtNum n[3] = {-h[1], h[0], 0};
    // Velocity of the wheel centre and of the material point at the contact.
    mjtNum vel[6];
    mj_objectVelocity(m, d, mjOBJ_XBODY, b, vel, 0);
    const mjtNum R = c->radius[i];
    const mjtNum cpt[3] = {xpos[0], xpos[1], xpos[2] - R};
    const mjtNum r[3] = {0, 0, -R};
    mjtNum wxr[3];
    mju_cross(wxr, vel, r);
    const mjtNum vB[3] = {vel[3], vel[4], vel[5]};
    const mjtNum vC[3] = {vB[0] + wxr[0], vB[1] + wxr[1], vB[2] + wxr[2]};
    const mjtNum v_long = h[0] * vB[0] + h[1] * vB[1];
    const mjtNum v_lat = n[0] * vB[0] + n[1] * vB[1];
    const mjtNum v_slip = h[0] * vC[0] + h[1] * vC[1];
    const mjtNum speed = sqrt(vB[0] * vB[0] + vB[1] * vB[1]);
    // The thesis's law (agv_mj/wheel_law.py).
    const mjtNum alpha = atan(v_lat / sqrt(v_long * v_long + eps * eps));
    const mjtNum F_lat = -c->cornering[i] * alpha - c->k_cn[i] * Fz[i] * sat(v_lat, eps);
    const mjtNum F_roll = -c->k1[i] * (1 + c->k2[i] * fabs(speed)) * Fz[i] * sat(v_long, eps);
    const mjtNum F_slip = -c->c_slip[i] * v_slip;
    mjtNum force[3], torque[3];
    for (int k = 0; k < 3; k++) {
      force[k] = F_slip * h[k] + F_lat * n[k];
      torque[k] = F_roll * R * axis[k];
    }
    mj_applyFT(m, d, force, torque, cpt, b, d->qfrc_passive);
  }
}

// After the step's solver: cache the wheels' normal contact forces (contact mode).
static void advance(const mjModel* m, mjData* d, int instance) {
  const Config* c = config_for(m, d, instance);
  if (!c->contact_load) return;
  mjtNum* Fz = d->plugin_state + m->plugin_stateadr[instance];
  for (int i = 0; i < c->n; i++) Fz[i] = 0;
  for (int k = 0; k < d->ncon; k++) {
    const mjContact* con = d->contact + k;
    const int b1 = m->geom_bodyid[con->geom[0]], b2 = m->geom_bodyid[con->geom[1]];
    for (int i = 0; i < c->n; i++) {
      if (c->body[i] == b1 || c->body[i] == b2) {
        mjtNum f6[6];
        mj_contactForce(m, d, k, f6);
        Fz[i] += f6[0];
        break;
      }
    }
  }
}

mjPLUGIN_LIB_INIT(agv_mj_wheel_law) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = PLUGIN_NAME;
  plugin.capabilityflags = mjPLUGIN_PASSIVE;
  plugin.nattribute = kNumAttributes;
  plugin.attributes = kAttributes;
  plugin.nstate = nstate;
  plugin.init = init;
  plugin.destroy = destroy;
  plugin.copy = copy;
  plugin.reset = reset;
  plugin.compute = compute;
  plugin.advance = advance;
  mjp_registerPlugin(&plugin);
}
