/* The writes of a body_length field: a body shrunk along its segment (a lost or shortened
 * leg), the rule of eea/robot/stretch.py operation for operation. Included by _fastloop.c
 * after its W_LENGTH_* codes. */
#ifndef EEA_LENGTHS_H
#define EEA_LENGTHS_H

#include <math.h>

#include <mujoco/mujoco.h>

#define NO_CULL 1e6 /* half-size of the bounding-volume nodes of a shortened body */

/* The unit axis of a body's segment: its origin (the joint) to its farthest geom centre. */
static void segment_axis(const mjModel* base, int body, double u[3]) {
  double far = 0.0, best[3] = {0.0, 0.0, 0.0};
  int first = base->body_geomadr[body];
  for (int g = first; g < first + base->body_geomnum[body]; g++) {
    const double* p = base->geom_pos + 3 * g;
    double d = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    if (d > far) {
      far = d;
      best[0] = p[0];
      best[1] = p[1];
      best[2] = p[2];
    }
  }
  double norm = sqrt(far);
  for (int c = 0; c < 3; c++) u[c] = best[c] / norm;
}

/* A point p of a body's frame moved by the shrink f along the segment axis u. */
static void moved(double* out, const double* p, const double u[3], double f) {
  double t = (f - 1.0) * (u[0] * p[0] + u[1] * p[1] + u[2] * p[2]);
  for (int c = 0; c < 3; c++) out[c] = p[c] + t * u[c];
}

/* The principal moments and frame of a body's material shrunk by f along u, in place
 * (eea.robot.stretch.shrunk_inertia, operation for operation). */
static void shrink_inertia(double* inertia, double* iquat, const double u[3], double f) {
  double r[9], j[3][3], m[3][3], s[3][3], sm[3][3], m2[3][3], tensor[9], vec[9];
  mju_quat2Mat(r, iquat);
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++)
      j[a][b] = (r[3 * a] * inertia[0]) * r[3 * b] + (r[3 * a + 1] * inertia[1]) * r[3 * b + 1] +
                (r[3 * a + 2] * inertia[2]) * r[3 * b + 2];
  double half = 0.5 * (j[0][0] + j[1][1] + j[2][2]);
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) {
      m[a][b] = (a == b ? half : 0.0) - j[a][b];
      s[a][b] = (a == b ? 1.0 : 0.0) + (f - 1.0) * u[a] * u[b];
    }
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) sm[a][b] = s[a][0] * m[0][b] + s[a][1] * m[1][b] + s[a][2] * m[2][b];
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++)
      m2[a][b] = f * (sm[a][0] * s[0][b] + sm[a][1] * s[1][b] + sm[a][2] * s[2][b]);
  double trace = m2[0][0] + m2[1][1] + m2[2][2];
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) tensor[3 * a + b] = (a == b ? trace : 0.0) - m2[a][b];
  mju_eig3(inertia, vec, iquat, tensor);
}

/* One write of a body_length field (eea.robot.stretch.apply): every value from base's (a
 * thread's model keeps the previous simulation's), the mass and inertia from a body_mass
 * write of this call where aux says one came first; a factor of 1 restores base's. */
static void set_length(mjModel* m, const mjModel* base, int code, int i, int aux, double f) {
  double u[3];
  switch (code) {
    case W_LENGTH_BODY: {
      double* inertia = m->body_inertia + 3 * i;
      double* iquat = m->body_iquat + 4 * i;
      if (!aux) {
        m->body_mass[i] = base->body_mass[i];
        for (int c = 0; c < 3; c++) inertia[c] = base->body_inertia[3 * i + c];
      }
      for (int c = 0; c < 3; c++) m->body_ipos[3 * i + c] = base->body_ipos[3 * i + c];
      for (int c = 0; c < 4; c++) iquat[c] = base->body_iquat[4 * i + c];
      if (f == 1.0) break;
      segment_axis(base, i, u);
      m->body_mass[i] = f * m->body_mass[i];
      moved(m->body_ipos + 3 * i, base->body_ipos + 3 * i, u, f);
      shrink_inertia(inertia, iquat, u, f);
      break;
    }
    case W_LENGTH_GEOM: {
      double* size = m->geom_size + 3 * i;
      double* aabb = m->geom_aabb + 6 * i;
      for (int c = 0; c < 3; c++) {
        m->geom_pos[3 * i + c] = base->geom_pos[3 * i + c];
        size[c] = base->geom_size[3 * i + c];
      }
      for (int c = 0; c < 6; c++) aabb[c] = base->geom_aabb[6 * i + c];
      m->geom_rbound[i] = base->geom_rbound[i];
      if (f == 1.0) break;
      segment_axis(base, base->geom_bodyid[i], u);
      moved(m->geom_pos + 3 * i, base->geom_pos + 3 * i, u, f);
      if (aux >= 0) {
        int type = base->geom_type[i];
        size[aux] = base->geom_size[3 * i + aux] * f;
        if (type == mjGEOM_CAPSULE) {
          m->geom_rbound[i] = size[0] + size[1];
          aabb[5] = size[1] + size[0];
        } else if (type == mjGEOM_CYLINDER) {
          m->geom_rbound[i] = sqrt(size[0] * size[0] + size[1] * size[1]);
          aabb[5] = size[1];
        } else {
          if (type == mjGEOM_BOX)
            m->geom_rbound[i] = sqrt(size[0] * size[0] + size[1] * size[1] + size[2] * size[2]);
          else
            m->geom_rbound[i] = fmax(fmax(size[0], size[1]), size[2]);
          aabb[3 + aux] = size[aux];
        }
      }
      break;
    }
    case W_LENGTH_SITE:
      for (int c = 0; c < 3; c++) {
        m->site_pos[3 * i + c] = base->site_pos[3 * i + c];
        m->site_size[3 * i + c] = base->site_size[3 * i + c];
      }
      if (f == 1.0) break;
      segment_axis(base, base->site_bodyid[i], u);
      moved(m->site_pos + 3 * i, base->site_pos + 3 * i, u, f);
      if (aux >= 0) m->site_size[3 * i + aux] = base->site_size[3 * i + aux] * f;
      break;
    case W_LENGTH_CHILD:
      for (int c = 0; c < 3; c++) m->body_pos[3 * i + c] = base->body_pos[3 * i + c];
      if (f == 1.0) break;
      segment_axis(base, base->body_parentid[i], u);
      moved(m->body_pos + 3 * i, base->body_pos + 3 * i, u, f);
      break;
    default: /* W_LENGTH_TREE */
      for (int k = base->body_bvhadr[i]; k < base->body_bvhadr[i] + base->body_bvhnum[i]; k++) {
        for (int c = 0; c < 6; c++)
          m->bvh_aabb[6 * k + c] = f == 1.0 ? base->bvh_aabb[6 * k + c] : (c < 3 ? 0.0 : NO_CULL);
      }
  }
}

/* Whether a body_length write fits the model: its index, its component, a segment axis. */
static int length_fits(const mjModel* m, int code, int i, int aux) {
  if (aux < -1 || aux > 2) return 0;
  int body;
  if (code == W_LENGTH_GEOM) {
    if (i < 0 || i >= m->ngeom) return 0;
    int type = m->geom_type[i];
    if (aux >= 0 && type != mjGEOM_BOX && type != mjGEOM_ELLIPSOID &&
        !((type == mjGEOM_CAPSULE || type == mjGEOM_CYLINDER) && aux == 1))
      return 0;
    body = m->geom_bodyid[i];
  } else if (code == W_LENGTH_SITE) {
    if (i < 0 || i >= m->nsite) return 0;
    body = m->site_bodyid[i];
  } else if (code == W_LENGTH_CHILD) {
    if (i < 1 || i >= m->nbody) return 0;
    body = m->body_parentid[i];
  } else {
    if (i < 1 || i >= m->nbody) return 0;
    body = i;
    if (code == W_LENGTH_BODY && (aux < 0 || aux > 1 || !(m->body_mass[i] > 0.0))) return 0;
    if (code == W_LENGTH_TREE &&
        (m->body_bvhadr[i] < 0 || m->body_bvhadr[i] + m->body_bvhnum[i] > m->nbvh))
      return 0;
  }
  if (body < 1) return 0;
  for (int g = m->body_geomadr[body]; g < m->body_geomadr[body] + m->body_geomnum[body]; g++) {
    const double* p = m->geom_pos + 3 * g;
    if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] > 0.0) return 1; /* a segment axis */
  }
  return 0;
}

#endif
