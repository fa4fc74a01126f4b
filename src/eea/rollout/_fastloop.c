/* Closed-loop rollouts of the eea quadruped in plain C against the wheel's libmujoco.
 *
 * One call runs n independent (simulator, controller) rollouts on nthread threads (the
 * caller's included). Each thread owns a copy of the model and one mjData; a simulation's
 * masses are written into the thread's model (inertia scaled by the same factor, then
 * mj_setConst) only when they differ from the previous simulation it ran. Simulations are
 * handed out in small chunks of consecutive ones from an atomic counter; every simulation
 * starts from the same keyframe and depends on nothing else, so results do not depend on
 * nthread or on which thread ran what.
 *
 * The sensor convention, network and recording are those of eea/rollout/numpy_engine.py
 * (the reference): at control step t the controller sees the hip angles of the current
 * state (/ (pi/4), clipped to [-1, 1]) and the touch sensors as computed during the
 * previous physics step (from the initial state at t = 0), each delayed by its lag; the
 * centre of mass of the torso's subtree is recorded for states 0..steps.
 */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#define NB 9   /* bodies */
#define NS 8   /* sensors */
#define NT 4   /* touch sensors */
#define NH 3   /* hidden neurons */
#define NM 8   /* motors */
#define NW 68  /* weights */

typedef struct {
  int32_t n, steps, substeps, key, root;
  int32_t body_ids[NB];
  int32_t hip_qpos[4];
  int32_t touch_adr[NT];
  double angle_scale;
  double default_masses[NB];
  double default_inertia[NB * 3];
  const double* masses;   /* (n, 9) */
  const int64_t* lags;    /* (n, 8) */
  const double* weights;  /* (n, 68) */
  double* sensors;        /* (n, steps, 8) delivered */
  double* com;            /* (n, steps + 1, 3) */
  double* motors;         /* (n, steps, 8) */
  int8_t* unstable;       /* (n,) */
} eea_job;

typedef struct {
  const mjModel* base;
  const eea_job* job;
  int chunk;  /* simulations per task: consecutive ones often share their masses */
  atomic_int next;
  atomic_int failed;
} shared_t;

/* The network of eea.controller, summed in the same order as the reference. */
static void network(const double* w, const double* x, double* h, double* m) {
  const double* W_in = w;        /* (3, 8) */
  const double* w_b1 = w + 24;   /* (3,) */
  const double* W_rec = w + 27;  /* (3, 3) */
  const double* W_out = w + 36;  /* (8, 3) */
  const double* w_b2 = w + 60;   /* (8,) */
  double hn[NH];
  for (int i = 0; i < NH; i++) {
    double s = 0.0;
    for (int j = 0; j < NS; j++) s += W_in[i * NS + j] * x[j];
    s += w_b1[i];
    double r = 0.0;
    for (int j = 0; j < NH; j++) r += W_rec[i * NH + j] * h[j];
    hn[i] = tanh(s + r);
  }
  for (int i = 0; i < NM; i++) {
    double s = 0.0;
    for (int j = 0; j < NH; j++) s += W_out[i * NH + j] * hn[j];
    m[i] = tanh(s + w_b2[i]);
  }
  memcpy(h, hn, sizeof(hn));
}

static void set_masses(mjModel* m, mjData* d, const eea_job* job, const double* masses) {
  for (int b = 0; b < NB; b++) {
    int id = job->body_ids[b];
    double factor = masses[b] / job->default_masses[b];
    m->body_mass[id] = masses[b];
    for (int k = 0; k < 3; k++) m->body_inertia[3 * id + k] = job->default_inertia[3 * b + k] * factor;
  }
  mj_setConst(m, d);
}

/* What the initial state gives every simulation of one mass set: the step-0 touch
 * sensors and centre of mass, from mj_forward with zero commands. mj_forward only derives
 * quantities from the state, and mj_step recomputes them all, so computing them once per
 * mass set instead of once per simulation changes no result. */
typedef struct {
  double touch[NT];
  double com[3];
} initial_t;

static void initial_state(const mjModel* m, mjData* d, const eea_job* job, initial_t* init) {
  mj_resetDataKeyframe(m, d, job->key);
  mj_forward(m, d);
  for (int j = 0; j < NT; j++) init->touch[j] = d->sensordata[job->touch_adr[j]];
  memcpy(init->com, d->subtree_com + 3 * job->root, 3 * sizeof(double));
}

static void run_one(mjModel* m, mjData* d, const eea_job* job, int i, const initial_t* init,
                    double* raw) {
  const int T = job->steps;
  const int64_t* lags = job->lags + (size_t)i * NS;
  const double* w = job->weights + (size_t)i * NW;
  double* sensors = job->sensors + (size_t)i * T * NS;
  double* motors = job->motors + (size_t)i * T * NM;
  double* com = job->com + (size_t)i * (T + 1) * 3;
  const int root = job->root;
  double h[NH] = {0.0, 0.0, 0.0};
  double x[NS], out[NM];

  mj_resetDataKeyframe(m, d, job->key);
  memcpy(com, init->com, 3 * sizeof(double));
  for (int t = 0; t < T; t++) {
    double* r = raw + (size_t)t * NS;
    for (int j = 0; j < NT; j++) {
      double touch = t == 0 ? init->touch[j] : d->sensordata[job->touch_adr[j]];
      r[j] = touch > 0.0 ? 1.0 : 0.0;
    }
    for (int j = 0; j < 4; j++) {
      double a = d->qpos[job->hip_qpos[j]] / job->angle_scale;
      r[NT + j] = a < -1.0 ? -1.0 : (a > 1.0 ? 1.0 : a);
    }
    for (int j = 0; j < NS; j++) {
      int64_t src = t - lags[j];
      x[j] = src >= 0 ? raw[(size_t)src * NS + j] : 0.0;
    }
    memcpy(sensors + (size_t)t * NS, x, sizeof(x));
    network(w, x, h, out);
    memcpy(motors + (size_t)t * NM, out, sizeof(out));
    for (int k = 0; k < NM; k++) d->ctrl[k] = out[k] * job->angle_scale;
    mj_step(m, d); /* afterwards subtree_com describes the state before the step */
    memcpy(com + 3 * (size_t)t, d->subtree_com + 3 * root, 3 * sizeof(double));
    for (int s = 1; s < job->substeps; s++) mj_step(m, d);
  }
  mj_kinematics(m, d);
  mj_comPos(m, d);
  memcpy(com + 3 * (size_t)T, d->subtree_com + 3 * root, 3 * sizeof(double));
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
  double* raw = malloc(sizeof(double) * NS * (size_t)(job->steps > 0 ? job->steps : 1));
  if (!m || !d || !raw) {
    atomic_store(&sh->failed, 1);
  } else {
    const double* current = NULL;
    initial_t init;
    for (;;) {
      int start = atomic_fetch_add(&sh->next, sh->chunk);
      if (start >= job->n) break;
      int stop = start + sh->chunk < job->n ? start + sh->chunk : job->n;
      for (int i = start; i < stop; i++) {
        const double* masses = job->masses + (size_t)i * NB;
        if (!current || memcmp(current, masses, sizeof(double) * NB) != 0) {
          set_masses(m, d, job, masses);
          initial_state(m, d, job, &init);
          current = masses;
        }
        run_one(m, d, job, i, &init, raw);
      }
    }
  }
  free(raw);
  if (d) mj_deleteData(d);
  if (m) mj_deleteModel(m);
  return NULL;
}

/* Whether every index and size of job fits the model, so that no simulation reads or
 * writes out of bounds: the Python side builds the job from the same model, and this
 * catches any mismatch (another model, a changed robot) as an error instead. */
static int job_fits_model(const mjModel* m, const eea_job* job) {
  if (job->n < 0 || job->steps < 0 || job->substeps < 1) return 0;
  if (m->nu != NM || job->key < 0 || job->key >= m->nkey) return 0;
  if (job->root < 1 || job->root >= m->nbody) return 0;
  for (int b = 0; b < NB; b++) {
    if (job->body_ids[b] < 1 || job->body_ids[b] >= m->nbody) return 0;
    if (!(job->default_masses[b] > 0.0)) return 0;
  }
  for (int j = 0; j < 4; j++)
    if (job->hip_qpos[j] < 0 || job->hip_qpos[j] >= m->nq) return 0;
  for (int j = 0; j < NT; j++)
    if (job->touch_adr[j] < 0 || job->touch_adr[j] >= m->nsensordata) return 0;
  for (size_t k = 0; k < (size_t)job->n * NS; k++)
    if (job->lags[k] < 0) return 0;
  return 1;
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
  sh.chunk = job->n / (16 * nthread);
  if (sh.chunk < 1) sh.chunk = 1;
  pthread_t* threads = calloc((size_t)nthread, sizeof(pthread_t));
  if (!threads) return EEA_NOMEM;
  int started = 0;
  for (int k = 1; k < nthread; k++) {
    if (pthread_create(&threads[k], NULL, worker, &sh) != 0) break;
    started = k;
  }
  worker(&sh);
  for (int k = 1; k <= started; k++) pthread_join(threads[k], NULL);
  free(threads);
  return atomic_load(&sh.failed) ? EEA_NOMEM : 0;
}

/* Size of eea_job, so that the caller can check its mirror of the struct. */
int eea_job_size(void) { return (int)sizeof(eea_job); }

/* MuJoCo prints each warning to stdout and appends it to MUJOCO_LOG.TXT in the working
 * directory. eea counts warnings per simulation instead (d->warning, reported as unstable
 * rollouts), and a target program's stdout must carry nothing but its JSON: silence them. */
static void eea_silent(const char* msg) { (void)msg; }

void eea_quiet_warnings(void) { mju_user_warning = eea_silent; }
