"""C sources, as templates, compiled after the kernel (:mod:`.kernel`) and the model's data (:mod:`.model_data`):
the control law, the plant's control period, the drivers and the CPython extension.

The law and the period loop over joints and components with the sizes the data defines: ``UOS_NV`` (joints),
``UOS_NR`` (active components), ``UOS_NK`` (all components), ``UOS_NPT`` (distinct points of the Cartesian
components); the models ``UOS_MODEL_C`` (the controller's) and ``UOS_MODEL_P`` (the plant's). Placeholder
``@MOD@`` is the extension module's name (:mod:`.build`).
"""

__all__ = ["EXTENSION", "LAW", "LOOP_DRIVER", "PERIOD", "PLANT_DRIVER", "PLANT_EXTENSION"]

# one command of the controller: the square system of controllers/law.py, term for term
LAW = r"""
static uos_work uos_wc;
static int ctrl(const double* q, const double* v, const double* x, const double* xd, const double* xdd,
                const double* integral, double* tau, double* integral_out, double* p, double* measure, double* err) {
  enum { N = UOS_NV, R = UOS_NR, K = UOS_NK };
  double M[N * N], b[N], J[K * N], bias[K], A[N * N], rhs[N];
  double pos[UOS_NPT + 1][3], Jp[UOS_NPT + 1][3 * N], bp[UOS_NPT + 1][3];
  uos_kinematics(&UOS_MODEL_C, q, v, &uos_wc);
  uos_nle(&UOS_MODEL_C, v, &uos_wc, b);
  uos_crba(&UOS_MODEL_C, &uos_wc, M);
  for (int i = 0; i < UOS_NPT; ++i)
    uos_point(&UOS_MODEL_C, &uos_wc, UOS_PT_BODY[i], UOS_PT_T + 3 * i, pos[i], Jp[i], bp[i]);
  for (int k = 0; k < K; ++k) {
    int s = UOS_C_SRC[k], ax = UOS_C_AXIS[k];
    if (UOS_C_KIND[k]) {  /* a joint angle */
      p[k] = q[s];
      for (int j = 0; j < N; ++j) J[k * N + j] = (j == s) ? 1.0 : 0.0;
      bias[k] = 0.0;
    } else {              /* a Cartesian component of a point */
      p[k] = pos[s][ax];
      memcpy(J + k * N, Jp[s] + ax * N, sizeof(double) * N);
      bias[k] = bp[s][ax];
    }
  }
  double norms = 1.0;
  for (int i = 0; i < R; ++i) {
    int row = UOS_ROWS[i];
    double xdot = 0.0;
    for (int j = 0; j < N; ++j) xdot += J[row * N + j] * v[j];
    double e = x[i] - p[row];
    err[i] = e;
    integral_out[i] = integral[i] + e * UOS_DT;
    double xdd_c = xdd[i] + UOS_KV[i] * (xd[i] - xdot) + UOS_KP[i] * e + UOS_KI[i] * integral_out[i];
    memcpy(A + i * N, J + row * N, sizeof(double) * N);
    rhs[i] = xdd_c - bias[row];
  }
  for (int i = 0; i < N - R; ++i) {
    memcpy(A + (R + i) * N, M + UOS_IP[i] * N, sizeof(double) * N);
    rhs[R + i] = -b[UOS_IP[i]];
  }
  for (int i = 0; i < N; ++i) {
    double s = 0.0;
    for (int j = 0; j < N; ++j) s += A[i * N + j] * A[i * N + j];
    norms *= sqrt(s);
  }
  double det = uos_lu_solve(N, A, rhs);  /* rhs is now qdd */
  *measure = (norms > 0.0) ? det / norms : 0.0;
  if (det == 0.0) return 1;
  for (int i = 0; i < R; ++i) {
    const double* Mi = M + UOS_IA[i] * N;
    double t = b[UOS_IA[i]];
    for (int j = 0; j < N; ++j) t += Mi[j] * rhs[j];
    tau[i] = t;
  }
  return 0;
}
"""

# one control period of the plant: zero-order-hold torque, UOS_SUBSTEPS classical RK4 steps (rk4_step's stages);
# a stage whose M is not positive definite (a non-finite state) gives NaN
PERIOD = r"""
static uos_work uos_wp;
static int uos_acc(const double* q, const double* v, const double* u, double* a) {
  double M[UOS_NV * UOS_NV];
  uos_kinematics(&UOS_MODEL_P, q, v, &uos_wp);
  uos_nle(&UOS_MODEL_P, v, &uos_wp, a);
  for (int i = 0; i < UOS_NV; ++i) a[i] = u[i] - a[i];
  uos_crba(&UOS_MODEL_P, &uos_wp, M);
  return uos_cholesky_solve(UOS_NV, M, a);
}

static int period(const double* q0, const double* v0, const double* tau, double* q_out, double* v_out) {
  enum { N = UOS_NV };
  double u[N], q[N], v[N], k1[N], k2[N], k3[N], k4[N], v2[N], v3[N], v4[N], qs[N];
  const double h = UOS_H;
  memset(u, 0, sizeof(u));
  for (int i = 0; i < UOS_NR_P; ++i) u[UOS_ACT_P[i]] = tau[i];
  memcpy(q, q0, sizeof(q));
  memcpy(v, v0, sizeof(v));
  for (int s = 0; s < UOS_SUBSTEPS; ++s) {
    if (uos_acc(q, v, u, k1)) goto fail;
    for (int i = 0; i < N; ++i) { v2[i] = v[i] + 0.5 * h * k1[i]; qs[i] = q[i] + 0.5 * h * v[i]; }
    if (uos_acc(qs, v2, u, k2)) goto fail;
    for (int i = 0; i < N; ++i) { v3[i] = v[i] + 0.5 * h * k2[i]; qs[i] = q[i] + 0.5 * h * v2[i]; }
    if (uos_acc(qs, v3, u, k3)) goto fail;
    for (int i = 0; i < N; ++i) { v4[i] = v[i] + h * k3[i]; qs[i] = q[i] + h * v3[i]; }
    if (uos_acc(qs, v4, u, k4)) goto fail;
    for (int i = 0; i < N; ++i) {
      q[i] = q[i] + (h / 6.0) * (v[i] + 2 * v2[i] + 2 * v3[i] + v4[i]);
      v[i] = v[i] + (h / 6.0) * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
  }
  memcpy(q_out, q, sizeof(q));
  memcpy(v_out, v, sizeof(v));
  return 0;
fail:  /* M not positive definite: a non-finite state (NaN), which the callers report */
  for (int i = 0; i < N; ++i) q_out[i] = v_out[i] = NAN;
  return 0;
}
"""

# the whole loop: ``uos_step`` (one command) and ``uos_run`` (n commands, the plant between them)
LOOP_DRIVER = r"""
int uos_step(const double* q, const double* v, const double* x, const double* xd, const double* xdd,
             const double* integral, double* tau, double* integral_out, double* p, double* measure) {
  double err[UOS_NR + 1];
  return ctrl(q, v, x, xd, xdd, integral, tau, integral_out, p, measure, err);
}

int uos_run(int n, const double* q0, const double* v0, const double* x, const double* xd, const double* xdd,
            double* integral, double* q, double* v, double* tau, double* p, double* err, double* meas) {
  enum { N = UOS_NV, R = UOS_NR, K = UOS_NK };
  memcpy(q, q0, sizeof(double) * N);
  memcpy(v, v0, sizeof(double) * N);
  double integral_new[R + 1];
  for (int k = 0; k < n; ++k) {
    if (ctrl(q + k * N, v + k * N, x + k * R, xd + k * R, xdd + k * R, integral, tau + k * R, integral_new,
             p + k * K, meas + k, err + k * R)) return 1;
    memcpy(integral, integral_new, sizeof(double) * R);
    if (k + 1 < n) {
      if (period(q + k * N, v + k * N, tau + k * R, q + (k + 1) * N, v + (k + 1) * N)) return 2;
      for (int i = 0; i < N; ++i) if (!isfinite(q[(k + 1) * N + i]) || !isfinite(v[(k + 1) * N + i])) return 3;
    }
  }
  return 0;
}
"""


# what both extensions open with: the headers and the buffers of numpy arrays
_EXTENSION_HEAD = r"""
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

/* the data of a contiguous, aligned, native-byte-order float64 array of n elements (writable if asked): numpy arrays
   by their header (a few loads; NPY_DOUBLE is also the type of a byte-swapped float64 array, whose bytes would be
   read as garbage: refused), anything else through the buffer protocol (format "d": native order; released at
   once: the caller holds its reference) */
static double* uos_data(PyObject* o, Py_ssize_t n, int writable) {
  if (PyArray_Check(o)) {
    PyArrayObject* a = (PyArrayObject*)o;
    if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_IS_C_CONTIGUOUS(a) && PyArray_ISNOTSWAPPED(a)
        && PyArray_ISALIGNED(a) && PyArray_SIZE(a) == n && (!writable || PyArray_ISWRITEABLE(a)))
      return (double*)PyArray_DATA(a);
  }
  Py_buffer b;
  if (PyObject_GetBuffer(o, &b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0)) < 0) {
    PyErr_Clear();
    PyErr_SetString(PyExc_ValueError, "step() takes contiguous float64 arrays of the controller's sizes");
    return NULL;
  }
  int ok = b.len == n * (Py_ssize_t)sizeof(double) && b.format != NULL && strcmp(b.format, "d") == 0;
  double* data = (double*)b.buf;
  PyBuffer_Release(&b);
  if (!ok) {
    PyErr_SetString(PyExc_ValueError, "step() takes contiguous float64 arrays of the controller's sizes");
    return NULL;
  }
  return data;
}
"""

# the law as a CPython extension (appended to the loop's source): ``step(...)`` on buffers, in place
EXTENSION = _EXTENSION_HEAD + r"""
static PyObject* uos_py_step(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 7) {
    PyErr_SetString(PyExc_TypeError, "step(q, v, x_des, xd_des, xdd_des, integral, tau_out)");
    return NULL;
  }
  const Py_ssize_t sizes[7] = {UOS_NV, UOS_NV, UOS_NR, UOS_NR, UOS_NR, UOS_NR, UOS_NR};
  double* d[7];
  for (int i = 0; i < 7; ++i)
    if (!(d[i] = uos_data(args[i], sizes[i], i >= 5))) return NULL;
  double integral_new[UOS_NR + 1], p[UOS_NK], meas, err[UOS_NR + 1];
  int rc = ctrl(d[0], d[1], d[2], d[3], d[4], d[5], d[6], integral_new, p, &meas, err);
  if (rc) {
    PyErr_SetString(PyExc_RuntimeError, "the compiled control law failed (a singular square system)");
    return NULL;
  }
  memcpy(d[5], integral_new, sizeof(double) * UOS_NR);
  return PyFloat_FromDouble(meas);
}

static PyMethodDef uos_methods[] = {
  {"step", (PyCFunction)(void (*)(void))uos_py_step, METH_FASTCALL, "one control step, in place"},
  {NULL, NULL, 0, NULL}};
static struct PyModuleDef uos_module = {PyModuleDef_HEAD_INIT, "@MOD@", NULL, -1, uos_methods};
PyMODINIT_FUNC PyInit_@MOD@(void) {
  import_array();
  return PyModule_Create(&uos_module);
}
"""


# the plant's control period alone: ``uos_period``; and its dynamics terms ``uos_terms`` (M, b = nle + D v)
PLANT_DRIVER = r"""
int uos_period(const double* q, const double* v, const double* tau, double* q_out, double* v_out) {
  return period(q, v, tau, q_out, v_out);
}

void uos_terms(const double* q, const double* v, double* M, double* b) {
  uos_kinematics(&UOS_MODEL_P, q, v, &uos_wp);
  uos_nle(&UOS_MODEL_P, v, &uos_wp, b);
  uos_crba(&UOS_MODEL_P, &uos_wp, M);
}
"""

# the plant's period as a CPython extension (appended to the plant's source): ``period(q, v, tau)`` returns the
# state one period later as two new arrays, or None when it is not finite (CompiledPlant.period without ctypes'
# argument conversion and the copies in and out)
PLANT_EXTENSION = _EXTENSION_HEAD + r"""
static PyObject* uos_py_period(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3) {
    PyErr_SetString(PyExc_TypeError, "period(q, v, tau)");
    return NULL;
  }
  const double* q = uos_data(args[0], UOS_NV, 0);
  if (!q) return NULL;
  const double* v = uos_data(args[1], UOS_NV, 0);
  if (!v) return NULL;
  const double* tau = uos_data(args[2], UOS_NR_P, 0);
  if (!tau) return NULL;
  npy_intp n = UOS_NV;
  PyObject* q_out = PyArray_SimpleNew(1, &n, NPY_DOUBLE);
  PyObject* v_out = PyArray_SimpleNew(1, &n, NPY_DOUBLE);
  if (!q_out || !v_out) {
    Py_XDECREF(q_out);
    Py_XDECREF(v_out);
    return NULL;
  }
  double* qd = (double*)PyArray_DATA((PyArrayObject*)q_out);
  double* vd = (double*)PyArray_DATA((PyArrayObject*)v_out);
  period(q, v, tau, qd, vd);
  for (int i = 0; i < UOS_NV; ++i)
    if (!isfinite(qd[i]) || !isfinite(vd[i])) {
      Py_DECREF(q_out);
      Py_DECREF(v_out);
      Py_RETURN_NONE;
    }
  PyObject* out = PyTuple_Pack(2, q_out, v_out);
  Py_DECREF(q_out);
  Py_DECREF(v_out);
  return out;
}

static PyMethodDef uos_methods[] = {
  {"period", (PyCFunction)(void (*)(void))uos_py_period, METH_FASTCALL, "one control period of the plant"},
  {NULL, NULL, 0, NULL}};
static struct PyModuleDef uos_module = {PyModuleDef_HEAD_INIT, "@MOD@", NULL, -1, uos_methods};
PyMODINIT_FUNC PyInit_@MOD@(void) {
  import_array();
  return PyModule_Create(&uos_module);
}
"""
