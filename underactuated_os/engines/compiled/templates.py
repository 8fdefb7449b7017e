"""C sources, as templates, compiled with the code CasADi generates: the drivers and the CPython extension.

Placeholders ``@NAME@`` are replaced by the generator (:mod:`.loop`, :mod:`.plant`, :mod:`.build`): ``NV``, ``NR``,
``NK`` (joints, active components, all components), ``IWC``/``WC`` and ``IWP``/``WP`` (the integer and real work
sizes of the generated ``ctrl`` and ``period`` functions), ``MOD`` (the extension module's name).
"""

__all__ = ["EXTENSION", "LOOP_DRIVER", "PLANT_DRIVER"]

# the whole loop: ``uos_step`` (one command) and ``uos_run`` (n commands, the plant between them)
LOOP_DRIVER = r"""
#include <string.h>
#include <math.h>
int ctrl(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int ctrl_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int period(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int period_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);

#define NV @NV@
#define NR @NR@
#define NK @NK@
static casadi_int iw_c[@IWC@ + 1]; static casadi_real w_c[@WC@ + 1];
static casadi_int iw_p[@IWP@ + 1]; static casadi_real w_p[@WP@ + 1];

int uos_step(const double* q, const double* v, const double* x, const double* xd, const double* xdd,
             const double* integral, double* tau, double* integral_out, double* p, double* measure) {
  const casadi_real* arg[6] = {q, v, x, xd, xdd, integral};
  casadi_real* res[5] = {tau, integral_out, p, measure, 0};
  double err[NR];
  res[4] = err;
  return ctrl(arg, res, iw_c, w_c, 0);
}

int uos_run(int n, const double* q0, const double* v0, const double* x, const double* xd, const double* xdd,
            double* integral, double* q, double* v, double* tau, double* p, double* err, double* meas) {
  memcpy(q, q0, sizeof(double) * NV);
  memcpy(v, v0, sizeof(double) * NV);
  double integral_new[NR];
  for (int k = 0; k < n; ++k) {
    const casadi_real* arg[6] = {q + k * NV, v + k * NV, x + k * NR, xd + k * NR, xdd + k * NR, integral};
    casadi_real* res[5] = {tau + k * NR, integral_new, p + k * NK, meas + k, err + k * NR};
    if (ctrl(arg, res, iw_c, w_c, 0)) return 1;
    memcpy(integral, integral_new, sizeof(double) * NR);
    if (k + 1 < n) {
      const casadi_real* parg[3] = {q + k * NV, v + k * NV, tau + k * NR};
      casadi_real* pres[2] = {q + (k + 1) * NV, v + (k + 1) * NV};
      if (period(parg, pres, iw_p, w_p, 0)) return 2;
      for (int i = 0; i < NV; ++i) if (!isfinite(q[(k + 1) * NV + i]) || !isfinite(v[(k + 1) * NV + i])) return 3;
    }
  }
  return 0;
}
"""


# the law as a CPython extension (appended to the loop's source): ``step(...)`` on buffers, in place
EXTENSION = r"""
#define PY_SSIZE_T_CLEAN
#include <Python.h>

static int uos_getbuf(PyObject* o, Py_buffer* b, Py_ssize_t n, int writable) {
  if (PyObject_GetBuffer(o, b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0)) < 0) return -1;
  if (b->len != n * (Py_ssize_t)sizeof(double) || b->format == NULL || strcmp(b->format, "d") != 0) {
    PyBuffer_Release(b);
    PyErr_SetString(PyExc_ValueError, "step() takes contiguous float64 arrays of the controller's sizes");
    return -1;
  }
  return 0;
}

static PyObject* uos_py_step(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 7) {
    PyErr_SetString(PyExc_TypeError, "step(q, v, x_des, xd_des, xdd_des, integral, tau_out)");
    return NULL;
  }
  Py_buffer b[7];
  const Py_ssize_t sizes[7] = {NV, NV, NR, NR, NR, NR, NR};
  int i;
  for (i = 0; i < 7; ++i) {
    if (uos_getbuf(args[i], &b[i], sizes[i], i >= 5) < 0) {
      while (i--) PyBuffer_Release(&b[i]);
      return NULL;
    }
  }
  double integral_new[NR], p[NK], meas, err[NR];
  const casadi_real* arg[6] = {b[0].buf, b[1].buf, b[2].buf, b[3].buf, b[4].buf, b[5].buf};
  casadi_real* res[5] = {b[6].buf, integral_new, p, &meas, err};
  int rc = ctrl(arg, res, iw_c, w_c, 0);
  memcpy(b[5].buf, integral_new, sizeof(double) * NR);
  for (i = 0; i < 7; ++i) PyBuffer_Release(&b[i]);
  if (rc) {
    PyErr_SetString(PyExc_RuntimeError, "the compiled control law failed");
    return NULL;
  }
  return PyFloat_FromDouble(meas);
}

static PyMethodDef uos_methods[] = {
  {"step", (PyCFunction)(void (*)(void))uos_py_step, METH_FASTCALL, "one control step, in place"},
  {NULL, NULL, 0, NULL}};
static struct PyModuleDef uos_module = {PyModuleDef_HEAD_INIT, "@MOD@", NULL, -1, uos_methods};
PyMODINIT_FUNC PyInit_@MOD@(void) { return PyModule_Create(&uos_module); }
"""


# the plant's control period alone: ``uos_period``
PLANT_DRIVER = r"""
int period(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
static casadi_int iw_p[@IWP@ + 1]; static casadi_real w_p[@WP@ + 1];
int uos_period(const double* q, const double* v, const double* tau, double* q_out, double* v_out) {
  const casadi_real* arg[3] = {q, v, tau};
  casadi_real* res[2] = {q_out, v_out};
  return period(arg, res, iw_p, w_p, 0);
}
"""
