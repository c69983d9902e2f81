// agv-mj wheel law as a native MuJoCo engine plugin ("agv_mj.wheel_law").
//
// One instance per wheel: the wheel body carries <plugin instance="..."/>, and
// the instance finds its body through m->body_plugin, its radius from the
// body's collision sphere and its spin inertia (body inertia about the spin
// axle plus the spin joint's armature) from the model. The attributes carry
// only what the model does not hold: the force-law constants.
//
// The law (wheel_law.h; the Python reference is agv_mj/mujoco/law.py):
//   lateral      -C_alpha * slip angle, or Coulomb -k_cn F_z sat(v_lat)
//   rolling      moment R * (-f_r F_z sat(v_long)) about the spin axle
//   longitudinal -c_slip * (slip velocity of the contact material point),
//                c_slip = (I_spin + armature) / (R^2 tau_slip)
// applied at the contact point below the wheel centre into qfrc_passive.
//
// Normal load: "prescribed" (attribute fz) or "contact": the wheel's normal
// contact force, read in the advance callback (after the step's solver) and
// cached in plugin_state for the next passive stage.
//
// Configuration problems make init fail with a warning that names the
// attribute, the value and the fix (MuJoCo then refuses to make the mjData);
// the compute path never fails.

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "wheel_law.h"

#define PLUGIN_NAME "agv_mj.wheel_law"
#define V_EPS_MIN 1e-9  // below this the law is too stiff to be finite at rest

// Attribute keys, one constant each.
static const char kCornering[] = "cornering";
static const char kKcn[] = "k_cn";
static const char kK1[] = "k1";
static const char kK2[] = "k2";
static const char kTauSlip[] = "tau_slip";
static const char kFz[] = "fz";
static const char kLoad[] = "load";
static const char kVeps[] = "v_eps";
static const char kLaw[] = "regularisation";

static const char* const kAttributes[] = {kCornering, kKcn, kK1, kK2, kTauSlip, kFz, kLoad, kVeps, kLaw};
enum { kNumAttributes = sizeof(kAttributes) / sizeof(kAttributes[0]) };

// Configuration of one instance, parsed once per model.
typedef struct {
  const mjModel* model;
  int body, geom;  // the wheel body and its collision sphere
  int nchain;      // dofs that move the wheel body (it, its ancestors)
  int* chain;
  mjtNum radius, c_slip;
  mjtNum cornering, k_cn, k1, k2, fz, v_eps;
  int contact_load, law;
} Config;

typedef struct {
  char text[400];
} Message;

// A number attribute: finite, at least lo (strictly above when strict).
static int read_number(const mjModel* m, int instance, const char* key, mjtNum lo, int strict, mjtNum* out, Message* msg) {
  const char* v = mj_getPluginConfig(m, instance, key);
  if (!v || !v[0]) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' is missing; give %s=\"<number>\" on the instance (agv-mj writes it)", PLUGIN_NAME, key, key);
    return 0;
  }
  char* end = NULL;
  double x = strtod(v, &end);
  while (end && (*end == ' ' || *end == '\t')) end++;
  if (end == v || (end && *end) || !isfinite(x)) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' = \"%.64s\" is not a finite number", PLUGIN_NAME, key, v);
    return 0;
  }
  if (strict ? !(x > lo) : !(x >= lo)) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' = %g must be %s %g", PLUGIN_NAME, key, x, strict ? ">" : ">=", lo);
    return 0;
  }
  *out = x;
  return 1;
}

static int read_choice(const mjModel* m, int instance, const char* key, const char* a, const char* b, int* out, Message* msg) {
  const char* v = mj_getPluginConfig(m, instance, key);
  if (v && !strcmp(v, a)) {
    *out = 0;
    return 1;
  }
  if (v && !strcmp(v, b)) {
    *out = 1;
    return 1;
  }
  snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' = \"%.64s\" is not a valid choice; valid choices: %s, %s", PLUGIN_NAME, key, v ? v : "", a, b);
  return 0;
}

// The wheel body of an instance: exactly one body, not the world, with a spin hinge and a collision sphere.
static int find_wheel(const mjModel* m, int instance, Config* c, Message* msg) {
  c->body = -1;
  for (int b = 0; b < m->nbody; b++) {
    if (m->body_plugin[b] != instance) continue;
    if (c->body >= 0) {
      snprintf(msg->text, sizeof(msg->text), "%s: instance %d is on two bodies (%d and %d); give every wheel its own instance", PLUGIN_NAME, instance, c->body, b);
      return 0;
    }
    c->body = b;
  }
  if (c->body < 0) {
    snprintf(msg->text, sizeof(msg->text), "%s: instance %d is on no body; put <plugin instance=\"...\"/> in the wheel's body", PLUGIN_NAME, instance);
    return 0;
  }
  if (c->body == 0) {
    snprintf(msg->text, sizeof(msg->text), "%s: instance %d is on the world body; it belongs in a wheel body", PLUGIN_NAME, instance);
    return 0;
  }
  int b = c->body;
  if (m->body_jntnum[b] != 1 || m->jnt_type[m->body_jntadr[b]] != mjJNT_HINGE) {
    snprintf(msg->text, sizeof(msg->text), "%s: body %d (instance %d) needs exactly one hinge joint, its spin axle", PLUGIN_NAME, b, instance);
    return 0;
  }
  c->geom = -1;
  for (int g = m->body_geomadr[b]; g < m->body_geomadr[b] + m->body_geomnum[b]; g++) {
    if (m->geom_type[g] == mjGEOM_SPHERE) {
      c->geom = g;
      break;
    }
  }
  if (c->geom < 0 || !(m->geom_size[3 * c->geom] > 0)) {
    snprintf(msg->text, sizeof(msg->text), "%s: body %d (instance %d) has no collision sphere to take the wheel radius from", PLUGIN_NAME, b, instance);
    return 0;
  }
  return 1;
}

// Spin inertia about the axle: the body's inertia along the joint axis plus the armature.
static mjtNum spin_inertia(const mjModel* m, int b) {
  int j = m->body_jntadr[b];
  mjtNum conj[4], a[3];
  mju_negQuat(conj, m->body_iquat + 4 * b);
  mju_rotVecQuat(a, m->jnt_axis + 3 * j, conj);
  const mjtNum* I = m->body_inertia + 3 * b;
  return I[0] * a[0] * a[0] + I[1] * a[1] * a[1] + I[2] * a[2] * a[2] + m->dof_armature[m->jnt_dofadr[j]];
}

// Every dof whose motion moves body b, from its own up to the root.
static int dof_chain(const mjModel* m, int b, int* chain) {
  int n = 0;
  while (b > 0 && m->body_dofnum[b] == 0) b = m->body_parentid[b];
  if (b <= 0) return 0;
  for (int j = m->body_dofadr[b] + m->body_dofnum[b] - 1; j >= 0; j = m->dof_parentid[j]) chain[n++] = j;
  return n;
}

// Parse and check; on a problem return 0 with the message (the config is then not usable).
static int parse_config(const mjModel* m, int instance, Config* c, Message* msg) {
  int* chain = c->chain;
  memset(c, 0, sizeof(*c));
  c->chain = chain;
  c->model = m;
  mjtNum tau;
  if (!find_wheel(m, instance, c, msg)) return 0;
  if (!read_number(m, instance, kCornering, 0, 0, &c->cornering, msg)) return 0;
  if (!read_number(m, instance, kKcn, 0, 0, &c->k_cn, msg)) return 0;
  if (!read_number(m, instance, kK1, 0, 0, &c->k1, msg)) return 0;
  if (!read_number(m, instance, kK2, 0, 0, &c->k2, msg)) return 0;
  if (!read_number(m, instance, kTauSlip, 0, 1, &tau, msg)) return 0;
  if (!read_number(m, instance, kFz, 0, 0, &c->fz, msg)) return 0;
  if (!read_number(m, instance, kVeps, V_EPS_MIN, 0, &c->v_eps, msg)) return 0;
  if (!read_choice(m, instance, kLoad, "prescribed", "contact", &c->contact_load, msg)) return 0;
  if (!read_choice(m, instance, kLaw, "compact", "smooth", &c->law, msg)) return 0;
  c->radius = m->geom_size[3 * c->geom];
  c->c_slip = spin_inertia(m, c->body) / (c->radius * c->radius) / tau;
  c->nchain = dof_chain(m, c->body, c->chain);
  return 1;
}

static Config* new_config(const mjModel* m) {
  Config* c = (Config*)calloc(1, sizeof(Config));
  if (!c) return NULL;
  c->chain = (int*)calloc(m->nv > 0 ? m->nv : 1, sizeof(int));
  if (!c->chain) {
    free(c);
    return NULL;
  }
  return c;
}

static void free_config(Config* c) {
  if (c) free(c->chain);
  free(c);
}

static int nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return 1;  // the cached normal load
}

static int init(const mjModel* m, mjData* d, int instance) {
  Config* c = new_config(m);
  Message msg = {{0}};
  if (!c) {
    mju_warning("%s: out of memory", PLUGIN_NAME);
    return -1;
  }
  if (!parse_config(m, instance, c, &msg)) {
    mju_warning("%s", msg.text);
    free_config(c);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)c;
  d->plugin_state[m->plugin_stateadr[instance]] = c->fz;
  return 0;
}

static void destroy(mjData* d, int instance) {
  free_config((Config*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  const Config* s = (const Config*)src->plugin_data[instance];
  Config* c = new_config(m);
  if (c && s) {
    int* chain = c->chain;
    memcpy(c, s, sizeof(Config));
    c->chain = chain;
    memcpy(c->chain, s->chain, sizeof(int) * (m->nv > 0 ? m->nv : 1));
  }
  dest->plugin_data[instance] = (uintptr_t)c;
}

static void reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)m;
  (void)instance;
  const Config* c = (const Config*)plugin_data;
  plugin_state[0] = c ? c->fz : 0;
}

// The configuration for the model being stepped (mujoco.rollout may step one
// mjData with several models of one size); NULL, and no force, if it is not usable.
static const Config* config_for(const mjModel* m, mjData* d, int instance) {
  Config* c = (Config*)d->plugin_data[instance];
  if (!c) return NULL;
  if (c->model != m) {
    Message msg;
    if (!parse_config(m, instance, c, &msg)) {
      c->model = NULL;
      return NULL;
    }
  }
  return c;
}

static void compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  if (!(capability_bit & mjPLUGIN_PASSIVE)) return;
  const Config* c = config_for(m, d, instance);
  if (!c) return;
  const mjtNum Fz = d->plugin_state[m->plugin_stateadr[instance]];
  const int b = c->body;
  const mjtNum* xpos = d->xpos + 3 * b;
  const mjtNum* xmat = d->xmat + 9 * b;
  // Spin axis (local y) in world; heading h = axis x up, lateral n = up x h.
  const mjtNum axis[3] = {xmat[1], xmat[4], xmat[7]};
  mjtNum h[3] = {axis[1], -axis[0], 0};
  const mjtNum hn = sqrt(h[0] * h[0] + h[1] * h[1]);
  h[0] /= hn;
  h[1] /= hn;
  const mjtNum n[3] = {-h[1], h[0], 0};
  // Velocities from the body's spatial velocity at its tree's centre of mass.
  const mjtNum* pc = d->subtree_com + 3 * m->body_rootid[b];
  const mjtNum* w = d->cvel + 6 * b;
  const mjtNum* vlin = w + 3;
  const mjtNum R = c->radius;
  const mjtNum rB[3] = {xpos[0] - pc[0], xpos[1] - pc[1], xpos[2] - pc[2]};
  mjtNum wxr[3];
  mju_cross(wxr, w, rB);
  const mjtNum vB[3] = {vlin[0] + wxr[0], vlin[1] + wxr[1], vlin[2] + wxr[2]};
  const mjtNum rC[3] = {0, 0, -R};
  mju_cross(wxr, w, rC);
  const mjtNum vC[3] = {vB[0] + wxr[0], vB[1] + wxr[1], vB[2] + wxr[2]};
  const mjtNum v_long = h[0] * vB[0] + h[1] * vB[1];
  const mjtNum v_lat = n[0] * vB[0] + n[1] * vB[1];
  const mjtNum v_slip = h[0] * vC[0] + h[1] * vC[1];
  const mjtNum speed = sqrt(vB[0] * vB[0] + vB[1] * vB[1]);
  const mjtNum eps = c->v_eps;
  const mjtNum alpha = agv_slip_angle(v_long, v_lat, eps, c->law);
  const mjtNum F_lat = agv_lateral_force(alpha, c->cornering, v_lat, Fz, c->k_cn, eps, c->law);
  const mjtNum F_roll = agv_rolling_force(v_long, speed, Fz, c->k1, c->k2, eps, c->law);
  const mjtNum F_slip = -c->c_slip * v_slip;
  mjtNum force[3], torque[3];
  for (int k = 0; k < 3; k++) {
    force[k] = F_slip * h[k] + F_lat * n[k];
    torque[k] = F_roll * R * axis[k];
  }
  // Generalised force of the wrench at the contact point: J^T (f, tau) through the dof motions cdof.
  const mjtNum rP[3] = {rB[0], rB[1], rB[2] - R};
  mjtNum tc[3];
  mju_cross(tc, rP, force);
  for (int k = 0; k < 3; k++) tc[k] += torque[k];
  for (int i = 0; i < c->nchain; i++) {
    const int j = c->chain[i];
    const mjtNum* cd = d->cdof + 6 * j;
    d->qfrc_passive[j] += (cd[0] * tc[0] + cd[1] * tc[1] + cd[2] * tc[2]) + (cd[3] * force[0] + cd[4] * force[1] + cd[5] * force[2]);
  }
}

// After the step's solver: cache the wheel's normal contact force (contact mode).
static void advance(const mjModel* m, mjData* d, int instance) {
  const Config* c = config_for(m, d, instance);
  if (!c || !c->contact_load) return;
  mjtNum Fz = 0;
  for (int k = 0; k < d->ncon; k++) {
    const mjContact* con = d->contact + k;
    if (con->geom[0] == c->geom || con->geom[1] == c->geom) {
      mjtNum f6[6];
      mj_contactForce(m, d, k, f6);
      Fz += f6[0];
    }
  }
  d->plugin_state[m->plugin_stateadr[instance]] = Fz;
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
