// agv-mj wheel law as a native MuJoCo engine plugin ("agv_mj.wheel_law").
//
// One instance per vehicle, like MuJoCo's cable plugin: every wheel body of the
// vehicle carries <plugin instance="..."/>, and the instance finds its wheels
// through m->body_plugin (in body order), each wheel's radius from its
// collision sphere and its spin inertia (body inertia about the spin axle plus
// the spin joint's armature) from the model. The attributes carry only what
// the model does not hold: the force-law constants, one number per wheel body
// (in the order the bodies appear in the model) or one for the vehicle.
//
// The law (wheel_law.h; the Python reference is agv_mj/mujoco/law.py):
//   lateral      -C_alpha * slip angle (brush tyre: saturating at mu F_z), or Coulomb -k_cn F_z sat(v_lat)
//   rolling      couple R * (-f_r F_z sat(v_long)) about the ground's lateral axis
//   longitudinal -c_slip * (slip velocity of the contact material point),
//                c_slip = (I_spin + armature) / (R^2 tau_slip)
//   spin damping the spin joint's damping D moved to the rolling spin:
//                -D (slip velocity) / R on the spin dof, so MuJoCo's -D omega
//                becomes -D v_long / R (the slip no longer brakes the motor)
//   slipping     a wheel with c_kappa > 0 (longitudinal slip, docs/limits.md): no tie; the tyre's
//                combined-slip force (brush, or Magic Formula with mf_x) at kappa = -(slip velocity)
//                / |v_long|, MuJoCo's spin damping as it is
//   brake        the control of a zero-gear actuator on the spin joint (N m): -|T_b| sat(omega)
//                on the spin dof
// applied at the contact point, the rim's lowest point (below the wheel centre
// for an upright wheel, R a_z across for a cambered one), into qfrc_passive.
//
// Normal load: "prescribed" (attribute fz) or "contact": the wheel's normal
// contact force, read in the advance callback (after the step's solver) and
// cached in plugin_state for the next passive stage.
//
// Configuration problems make init fail with a warning that names the
// attribute, the value and the fix (MuJoCo then refuses to make the mjData);
// the compute path never fails, and no parse writes past what it was given.

#include <math.h>
#include <stdio.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "wheel_law.h"

#define PLUGIN_NAME "agv_mj.wheel_law"
#define V_EPS_MIN 1e-9  // below this the law is too stiff to be finite at rest

// Attribute keys, one constant each.
static const char kCornering[] = "cornering";
static const char kKcn[] = "k_cn";
static const char kMu[] = "mu";
static const char kMfC[] = "mf_c";
static const char kMfE[] = "mf_e";
static const char kCkappa[] = "c_kappa";
static const char kAbsSlip[] = "abs_slip";
static const char kMfX[] = "mf_x";
static const char kOmegaEps[] = "omega_eps";
static const char kPatches[] = "patches";
#define MAX_PATCHES 64
static const char kK1[] = "k1";
static const char kK2[] = "k2";
static const char kTauSlip[] = "tau_slip";
static const char kFz[] = "fz";
static const char kLoad[] = "load";
static const char kVeps[] = "v_eps";
static const char kLaw[] = "regularisation";

static const char* const kAttributes[] = {kCornering, kKcn, kMu, kMfC, kMfE, kCkappa, kK1, kK2, kTauSlip, kFz, kLoad, kVeps, kLaw, kOmegaEps, kPatches, kAbsSlip, kMfX};
enum { kNumAttributes = sizeof(kAttributes) / sizeof(kAttributes[0]) };

// One wheel of an instance.
typedef struct {
  int body, geom;                // the wheel body and its collision sphere
  int chain_begin, chain_len;    // its dofs (it, its ancestors) in Config.chain
  mjtNum radius, c_slip;         // from the model
  mjtNum spin_damping;           // the spin joint's damping (motor viscous, back-EMF), from the model
  mjtNum cornering, k_cn, k1, k2, fz;  // from the attributes
  mjtNum mu, mf_C, mf_E;               // the friction-limited tyre (optional attributes): mu 0 linear, mf_c 0 brush
  mjtNum c_kappa;                      // longitudinal slip stiffness (optional): 0, the tie
  mjtNum abs_slip;                     // anti-lock brake (optional): the slip it holds, 0 none
  mjtNum mf_x[AGV_MF_X];                   // Magic Formula with slip (optional): C_x, E_x, r_Bx1 ... r_Ey1
  int brake;                           // the wheel's brake actuator, -1: none
} Wheel;

// Configuration of one instance, parsed once per model.
typedef struct {
  const mjModel* model;
  int nwheel;
  Wheel* wheel;
  int* chain;          // nwheel x nv at most
  int* wheel_of_geom;  // ngeom: the wheel a geom is the collision sphere of, -1 otherwise
  int alloc_nv, alloc_ngeom;  // the sizes the arrays were made for
  mjtNum v_eps, omega_eps;
  int contact_load, law;
  int npatch;                       // the floor's patches (optional attribute): rows X_min X_max Y_min Y_max mu, world frame
  mjtNum patch[5 * MAX_PATCHES];
} Config;

typedef struct {
  char text[400];
} Message;

// Parse one number at *p (leading blanks skipped); returns 0 when there is none.
static int next_number(const char** p, double* x, int* bad) {
  const char* s = *p;
  while (*s == ' ' || *s == '\t' || *s == '\n') s++;
  if (!*s) return 0;
  char* end = NULL;
  *x = strtod(s, &end);
  *bad = end == s || (*end && *end != ' ' && *end != '\t' && *end != '\n') || !isfinite(*x);
  if (end == s) {  // skip the token that is not a number
    while (*end && *end != ' ' && *end != '\t' && *end != '\n') end++;
  }
  while (*end && *end != ' ' && *end != '\t' && *end != '\n') end++;
  *p = end;
  return 1;
}

// How many blank-separated values an attribute holds (nothing is stored).
static int count_values(const mjModel* m, int instance, const char* key) {
  const char* v = mj_getPluginConfig(m, instance, key);
  if (!v) return 0;
  int n = 0, bad = 0;
  double x;
  while (next_number(&v, &x, &bad)) n++;
  return n;
}

static int check_range(const char* key, double x, mjtNum lo, int strict, Message* msg) {
  if (strict ? !(x > lo) : !(x >= lo)) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' = %g must be %s %g", PLUGIN_NAME, key, x, strict ? ">" : ">=", lo);
    return 0;
  }
  return 1;
}

// A number attribute: one finite value, at least lo (strictly above when strict).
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
  if (!check_range(key, x, lo, strict, msg)) return 0;
  *out = x;
  return 1;
}

// A per-wheel attribute: exactly nwheel finite values >= lo, stored in wheel[i] at offset.
static int read_wheel_numbers(const mjModel* m, int instance, const char* key, mjtNum lo, Config* c, size_t offset, Message* msg) {
  const char* v = mj_getPluginConfig(m, instance, key);
  if (!v || !v[0]) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' is missing; give one number per wheel body (agv-mj writes it)", PLUGIN_NAME, key);
    return 0;
  }
  const char* p = v;
  int n = 0, bad = 0;
  double x;
  while (next_number(&p, &x, &bad)) {
    if (bad) {
      snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' = \"%.64s\": value %d is not a finite number", PLUGIN_NAME, key, v, n + 1);
      return 0;
    }
    if (!check_range(key, x, lo, 0, msg)) return 0;
    if (n < c->nwheel) *(mjtNum*)((char*)(c->wheel + n) + offset) = x;  // never past the wheels
    n++;
  }
  if (n != c->nwheel) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' has %d numbers but the instance is on %d wheel bodies; give one number per wheel body, in the order the bodies appear in the model",
             PLUGIN_NAME, key, n, c->nwheel);
    return 0;
  }
  return 1;
}

// A Magic Formula tyre's coefficients (optional; absent or empty: none): AGV_MF_X finite numbers per wheel body.
static int read_mf_x(const mjModel* m, int instance, Config* c, Message* msg) {
  const char* v = mj_getPluginConfig(m, instance, kMfX);
  if (!v || !v[0]) return 1;
  const char* p = v;
  int n = 0, bad = 0;
  double x;
  while (next_number(&p, &x, &bad)) {
    if (bad) {
      snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s': value %d is not a finite number", PLUGIN_NAME, kMfX, n + 1);
      return 0;
    }
    if (n < AGV_MF_X * c->nwheel) c->wheel[n / AGV_MF_X].mf_x[n % AGV_MF_X] = x;  // never past the wheels
    n++;
  }
  if (n != AGV_MF_X * c->nwheel) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' has %d numbers; give %d per wheel body (%d bodies): C_x E_x r_Bx1 r_Bx2 r_Cx1 r_Ex1 r_By1 r_By2 r_Cy1 r_Ey1",
             PLUGIN_NAME, kMfX, n, AGV_MF_X, c->nwheel);
    return 0;
  }
  return 1;
}

// The floor's patches: 5 numbers each (X_min X_max Y_min Y_max mu), min < max, mu >= 0.01; absent or empty: none.
static int read_patches(const mjModel* m, int instance, Config* c, Message* msg) {
  c->npatch = 0;
  const char* v = mj_getPluginConfig(m, instance, kPatches);
  if (!v || !v[0]) return 1;
  const char* p = v;
  int n = 0, bad = 0;
  double x, row[5];
  while (next_number(&p, &x, &bad)) {
    if (bad) {
      snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s': value %d is not a finite number", PLUGIN_NAME, kPatches, n + 1);
      return 0;
    }
    if (n >= 5 * MAX_PATCHES) {
      snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' has more than %d patches", PLUGIN_NAME, kPatches, MAX_PATCHES);
      return 0;
    }
    row[n % 5] = x;
    c->patch[n] = x;
    n++;
    if (n % 5 == 0 && !(row[0] < row[1] && row[2] < row[3] && row[4] >= 0.01)) {
      snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s': patch %d is not X_min < X_max, Y_min < Y_max, mu >= 0.01", PLUGIN_NAME, kPatches, n / 5);
      return 0;
    }
  }
  if (n % 5) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' has %d numbers; give 5 per patch: X_min X_max Y_min Y_max mu", PLUGIN_NAME, kPatches, n);
    return 0;
  }
  c->npatch = n / 5;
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

// The instance's wheel bodies, in body order: each with one hinge (its spin axle) and a collision sphere.
static int find_wheels(const mjModel* m, int instance, Config* c, Message* msg) {
  if (m->body_plugin[0] == instance) {
    snprintf(msg->text, sizeof(msg->text), "%s: instance %d is on the world body; it belongs in the wheel bodies", PLUGIN_NAME, instance);
    return 0;
  }
  int n = 0;
  for (int b = 1; b < m->nbody; b++) {
    if (m->body_plugin[b] != instance) continue;
    if (m->body_jntnum[b] != 1 || m->jnt_type[m->body_jntadr[b]] != mjJNT_HINGE) {
      snprintf(msg->text, sizeof(msg->text), "%s: body %d (instance %d) needs exactly one hinge joint, its spin axle", PLUGIN_NAME, b, instance);
      return 0;
    }
    int geom = -1;
    for (int g = m->body_geomadr[b]; g < m->body_geomadr[b] + m->body_geomnum[b]; g++) {
      if (m->geom_type[g] == mjGEOM_SPHERE) {
        geom = g;
        break;
      }
    }
    if (geom < 0 || !(m->geom_size[3 * geom] > 0)) {
      snprintf(msg->text, sizeof(msg->text), "%s: body %d (instance %d) has no collision sphere to take the wheel radius from", PLUGIN_NAME, b, instance);
      return 0;
    }
    if (n < c->nwheel) {
      c->wheel[n].body = b;
      c->wheel[n].geom = geom;
    }
    n++;
  }
  if (n == 0) {
    snprintf(msg->text, sizeof(msg->text), "%s: instance %d is on no body; put <plugin instance=\"...\"/> in each wheel body", PLUGIN_NAME, instance);
    return 0;
  }
  if (n != c->nwheel) {
    snprintf(msg->text, sizeof(msg->text), "%s: instance %d is on %d wheel bodies but attribute '%s' has %d numbers; give one number per wheel body", PLUGIN_NAME, instance, n, kFz,
             c->nwheel);
    return 0;
  }
  return 1;
}

static void free_config(Config* c) {
  if (!c) return;
  free(c->wheel);
  free(c->chain);
  free(c->wheel_of_geom);
  free(c);
}

// Allocate for the wheels the fz attribute names (the state size) and this model.
static Config* new_config(const mjModel* m, int instance) {
  Config* c = (Config*)calloc(1, sizeof(Config));
  if (!c) return NULL;
  c->nwheel = count_values(m, instance, kFz);
  const int nw = c->nwheel > 0 ? c->nwheel : 1;
  c->wheel = (Wheel*)calloc(nw, sizeof(Wheel));
  c->chain = (int*)calloc((size_t)nw * (m->nv > 0 ? m->nv : 1), sizeof(int));
  c->wheel_of_geom = (int*)calloc(m->ngeom > 0 ? m->ngeom : 1, sizeof(int));
  if (!c->wheel || !c->chain || !c->wheel_of_geom) {
    free_config(c);
    return NULL;
  }
  c->alloc_nv = m->nv;
  c->alloc_ngeom = m->ngeom;
  return c;
}

// Parse and check for model m; on a problem return 0 with the message (the config is then not usable).
static int parse_config(const mjModel* m, int instance, Config* c, Message* msg) {
  c->model = m;
  mjtNum tau;
  if (c->nwheel == 0) {
    snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' is missing or empty; give the normal load of each wheel body, in the order the bodies appear in the model", PLUGIN_NAME, kFz);
    return 0;
  }
  if (!find_wheels(m, instance, c, msg)) return 0;
  if (!read_wheel_numbers(m, instance, kCornering, 0, c, offsetof(Wheel, cornering), msg)) return 0;
  if (!read_wheel_numbers(m, instance, kKcn, 0, c, offsetof(Wheel, k_cn), msg)) return 0;
  // The tyre attributes are optional (models written before them): absent, every tyre is linear (mu 0) or brush (mf_c 0).
  const char* const tyre[] = {kMu, kMfC, kMfE, kCkappa, kAbsSlip};
  const size_t at[] = {offsetof(Wheel, mu), offsetof(Wheel, mf_C), offsetof(Wheel, mf_E), offsetof(Wheel, c_kappa), offsetof(Wheel, abs_slip)};
  for (int k = 0; k < 5; k++) {
    const char* v = mj_getPluginConfig(m, instance, tyre[k]);
    if (v && v[0] && !read_wheel_numbers(m, instance, tyre[k], k == 2 ? -INFINITY : 0, c, at[k], msg)) return 0;
  }
  // The brakes' regularisation (optional: models written before it have no brakes).
  c->omega_eps = 0;
  const char* oe = mj_getPluginConfig(m, instance, kOmegaEps);
  if (oe && oe[0] && !read_number(m, instance, kOmegaEps, 0, 1, &c->omega_eps, msg)) return 0;
  if (!read_wheel_numbers(m, instance, kK1, 0, c, offsetof(Wheel, k1), msg)) return 0;
  if (!read_wheel_numbers(m, instance, kK2, 0, c, offsetof(Wheel, k2), msg)) return 0;
  if (!read_wheel_numbers(m, instance, kFz, 0, c, offsetof(Wheel, fz), msg)) return 0;
  if (!read_number(m, instance, kTauSlip, 0, 1, &tau, msg)) return 0;
  if (!read_number(m, instance, kVeps, V_EPS_MIN, 0, &c->v_eps, msg)) return 0;
  if (!read_choice(m, instance, kLoad, "prescribed", "contact", &c->contact_load, msg)) return 0;
  if (!read_choice(m, instance, kLaw, "compact", "smooth", &c->law, msg)) return 0;
  if (!read_patches(m, instance, c, msg)) return 0;
  if (!read_mf_x(m, instance, c, msg)) return 0;
  for (int g = 0; g < m->ngeom; g++) c->wheel_of_geom[g] = -1;
  int used = 0;
  for (int i = 0; i < c->nwheel; i++) {
    Wheel* w = c->wheel + i;
    if (w->mf_C > 0 && w->c_kappa > 0 && !(w->mf_x[0] >= 1.0)) {
      snprintf(msg->text, sizeof(msg->text), "%s: wheel body %d has a Magic Formula tyre with slip (mf_c, c_kappa > 0) but attribute '%s' gives it C_x = %g; give C_x >= 1 and the combined-slip coefficients (agv-mj writes them)",
               PLUGIN_NAME, i + 1, kMfX, w->mf_x[0]);
      return 0;
    }
    w->radius = m->geom_size[3 * w->geom];
    w->c_slip = spin_inertia(m, w->body) / (w->radius * w->radius) / tau;
    w->spin_damping = m->dof_damping[m->jnt_dofadr[m->body_jntadr[w->body]]];
    w->chain_begin = used;
    w->chain_len = dof_chain(m, w->body, c->chain + used);
    used += w->chain_len;
    c->wheel_of_geom[w->geom] = i;
    w->brake = -1;  // the wheel's brake: the first actuator on its spin joint with gear 0 (it applies no force itself)
    for (int a = 0; a < m->nu && w->brake < 0; a++)
      if (m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_trnid[2 * a] == m->body_jntadr[w->body] && m->actuator_gear[6 * a] == 0) w->brake = a;
    if (w->brake >= 0 && !(c->omega_eps > 0)) {
      snprintf(msg->text, sizeof(msg->text), "%s: attribute '%s' is missing: the wheels have brakes (zero-gear actuators on their spin joints); give the brakes' regularisation in rad/s, e.g. 0.5", PLUGIN_NAME, kOmegaEps);
      return 0;
    }
  }
  return 1;
}

static int nstate(const mjModel* m, int instance) {
  return count_values(m, instance, kFz);  // the cached normal load of each wheel
}

static int init(const mjModel* m, mjData* d, int instance) {
  Config* c = new_config(m, instance);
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
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  for (int i = 0; i < c->nwheel; i++) state[i] = c->wheel[i].fz;
  return 0;
}

static void destroy(mjData* d, int instance) {
  free_config((Config*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  // dest already holds a configuration (its own, or the one init made for a new mjData): replace it.
  free_config((Config*)dest->plugin_data[instance]);
  dest->plugin_data[instance] = 0;
  const Config* s = (const Config*)src->plugin_data[instance];
  Config* c = s ? new_config(m, instance) : NULL;
  if (c && c->nwheel == s->nwheel) {
    memcpy(c->wheel, s->wheel, sizeof(Wheel) * s->nwheel);
    memcpy(c->chain, s->chain, sizeof(int) * (size_t)s->nwheel * (m->nv > 0 ? m->nv : 1));
    memcpy(c->wheel_of_geom, s->wheel_of_geom, sizeof(int) * (m->ngeom > 0 ? m->ngeom : 1));
    c->model = s->model;
    c->v_eps = s->v_eps;
    c->omega_eps = s->omega_eps;
    c->npatch = s->npatch;
    memcpy(c->patch, s->patch, sizeof(c->patch));
    c->contact_load = s->contact_load;
    c->law = s->law;
  } else if (c) {
    c->model = NULL;  // re-parsed on first use
  }
  dest->plugin_data[instance] = (uintptr_t)c;
}

static void reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)m;
  (void)instance;
  const Config* c = (const Config*)plugin_data;
  if (!c || !c->model) return;
  for (int i = 0; i < c->nwheel; i++) plugin_state[i] = c->wheel[i].fz;
}

// The configuration for the model being stepped (mujoco.rollout may step one
// mjData with several models of one size); NULL, and no force, if it is not usable.
static const Config* config_for(const mjModel* m, mjData* d, int instance) {
  Config* c = (Config*)d->plugin_data[instance];
  if (!c) return NULL;
  if (c->model != m) {
    Message msg;
    if (c->nwheel != count_values(m, instance, kFz) || m->nv > c->alloc_nv || m->ngeom > c->alloc_ngeom || !parse_config(m, instance, c, &msg)) {
      c->model = NULL;
      return NULL;
    }
  }
  return c;
}

// a x b, as mju_cross computes it (inlined: a call into libmujoco per product costs more than the product).
static inline void cross3(mjtNum* res, const mjtNum* a, const mjtNum* b) {
  res[0] = a[1] * b[2] - a[2] * b[1];
  res[1] = a[2] * b[0] - a[0] * b[2];
  res[2] = a[0] * b[1] - a[1] * b[0];
}

static void compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  if (!(capability_bit & mjPLUGIN_PASSIVE)) return;
  const Config* c = config_for(m, d, instance);
  if (!c) return;
  const mjtNum* load = d->plugin_state + m->plugin_stateadr[instance];
  const mjtNum eps = c->v_eps;
  for (int i = 0; i < c->nwheel; i++) {
    const Wheel* wh = c->wheel + i;
    const mjtNum Fz = load[i];
    const int b = wh->body;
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
    const mjtNum* wf = d->cvel + 6 * m->body_parentid[b];  // the fork's (or chassis's): no spin
    const mjtNum R = wh->radius;
    const mjtNum rB[3] = {xpos[0] - pc[0], xpos[1] - pc[1], xpos[2] - pc[2]};
    // Contact point: the rim's lowest point, B + R e, e = (a_z a - z) / cos(gamma); horizontally R a_z n.
    const mjtNum cg = sqrt(1 - axis[2] * axis[2]);
    const mjtNum off[3] = {R * axis[2] * n[0], R * axis[2] * n[1], -R * cg};
    mjtNum wxr[3];
    cross3(wxr, w, rB);
    const mjtNum vB[3] = {vlin[0] + wxr[0], vlin[1] + wxr[1], vlin[2] + wxr[2]};
    cross3(wxr, wf, off);  // the fork's point at the contact moves with the fork's rotation
    const mjtNum vP[3] = {vB[0] + wxr[0], vB[1] + wxr[1], vB[2] + wxr[2]};
    cross3(wxr, w, off);
    const mjtNum vC[3] = {vB[0] + wxr[0], vB[1] + wxr[1], vB[2] + wxr[2]};
    const mjtNum v_long = h[0] * vP[0] + h[1] * vP[1];
    const mjtNum v_lat = n[0] * vP[0] + n[1] * vP[1];
    const mjtNum v_slip = h[0] * vC[0] + h[1] * vC[1];
    const mjtNum speed = sqrt(vP[0] * vP[0] + vP[1] * vP[1]);
    // The shared side-force law; a wheel without cornering stiffness (a Coulomb caster) skips
    // its slip angle, whose term is then 0 (the same force, up to the sign of a zero).
    const mjtNum alpha = wh->cornering != 0 ? agv_slip_angle(v_long, v_lat, eps, c->law) : 0.0;
    // The floor's friction at the contact point's world position (its patches), else the tyre's.
    const mjtNum mu = c->npatch ? agv_floor_mu(xpos[0] + off[0], xpos[1] + off[1], wh->mu, c->npatch, c->patch) : wh->mu;
    const mjtNum F_roll = agv_rolling_force(v_long, speed, Fz, wh->k1, wh->k2, eps, c->law);
    const int slipping = wh->c_kappa > 0;
    mjtNum F_slip, F_lat, kappa = 0.0;
    if (slipping) {  // the tyre under combined slip (vehicle/wheel_law.py slipping_forces)
      mjtNum Fx, Fy;
      kappa = -v_slip / agv_soft_abs(v_long, eps, c->law);
      agv_slip_force(kappa, alpha, wh->c_kappa, wh->cornering, Fz, mu, wh->mf_C, wh->mf_E, wh->fz, wh->mf_x, &Fx, &Fy);
      F_slip = Fx;
      F_lat = Fy + -wh->k_cn * Fz * agv_sat(v_lat, eps, c->law);
    } else {  // the side-force law and the stiff tie
      F_lat = agv_lateral_force(alpha, wh->cornering, v_lat, Fz, wh->k_cn, mu, wh->mf_C, wh->mf_E, wh->fz, eps, c->law);
      F_slip = -wh->c_slip * v_slip;
    }
    mjtNum force[3], torque[3];
    for (int k = 0; k < 3; k++) {
      force[k] = F_slip * h[k] + F_lat * n[k];
      torque[k] = F_roll * R / cg * n[k];  // the rolling couple about the ground's lateral axis: R F_roll on the axle
    }
    // Generalised force of the wrench at the contact point: J^T (f, tau) through the dof motions cdof.
    const mjtNum rP[3] = {rB[0] + off[0], rB[1] + off[1], rB[2] + off[2]};
    mjtNum tc[3];
    cross3(tc, rP, force);
    for (int k = 0; k < 3; k++) tc[k] += torque[k];
    const int* chain = c->chain + wh->chain_begin;
    for (int q = 0; q < wh->chain_len; q++) {
      const int j = chain[q];
      const mjtNum* cd = d->cdof + 6 * j;
      d->qfrc_passive[j] += (cd[0] * tc[0] + cd[1] * tc[1] + cd[2] * tc[2]) + (cd[3] * force[0] + cd[4] * force[1] + cd[5] * force[2]);
    }
    // The spin joint's damping (MuJoCo's, implicit) acts at the wheel's spin; move it to the rolling spin
    // v_long / R, so that the slip speed the tie needs does not brake the motor: -D omega + D (omega - v_long / R).
    if (!slipping) d->qfrc_passive[chain[0]] -= wh->spin_damping * v_slip / R;
    // The brake on the spin (a rolling wheel's reaches the ground through the tie).
    if (wh->brake >= 0)  // (an anti-lock brake releases with the slip)
      d->qfrc_passive[chain[0]] += agv_brake_torque(d->ctrl[wh->brake] * agv_abs_release(kappa, v_long, wh->abs_slip, eps, c->law), d->qvel[chain[0]], c->omega_eps, c->law);
  }
}

// After the step's solver: cache each wheel's normal contact force (contact mode).
static void advance(const mjModel* m, mjData* d, int instance) {
  const Config* c = config_for(m, d, instance);
  if (!c || !c->contact_load) return;
  mjtNum* load = d->plugin_state + m->plugin_stateadr[instance];
  for (int i = 0; i < c->nwheel; i++) load[i] = 0;
  for (int k = 0; k < d->ncon; k++) {
    const mjContact* con = d->contact + k;
    int i = con->geom[0] >= 0 && con->geom[0] < m->ngeom ? c->wheel_of_geom[con->geom[0]] : -1;
    if (i < 0 && con->geom[1] >= 0 && con->geom[1] < m->ngeom) i = c->wheel_of_geom[con->geom[1]];
    if (i < 0 || con->efc_address < 0) continue;
    if (con->dim == 1) {
      load[i] += d->efc_force[con->efc_address];  // a frictionless contact's one row is its normal force
    } else {
      mjtNum f6[6];
      mj_contactForce(m, d, k, f6);
      load[i] += f6[0];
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
