r"""The C kernel of the compiled backend: rigid-body dynamics as loops over joints, the model as data.

The source is the same for every robot: the generated part (:mod:`.model_data`) only adds the model's parameters
as ``static const`` arrays, so the code's size grows linearly with the number of joints and compiling it takes
about the same time for 2 joints as for 30. Conventions (those of Pinocchio): spatial motions ``(linear,
angular)`` in a body's frame at its origin, joint i's frame placed in its parent's by ``(R_i, p_i)`` (the joint
placement times the joint's motion about or along its unit axis), a body's inertia at its frame's origin as
``(m, h = m c, I_o)`` with :math:`I_o = I_c - m [c]_\times^2`.

- ``uos_kinematics``: placements (local and world), body velocities and the bias accelerations (zero joint
  accelerations, no gravity), one pass from the base.
- ``uos_nle``: :math:`b(q, \dot q) = \mathrm{RNEA}(q, \dot q, 0) + D\dot q` (gravity added to every body's
  bias acceleration as :math:`{}^oR_i^T(-g)`).
- ``uos_crba``: the joint-space inertia (armature on the diagonal) by composite rigid bodies in world axes
  (O(n) inertia moves, then 6 products per ancestor pair).
- ``uos_cholesky_solve``, ``uos_lu``: numeric factorizations (the plant's :math:`M\ddot q = u - b`, the law's
  square system and its determinant).
- ``uos_point``: a point of a body: its world position, the rows of its Jacobian (world axes) and its classical
  acceleration at zero joint accelerations (:math:`\dot J\dot q`).
"""

__all__ = ["KERNEL"]

KERNEL = r"""
#include <math.h>
#include <string.h>

typedef struct {
  int n;                 /* joints (= nv: every joint has one degree of freedom) */
  const int* parent;     /* parent joint, -1 for the base */
  const int* prismatic;  /* 1 prismatic, 0 revolute */
  const double* axis;    /* n x 3 unit axes in the joint frame */
  const double* R0;      /* n x 9 joint placements (row-major rotation) */
  const double* p0;      /* n x 3 */
  const double* mass;    /* n */
  const double* h;       /* n x 3: mass times the centre of mass */
  const double* Io;      /* n x 9: rotational inertia at the frame's origin */
  const double* armature;
  const double* damping;
  const double* gravity; /* 3 */
} uos_model;

typedef struct {
  double R[UOS_NMAX][9], p[UOS_NMAX][3];    /* local placements */
  double oR[UOS_NMAX][9], op[UOS_NMAX][3];  /* world placements */
  double vl[UOS_NMAX][3], vw[UOS_NMAX][3];  /* body velocities */
  double al[UOS_NMAX][3], aw[UOS_NMAX][3];  /* bias accelerations */
  double fl[UOS_NMAX][3], fw[UOS_NMAX][3];  /* forces (RNEA) */
  double cm[UOS_NMAX], ch[UOS_NMAX][3], cI[UOS_NMAX][9];  /* composite inertias */
} uos_work;

static inline void uos_cross(const double* a, const double* b, double* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
static inline void uos_mv(const double* R, const double* x, double* out) {      /* R x */
  for (int i = 0; i < 3; ++i) out[i] = R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2];
}
static inline void uos_mtv(const double* R, const double* x, double* out) {     /* R^T x */
  for (int i = 0; i < 3; ++i) out[i] = R[i] * x[0] + R[3 + i] * x[1] + R[6 + i] * x[2];
}
static inline void uos_mm(const double* A, const double* B, double* out) {      /* A B */
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

static void uos_kinematics(const uos_model* m, const double* q, const double* v, uos_work* w) {
  for (int i = 0; i < m->n; ++i) {
    const double* a = m->axis + 3 * i;
    const double* R0 = m->R0 + 9 * i;
    if (m->prismatic[i]) {
      memcpy(w->R[i], R0, sizeof(double) * 9);
      double d[3] = {a[0] * q[i], a[1] * q[i], a[2] * q[i]}, Rd[3];
      uos_mv(R0, d, Rd);
      for (int k = 0; k < 3; ++k) w->p[i][k] = m->p0[3 * i + k] + Rd[k];
    } else {  /* Rodrigues: I + sin K + (1 - cos) K^2 */
      double s = sin(q[i]), c = 1.0 - cos(q[i]);
      double x = a[0], y = a[1], z = a[2];
      double Rq[9] = {1.0 - c * (y * y + z * z), -s * z + c * x * y, s * y + c * x * z,
                      s * z + c * x * y, 1.0 - c * (x * x + z * z), -s * x + c * y * z,
                      -s * y + c * x * z, s * x + c * y * z, 1.0 - c * (x * x + y * y)};
      uos_mm(R0, Rq, w->R[i]);
      memcpy(w->p[i], m->p0 + 3 * i, sizeof(double) * 3);
    }
    int lam = m->parent[i];
    double *vl = w->vl[i], *vw = w->vw[i], *al = w->al[i], *aw = w->aw[i];
    if (lam < 0) {
      memcpy(w->oR[i], w->R[i], sizeof(double) * 9);
      memcpy(w->op[i], w->p[i], sizeof(double) * 3);
      for (int k = 0; k < 3; ++k) vl[k] = vw[k] = al[k] = aw[k] = 0.0;
    } else {
      uos_mm(w->oR[lam], w->R[i], w->oR[i]);
      double t[3], u[3];
      uos_mv(w->oR[lam], w->p[i], t);
      for (int k = 0; k < 3; ++k) w->op[i][k] = w->op[lam][k] + t[k];
      /* motion parent -> child: (R^T (v + w x p), R^T w) */
      uos_cross(w->vw[lam], w->p[i], t);
      for (int k = 0; k < 3; ++k) t[k] += w->vl[lam][k];
      uos_mtv(w->R[i], t, vl);
      uos_mtv(w->R[i], w->vw[lam], vw);
      uos_cross(w->aw[lam], w->p[i], u);
      for (int k = 0; k < 3; ++k) u[k] += w->al[lam][k];
      uos_mtv(w->R[i], u, al);
      uos_mtv(w->R[i], w->aw[lam], aw);
    }
    double sv[3] = {a[0] * v[i], a[1] * v[i], a[2] * v[i]}, c1[3], c2[3];
    if (m->prismatic[i]) {  /* a += v x (S qd): linear w x sv */
      uos_cross(vw, sv, c1);
      for (int k = 0; k < 3; ++k) { al[k] += c1[k]; vl[k] += sv[k]; }
    } else {                /* linear v x sw, angular w x sw (w before adding sw: the same, w x sw with sw) */
      for (int k = 0; k < 3; ++k) vw[k] += sv[k];
      uos_cross(vw, sv, c1);
      uos_cross(vl, sv, c2);
      for (int k = 0; k < 3; ++k) { aw[k] += c1[k]; al[k] += c2[k]; }
    }
  }
}

/* spatial inertia (m, h, Io) times a motion (l, a): (m l - h x a, Io a + h x l) */
static inline void uos_inertia_mul(double m, const double* h, const double* Io, const double* l, const double* a,
                                   double* fl, double* fa) {
  double c[3];
  uos_cross(h, a, c);
  for (int k = 0; k < 3; ++k) fl[k] = m * l[k] - c[k];
  uos_mv(Io, a, fa);
  uos_cross(h, l, c);
  for (int k = 0; k < 3; ++k) fa[k] += c[k];
}

static void uos_nle(const uos_model* m, const double* v, uos_work* w, double* b) {
  for (int i = 0; i < m->n; ++i) {
    double g[3], mg[3] = {-m->gravity[0], -m->gravity[1], -m->gravity[2]}, a[3];
    uos_mtv(w->oR[i], mg, g);
    for (int k = 0; k < 3; ++k) a[k] = w->al[i][k] + g[k];
    double fl[3], fa[3], hl[3], ha[3], c[3];
    uos_inertia_mul(m->mass[i], m->h + 3 * i, m->Io + 9 * i, a, w->aw[i], fl, fa);
    uos_inertia_mul(m->mass[i], m->h + 3 * i, m->Io + 9 * i, w->vl[i], w->vw[i], hl, ha);
    /* v x* h = (w x hl, w x ha + v x hl) */
    uos_cross(w->vw[i], hl, c);
    for (int k = 0; k < 3; ++k) w->fl[i][k] = fl[k] + c[k];
    uos_cross(w->vw[i], ha, c);
    for (int k = 0; k < 3; ++k) w->fw[i][k] = fa[k] + c[k];
    uos_cross(w->vl[i], hl, c);
    for (int k = 0; k < 3; ++k) w->fw[i][k] += c[k];
  }
  for (int i = m->n - 1; i >= 0; --i) {
    const double* s = m->axis + 3 * i;
    const double* f = m->prismatic[i] ? w->fl[i] : w->fw[i];
    b[i] = s[0] * f[0] + s[1] * f[1] + s[2] * f[2] + m->damping[i] * v[i];
    int lam = m->parent[i];
    if (lam >= 0) {  /* force child -> parent: (R f, R n + p x R f) */
      double Rf[3], Rn[3], c[3];
      uos_mv(w->R[i], w->fl[i], Rf);
      uos_mv(w->R[i], w->fw[i], Rn);
      uos_cross(w->p[i], Rf, c);
      for (int k = 0; k < 3; ++k) { w->fl[lam][k] += Rf[k]; w->fw[lam][k] += Rn[k] + c[k]; }
    }
  }
}

/* the inertia (m, h, Io) of a frame moved to the frame where it sits at (R, p): (m, R h + m p, Io') */
static void uos_inertia_move(double m, const double* h, const double* Io, const double* R, const double* p,
                             double* h_out, double* Io_out) {
  double hr[3], RI[9], Rt[9];
  uos_mv(R, h, hr);
  for (int a = 0; a < 3; ++a) for (int b = 0; b < 3; ++b) Rt[3 * a + b] = R[3 * b + a];
  uos_mm(R, Io, RI);
  uos_mm(RI, Rt, Io_out);
  double d = 2.0 * (hr[0] * p[0] + hr[1] * p[1] + hr[2] * p[2]) + m * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b)
      Io_out[3 * a + b] += -hr[a] * p[b] - p[a] * hr[b] - m * p[a] * p[b] + (a == b ? d : 0.0);
    h_out[a] = hr[a] + m * p[a];
  }
}

/* the joint-space inertia by composite rigid bodies in world axes at the world origin: with the motion subspace
   S_j = (p_j x a_j, a_j) (revolute) or (a_j, 0) (prismatic) of every joint in world coordinates,
   M_ij = S_j . (Ic_i S_i) for j an ancestor of i, no force propagation along the chain */
static void uos_crba(const uos_model* m, uos_work* w, double* M) {
  int n = m->n;
  double sl[UOS_NMAX][3], sa[UOS_NMAX][3];
  memset(M, 0, sizeof(double) * n * n);  /* zeros where neither joint is an ancestor of the other (trees) */
  for (int i = 0; i < n; ++i) {
    w->cm[i] = m->mass[i];
    uos_inertia_move(m->mass[i], m->h + 3 * i, m->Io + 9 * i, w->oR[i], w->op[i], w->ch[i], w->cI[i]);
    double a[3];
    uos_mv(w->oR[i], m->axis + 3 * i, a);
    if (m->prismatic[i]) {
      for (int k = 0; k < 3; ++k) { sl[i][k] = a[k]; sa[i][k] = 0.0; }
    } else {
      uos_cross(w->op[i], a, sl[i]);
      memcpy(sa[i], a, sizeof(double) * 3);
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    double fl[3], fa[3], c[3];
    /* Ic S = (m l - h x a, I a + h x l) */
    uos_cross(w->ch[i], sa[i], c);
    for (int k = 0; k < 3; ++k) fl[k] = w->cm[i] * sl[i][k] - c[k];
    uos_mv(w->cI[i], sa[i], fa);
    uos_cross(w->ch[i], sl[i], c);
    for (int k = 0; k < 3; ++k) fa[k] += c[k];
    M[i * n + i] = sl[i][0] * fl[0] + sl[i][1] * fl[1] + sl[i][2] * fl[2] + sa[i][0] * fa[0] + sa[i][1] * fa[1]
                   + sa[i][2] * fa[2] + m->armature[i];
    for (int j = m->parent[i]; j >= 0; j = m->parent[j])
      M[i * n + j] = M[j * n + i] = sl[j][0] * fl[0] + sl[j][1] * fl[1] + sl[j][2] * fl[2] + sa[j][0] * fa[0]
                                    + sa[j][1] * fa[1] + sa[j][2] * fa[2];
    int lam = m->parent[i];
    if (lam >= 0) {
      w->cm[lam] += w->cm[i];
      for (int k = 0; k < 3; ++k) w->ch[lam][k] += w->ch[i][k];
      for (int k = 0; k < 9; ++k) w->cI[lam][k] += w->cI[i][k];
    }
  }
}

/* Cholesky of the symmetric positive definite A (n x n, overwritten by L), then solve A x = b in place (one
   division per column: the inverse diagonal is kept). Returns 1 when A is not positive definite. */
static int uos_cholesky_solve(int n, double* A, double* b) {
  double inv[UOS_NMAX];
  for (int j = 0; j < n; ++j) {
    const double* Aj = A + j * n;
    double d = Aj[j];
    for (int k = 0; k < j; ++k) d -= Aj[k] * Aj[k];
    if (!(d > 0.0)) return 1;
    d = sqrt(d);
    A[j * n + j] = d;
    inv[j] = 1.0 / d;
    for (int i = j + 1; i < n; ++i) {
      double* Ai = A + i * n;
      double s = Ai[j];
      for (int k = 0; k < j; ++k) s -= Ai[k] * Aj[k];
      Ai[j] = s * inv[j];
    }
  }
  for (int i = 0; i < n; ++i) {
    const double* Ai = A + i * n;
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= Ai[k] * b[k];
    b[i] = s * inv[i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= A[k * n + i] * b[k];
    b[i] = s * inv[i];
  }
  return 0;
}

/* LU with partial pivoting of A (n x n, overwritten), solve A x = b in place; returns |det A| (0: singular). */
static double uos_lu_solve(int n, double* A, double* b) {
  double det = 1.0;
  for (int j = 0; j < n; ++j) {
    int piv = j;
    double best = fabs(A[j * n + j]);
    for (int i = j + 1; i < n; ++i) if (fabs(A[i * n + j]) > best) { best = fabs(A[i * n + j]); piv = i; }
    if (best == 0.0) return 0.0;
    if (piv != j) {
      for (int k = 0; k < n; ++k) { double t = A[j * n + k]; A[j * n + k] = A[piv * n + k]; A[piv * n + k] = t; }
      double t = b[j]; b[j] = b[piv]; b[piv] = t;
    }
    double d = A[j * n + j], inv = 1.0 / d;
    det *= d;
    for (int i = j + 1; i < n; ++i) {
      double f = A[i * n + j] * inv;
      if (f == 0.0) continue;
      for (int k = j + 1; k < n; ++k) A[i * n + k] -= f * A[j * n + k];
      b[i] -= f * b[j];
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= A[i * n + k] * b[k];
    b[i] = s / A[i * n + i];
  }
  return fabs(det);
}

/* the point t (body frame) of body j (-1: the base): world position, Jacobian (3 x n, world axes, row-major) and
   classical acceleration at zero joint accelerations */
static void uos_point(const uos_model* m, const uos_work* w, int j, const double* t, double* pos, double* J,
                      double* bias) {
  int n = m->n;
  for (int k = 0; k < 3 * n; ++k) J[k] = 0.0;
  if (j < 0) {
    memcpy(pos, t, sizeof(double) * 3);
    bias[0] = bias[1] = bias[2] = 0.0;
    return;
  }
  double Rt[3], vp[3], ap[3], c[3], ab[3];
  uos_mv(w->oR[j], t, Rt);
  for (int k = 0; k < 3; ++k) pos[k] = w->op[j][k] + Rt[k];
  uos_cross(w->vw[j], t, c);
  for (int k = 0; k < 3; ++k) vp[k] = w->vl[j][k] + c[k];
  uos_cross(w->aw[j], t, c);
  for (int k = 0; k < 3; ++k) ap[k] = w->al[j][k] + c[k];
  uos_cross(w->vw[j], vp, c);
  for (int k = 0; k < 3; ++k) ab[k] = ap[k] + c[k];
  uos_mv(w->oR[j], ab, bias);
  for (int i = j; i >= 0; i = m->parent[i]) {
    double a[3];
    uos_mv(w->oR[i], m->axis + 3 * i, a);
    if (m->prismatic[i]) {
      for (int k = 0; k < 3; ++k) J[k * n + i] = a[k];
    } else {
      double r[3] = {pos[0] - w->op[i][0], pos[1] - w->op[i][1], pos[2] - w->op[i][2]};
      uos_cross(a, r, c);
      for (int k = 0; k < 3; ++k) J[k * n + i] = c[k];
    }
  }
}
"""
