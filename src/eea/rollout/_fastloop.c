/* Closed-loop rollouts of any eea robot in plain C against the wheel's libmujoco.
 *
 * One call runs n independent (simulator, controller) rollouts on nthread threads (the
 * caller's included). Each thread owns a copy of the model and one mjData; a simulation's
 * field values (masses with inertia scaled by the same factor, frictions, gains, force
 * limits, dampings; the table comes from eea.robot.parameters) are written into the thread's
 * model, then mj_setConst, only when they differ from the previous simulation it ran.
 * Network sizes, input channels, actuators and the genome's block offsets come from
 * Python in the job, and every index is checked against the model before anything runs. Simulations are
 * handed out in small chunks of consecutive ones from an atomic counter; every simulation
 * starts from the same keyframe (or its own recorded pose) and depends on nothing else, so results do not depend on
 * nthread or on which thread ran what.
 *
 * The sensor convention, network and recording are those of eea/rollout/numpy_engine.py
 * (the reference): at control step t the controller sees jointpos inputs from the current
 * state (range mapped onto [-1, 1], clipped) and every other input as MuJoCo computed it
 * during the previous physics step (from the initial state at t = 0), each delayed by
 * its sensor's lag; the centre of mass of the root's subtree is recorded for states
 * 0..steps.
 */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

/* Input codes (eea/wiring.py) and write codes (eea/parameters.py). */
#define IN_TOUCH 0
#define IN_JOINTPOS 1
#define IN_SCALED 2
#define W_BODY_MASS 0
#define W_GEOM_FRICTION 1
#define W_SERVO_GAIN 2
#define W_GEAR 3
#define W_FORCE_LIMIT 4
#define W_DOF_DAMPING 5
#define W_DOF_ARMATURE 6
#define W_DOF_FRICTIONLOSS 7
#define W_SERVO_KV 8
#define W_GEOM_SOLREF 9
/* a body_length field's writes (eea/robot/stretch.py: the same rule, operation for operation) */
#define W_LENGTH_BODY 10
#define W_LENGTH_GEOM 11
#define W_LENGTH_SITE 12
#define W_LENGTH_CHILD 13
#define W_LENGTH_TREE 14
#include "_lengths.h"

typedef struct {
  int32_t n, steps, substeps, key, root;
  /* network sizes and the genome's block offsets (eea.robot.controller.Shape) */
  int32_t n_in, n_hidden, n_out, n_weights;
  int32_t off_w_in, off_b1, off_rec, off_out, off_b2;
  /* inputs (eea.robot.wiring) */
  int32_t n_sensors;
  const int32_t* in_kind;    /* (n_in,) */
  const int32_t* in_adr;     /* (n_in,) sensordata or qpos address */
  const int32_t* in_sensor;  /* (n_in,) whose lag applies */
  const double* in_offset;   /* (n_in,) */
  const double* in_scale;    /* (n_in,) */
  /* outputs */
  const int32_t* act_id;     /* (n_out,) */
  const double* act_centre;  /* (n_out,) */
  const double* act_half;    /* (n_out,) */
  /* simulator fields (eea.robot.parameters) */
  int32_t n_fields, n_writes;
  const int32_t* write_column;  /* (n_writes,) */
  const int32_t* write_code;    /* (n_writes,) */
  const int32_t* write_index;   /* (n_writes,) */
  const int32_t* write_aux;     /* (n_writes,) a length write's size component or axis */
  const double* values;   /* (n, n_fields) */
  const int64_t* lags;    /* (n, n_sensors) */
  const double* weights;  /* (n, n_weights) */
  double* sensors;        /* (n, steps, n_in) delivered */
  double* com;            /* (n, steps + 1, 3) */
  double* motors;         /* (n, steps, n_out) */
  int8_t* unstable;       /* (n,) */
  /* where each simulation starts: (n, nq_start) positions replacing the keyframe's (its
   * velocities kept), or NULL for the keyframe itself; nq_start must be the model's nq */
  int32_t nq_start;
  const double* start;
  /* what each network reads instead of what its simulation delivers: (n, steps_inputs,
   * n_in) with steps_inputs >= steps (a replay of recorded inputs), or NULL (the closed
   * loop); sensors still receives what the simulation delivered */
  int32_t steps_inputs;
  const double* inputs;
  /* the health rule (eea.robot.health): where health_on, a state whose root body stands
   * lower than health_zmin or whose up axis has a z component below health_cos is a fall;
   * the rollout ends at the first one, fell (n,) its state index (-1: none), its com held
   * there and its later sensors and motors 0 */
  int32_t health_on;
  double health_zmin;
  double health_cos;
  int32_t* fell;
  /* a stuck sensor (eea.robot.model.Robot.stuck): (n_in,) the value each input delivers at
   * every step after its lag, NaN where the input is free; NULL where none sticks */
  const double* held;
} eea_job;

typedef struct {
  const mjModel* base;
  const eea_job* job;
  const int* task;  /* (ntask + 1,) task k runs simulations task[k] .. task[k + 1] - 1 */
  int ntask;
  atomic_int next;  /* the next task to hand out */
  atomic_int failed;
} shared_t;

/* The network of eea.robot.controller, summed in the same order as the reference. h and m are
 * (n_hidden,) and (n_out,); hn is scratch of n_hidden. */
static void network(const eea_job* job, const double* w, const double* x, double* h,
                    double* hn, double* m) {
  const int NI = job->n_in, NH = job->n_hidden, NO = job->n_out;
  const double* W_in = w + job->off_w_in;   /* (NH, NI) */
  const double* w_b1 = w + job->off_b1;     /* (NH,) */
  const double* W_rec = w + job->off_rec;   /* (NH, NH) */
  const double* W_out = w + job->off_out;   /* (NO, NH) */
  const double* w_b2 = w + job->off_b2;     /* (NO,) */
  for (int i = 0; i < NH; i++) {
    double s = 0.0;
    for (int j = 0; j < NI; j++) s += W_in[i * NI + j] * x[j];
    s += w_b1[i];
    double r = 0.0;
    for (int j = 0; j < NH; j++) r += W_rec[i * NH + j] * h[j];
    hn[i] = tanh(s + r);
  }
  for (int i = 0; i < NO; i++) {
    double s = 0.0;
    for (int j = 0; j < NH; j++) s += W_out[i * NH + j] * hn[j];
    m[i] = tanh(s + w_b2[i]);
  }
  memcpy(h, hn, sizeof(double) * (size_t)NH);
}

/* Write one simulation's field values into m (a copy of base), as
 * eea.robot.writes.write_model does, then recompute the derived constants. */
static void set_fields(mjModel* m, mjData* d, const mjModel* base, const eea_job* job,
                       const double* values) {
  for (int k = 0; k < job->n_writes; k++) {
    double v = values[job->write_column[k]];
    int i = job->write_index[k];
    if (job->write_code[k] >= W_LENGTH_BODY) {
      set_length(m, base, job->write_code[k], i, job->write_aux[k], v);
      continue;
    }
    switch (job->write_code[k]) {
      case W_BODY_MASS: {
        double factor = v / base->body_mass[i];
        m->body_mass[i] = v;
        for (int c = 0; c < 3; c++) m->body_inertia[3 * i + c] = base->body_inertia[3 * i + c] * factor;
        break;
      }
      case W_GEOM_FRICTION:
        m->geom_friction[3 * i] = v;
        break;
      case W_SERVO_GAIN:
        m->actuator_gainprm[mjNGAIN * i] = base->actuator_gainprm[mjNGAIN * i] * v;
        m->actuator_biasprm[mjNBIAS * i + 1] = base->actuator_biasprm[mjNBIAS * i + 1] * v;
        break;
      case W_GEAR:
        m->actuator_gear[6 * i] = base->actuator_gear[6 * i] * v;
        break;
      case W_FORCE_LIMIT:
        m->actuator_forcelimited[i] = 1;
        m->actuator_forcerange[2 * i] = -v;
        m->actuator_forcerange[2 * i + 1] = v;
        break;
      case W_SERVO_KV:
        m->actuator_biasprm[mjNBIAS * i + 2] = -v;
        break;
      case W_GEOM_SOLREF:
        m->geom_solref[mjNREF * i] = v;
        break;
      case W_DOF_ARMATURE:
        m->dof_armature[i] = v;
        break;
      case W_DOF_FRICTIONLOSS:
        m->dof_frictionloss[i] = v;
        break;
      default: /* W_DOF_DAMPING */
        m->dof_damping[i] = v;
    }
  }
  mj_setConst(m, d);
}

/* Put d back at the start of a simulation. mj_resetDataKeyframe clears all of mjData (its
 * whole buffer: about as much work as two physics steps of the quadruped, 10% of a 20-step
 * header rollout); mj_step and mj_forward read only the integration state, so restoring
 * that (state0: mj_getState's mjSTATE_INTEGRATION right after a reset to the start
 * keyframe, the same for every field set, since no field writes the keyframe) and clearing
 * the warning counters (read after the rollout) starts the same simulation bit for bit. A model that lets bodies sleep keeps sleep state outside
 * the integration state: it is reset in full. q0 (nq,), where not NULL, then replaces the
 * keyframe's positions (a recorded start pose). */
static void restart(const mjModel* m, mjData* d, const eea_job* job, const double* state0,
                    const double* q0) {
  if (m->opt.enableflags & mjENBL_SLEEP) {
    mj_resetDataKeyframe(m, d, job->key);
  } else {
    mj_setState(m, d, state0, mjSTATE_INTEGRATION);
    memset(d->warning, 0, sizeof(d->warning));
  }
  if (q0) memcpy(d->qpos, q0, sizeof(double) * (size_t)m->nq);
}

/* What the initial state gives every simulation of one field set: the step-0 sensor values
 * and centre of mass, from mj_forward with zero commands at the start state. mj_forward
 * only derives quantities from the state, and mj_step recomputes them all, so computing
 * them once per field set instead of once per simulation changes no result (with recorded
 * start poses, q0, it is computed for every simulation from its own). */
static void initial_state(const mjModel* m, mjData* d, const eea_job* job, double* init,
                          const double* state0, const double* q0) {
  restart(m, d, job, state0, q0);
  mj_forward(m, d);
  for (int j = 0; j < job->n_in; j++)
    init[j] = job->in_kind[j] == IN_JOINTPOS ? 0.0 : d->sensordata[job->in_adr[j]];
  memcpy(init + job->n_in, d->subtree_com + 3 * job->root, 3 * sizeof(double));
}

static double clip1(double a) { return a < -1.0 ? -1.0 : (a > 1.0 ? 1.0 : a); }

/* Whether the state d's kinematics describe is a fall (eea.robot.health.Health.fallen). */
static int is_fall(const mjData* d, const eea_job* job) {
  const int b = job->root;
  return d->xpos[3 * b + 2] < job->health_zmin || d->xmat[9 * b + 8] < job->health_cos;
}

/* scratch: raw (steps * n_in), x (n_in), h, hn (n_hidden), out (n_out) */
static void run_one(mjModel* m, mjData* d, const eea_job* job, int i, const double* init,
                    const double* state0, const double* q0, double* raw, double* x, double* h, double* hn,
                    double* out) {
  const int T = job->steps, NI = job->n_in, NO = job->n_out;
  const int64_t* lags = job->lags + (size_t)i * job->n_sensors;
  const double* w = job->weights + (size_t)i * job->n_weights;
  double* sensors = job->sensors + (size_t)i * T * NI;
  double* motors = job->motors + (size_t)i * T * NO;
  double* com = job->com + (size_t)i * (T + 1) * 3;
  const double* given = job->inputs ? job->inputs + (size_t)i * job->steps_inputs * NI : NULL;
  const int root = job->root;
  memset(h, 0, sizeof(double) * (size_t)job->n_hidden);

  restart(m, d, job, state0, q0);
  memcpy(com, init + NI, 3 * sizeof(double));
  int fell = -1;
  for (int t = 0; t < T; t++) {
    double* r = raw + (size_t)t * NI;
    for (int j = 0; j < NI; j++) {
      const int kind = job->in_kind[j];
      if (kind == IN_JOINTPOS) {
        r[j] = clip1((d->qpos[job->in_adr[j]] - job->in_offset[j]) / job->in_scale[j]);
      } else {
        double v = t == 0 ? init[j] : d->sensordata[job->in_adr[j]];
        r[j] = kind == IN_TOUCH ? (v > 0.0 ? 1.0 : 0.0) : clip1(v * job->in_scale[j]);
      }
    }
    for (int j = 0; j < NI; j++) {
      int64_t src = t - lags[job->in_sensor[j]];
      x[j] = src >= 0 ? raw[(size_t)src * NI + j] : 0.0;
      if (job->held && !isnan(job->held[j])) x[j] = job->held[j];
    }
    memcpy(sensors + (size_t)t * NI, x, sizeof(double) * (size_t)NI);
    if (given) memcpy(x, given + (size_t)t * NI, sizeof(double) * (size_t)NI);
    network(job, w, x, h, hn, out);
    memcpy(motors + (size_t)t * NO, out, sizeof(double) * (size_t)NO);
    for (int k = 0; k < NO; k++) {
      double c = job->act_centre[k];
      double u = out[k] * job->act_half[k];
      d->ctrl[job->act_id[k]] = c == 0.0 ? u : u + c;
    }
    mj_step(m, d); /* afterwards subtree_com describes the state before the step */
    memcpy(com + 3 * (size_t)t, d->subtree_com + 3 * root, 3 * sizeof(double));
    if (job->health_on && is_fall(d, job)) { /* s_t fell: the rollout ends there */
      fell = t;
      break;
    }
    for (int s = 1; s < job->substeps; s++) mj_step(m, d);
  }
  if (fell < 0) {
    mj_kinematics(m, d);
    mj_comPos(m, d);
    memcpy(com + 3 * (size_t)T, d->subtree_com + 3 * root, 3 * sizeof(double));
    if (job->health_on && is_fall(d, job)) fell = T;
  } else {
    for (int t = fell + 1; t <= T; t++) memcpy(com + 3 * (size_t)t, com + 3 * (size_t)fell, 3 * sizeof(double));
    size_t later = (size_t)(T - fell - 1);
    memset(sensors + (size_t)(fell + 1) * NI, 0, sizeof(double) * later * (size_t)NI);
    memset(motors + (size_t)(fell + 1) * NO, 0, sizeof(double) * later * (size_t)NO);
  }
  job->fell[i] = fell;
  int warned = 0;
  for (int k = 0; k < mjNWARNING; k++) warned |= d->warning[k].number > 0;
  int finite = 1;
  for (size_t k = 0; k < 3 * (size_t)(T + 1); k++) finite &= isfinite(com[k]) != 0;
  job->unstable[i] = (int8_t)(warned || !finite);
}

static void* worker(void* arg) {
  shared_t* sh = (shared_t*)arg;
  const eea_job* job = sh->job;
  mjModel* m = mj_copyModel(NULL, sh->base);
  mjData* d = m ? mj_makeData(m) : NULL;
  size_t steps = (size_t)(job->steps > 0 ? job->steps : 1);
  size_t nstate = m ? (size_t)mj_stateSize(m, mjSTATE_INTEGRATION) : 0;
  size_t scratch = steps * (size_t)job->n_in + 2 * (size_t)job->n_in + 3 + 2 * (size_t)job->n_hidden +
                   (size_t)job->n_out + nstate;
  double* buf = malloc(sizeof(double) * scratch);
  if (!m || !d || !buf) {
    atomic_store(&sh->failed, 1);
  } else {
    double* raw = buf;
    double* init = raw + steps * (size_t)job->n_in;  /* n_in + 3 */
    double* x = init + job->n_in + 3;
    double* h = x + job->n_in;
    double* hn = h + job->n_hidden;
    double* out = hn + job->n_hidden;
    double* state0 = out + job->n_out;
    mj_resetDataKeyframe(m, d, job->key);
    mj_getState(m, d, state0, mjSTATE_INTEGRATION);
    const double* current = NULL;
    const size_t row = sizeof(double) * (size_t)job->n_fields;
    for (;;) {
      int k = atomic_fetch_add(&sh->next, 1);
      if (k >= sh->ntask) break;
      for (int i = sh->task[k]; i < sh->task[k + 1]; i++) {
        const double* values = job->values + (size_t)i * job->n_fields;
        const double* q0 = job->start ? job->start + (size_t)i * job->nq_start : NULL;
        if (!current || memcmp(current, values, row) != 0) {
          set_fields(m, d, sh->base, job, values);
          if (!q0) initial_state(m, d, job, init, state0, NULL);
          current = values;
        }
        if (q0) initial_state(m, d, job, init, state0, q0);
        run_one(m, d, job, i, init, state0, q0, raw, x, h, hn, out);
      }
    }
  }
  free(buf);
  if (d) mj_deleteData(d);
  if (m) mj_deleteModel(m);
  return NULL;
}

/* Whether every index and size of job fits the model, so that no simulation reads or
 * writes out of bounds: the Python side builds the job from the same model, and this
 * catches any mismatch (another model, a changed robot) as an error instead. */
static int job_fits_model(const mjModel* m, const eea_job* job) {
  if (job->n < 0 || job->steps < 0 || job->substeps < 1) return 0;
  if (job->key < 0 || job->key >= m->nkey) return 0;
  if (job->root < 1 || job->root >= m->nbody) return 0;
  if (job->n_in < 1 || job->n_hidden < 1 || job->n_out < 1 || job->n_sensors < 1) return 0;
  if (job->n_fields < 0 || job->n_writes < 0) return 0;
  const int NI = job->n_in, NH = job->n_hidden, NO = job->n_out;
  if (job->off_w_in != 0 || job->off_b1 != NH * NI || job->off_rec != job->off_b1 + NH ||
      job->off_out != job->off_rec + NH * NH || job->off_b2 != job->off_out + NO * NH ||
      job->n_weights != job->off_b2 + NO)
    return 0;
  for (int j = 0; j < NI; j++) {
    int kind = job->in_kind[j], adr = job->in_adr[j];
    if (job->in_sensor[j] < 0 || job->in_sensor[j] >= job->n_sensors) return 0;
    if (kind == IN_JOINTPOS) {
      if (adr < 0 || adr >= m->nq || !(job->in_scale[j] > 0.0)) return 0;
    } else if (kind == IN_TOUCH || kind == IN_SCALED) {
      if (adr < 0 || adr >= m->nsensordata) return 0;
    } else {
      return 0;
    }
  }
  for (int k = 0; k < NO; k++)
    if (job->act_id[k] < 0 || job->act_id[k] >= m->nu) return 0;
  for (int k = 0; k < job->n_writes; k++) {
    int c = job->write_column[k], i = job->write_index[k];
    if (c < 0 || c >= job->n_fields) return 0;
    switch (job->write_code[k]) {
      case W_BODY_MASS:
        if (i < 1 || i >= m->nbody || !(m->body_mass[i] > 0.0)) return 0;
        break;
      case W_GEOM_FRICTION:
      case W_GEOM_SOLREF:
        if (i < 0 || i >= m->ngeom) return 0;
        break;
      case W_SERVO_GAIN:
      case W_GEAR:
      case W_FORCE_LIMIT:
      case W_SERVO_KV:
        if (i < 0 || i >= m->nu) return 0;
        break;
      case W_DOF_DAMPING:
      case W_DOF_ARMATURE:
      case W_DOF_FRICTIONLOSS:
        if (i < 0 || i >= m->nv) return 0;
        break;
      case W_LENGTH_BODY:
      case W_LENGTH_GEOM:
      case W_LENGTH_SITE:
      case W_LENGTH_CHILD:
      case W_LENGTH_TREE:
        if (!length_fits(m, job->write_code[k], i, job->write_aux[k])) return 0;
        break;
      default:
        return 0;
    }
  }
  for (size_t k = 0; k < (size_t)job->n * job->n_sensors; k++)
    if (job->lags[k] < 0) return 0;
  if (job->start) {
    if (job->nq_start != m->nq) return 0;
    for (size_t k = 0; k < (size_t)job->n * m->nq; k++)
      if (!isfinite(job->start[k])) return 0;
  }
  if (job->inputs && job->steps_inputs < job->steps) return 0;
  if (!job->fell) return 0;
  if (job->held)
    for (int j = 0; j < job->n_in; j++)
      if (isinf(job->held[j])) return 0;
  return 1;
}

/* Cut the simulations into tasks of about chunk consecutive ones (one task at a time per
 * thread, from an atomic counter) without cutting a run of simulations that share their
 * field values, unless the run alone is longer than chunk: each thread then sets a field
 * set's model (mj_setConst, the initial state) once per run, not once per piece of it.
 * Which thread runs what changes no result. Writes the task bounds (ntask + 1 of them) into
 * task and returns ntask. */
static int make_tasks(const eea_job* job, int chunk, int* task) {
  const size_t row = sizeof(double) * (size_t)job->n_fields;
  int ntask = 0, start = 0;
  task[0] = 0;
  while (start < job->n) {
    int stop = start;
    while (stop < job->n) {
      int end = stop + 1; /* the end of the run of equal field rows that starts at stop */
      const double* first = job->values + (size_t)stop * job->n_fields;
      while (end < job->n && memcmp(job->values + (size_t)end * job->n_fields, first, row) == 0)
        end++;
      if (end - start <= chunk) {
        stop = end; /* the whole run fits */
      } else {
        if (stop == start) stop = start + chunk; /* a run longer than a task: cut it */
        break;
      }
    }
    task[++ntask] = stop;
    start = stop;
  }
  return ntask;
}

/* Run every rollout of job on nthread threads. Returns 0 on success, EEA_NOMEM when
 * memory could not be had, EEA_BADJOB when the job does not fit the model (nothing run). */
#define EEA_NOMEM 1
#define EEA_BADJOB 2
int eea_rollout(const mjModel* base, const eea_job* job, int nthread) {
  if (!job_fits_model(base, job)) return EEA_BADJOB;
  shared_t sh;
  sh.base = base;
  sh.job = job;
  atomic_init(&sh.next, 0);
  atomic_init(&sh.failed, 0);
  if (nthread < 1) nthread = 1;
  if (nthread > job->n) nthread = job->n > 0 ? job->n : 1;
  int chunk = job->n / (16 * nthread);
  if (chunk < 1) chunk = 1;
  int* task = malloc(sizeof(int) * ((size_t)job->n + 1));
  if (!task) return EEA_NOMEM;
  sh.task = task;
  sh.ntask = make_tasks(job, chunk, task);
  pthread_t* threads = calloc((size_t)nthread, sizeof(pthread_t));
  if (!threads) {
    free(task);
    return EEA_NOMEM;
  }
  int started = 0;
  for (int k = 1; k < nthread; k++) {
    if (pthread_create(&threads[k], NULL, worker, &sh) != 0) break;
    started = k;
  }
  worker(&sh);
  for (int k = 1; k <= started; k++) pthread_join(threads[k], NULL);
  free(threads);
  free(task);
  return atomic_load(&sh.failed) ? EEA_NOMEM : 0;
}

/* Size of eea_job, so that the caller can check its mirror of the struct. */
int eea_job_size(void) { return (int)sizeof(eea_job); }

/* MuJoCo prints each warning to stdout and appends it to MUJOCO_LOG.TXT in the working
 * directory. eea counts warnings per simulation instead (d->warning, reported as unstable
 * rollouts), and a target program's stdout must carry nothing but its JSON: silence them. */
static void eea_silent(const char* msg) { (void)msg; }

void eea_quiet_warnings(void) { mju_user_warning = eea_silent; }
