/* Single-query forward pass of the paper's 2-20-50-20-1 ReLU network.
 *
 * The compiled (numba) pass costs about 0.5 us of dispatch per Python call on top of
 * the arithmetic; this METH_FASTCALL method costs about 0.05 us, so one query of the
 * network from Python is a few hundred nanoseconds (benchmarks/bench_agents.py).
 *
 * PaperNet(packed) copies ``packed`` (float64): [x_mean (2), x_std (2), y_mean, y_std,
 * angle_lo, angle_hi, then per layer the weights as (in, out) rows and the biases],
 * the layout of agents.inverse_net._forward_paper. net.angle(v, t) returns
 * clip(y_mean + y_std * MLP((v, t) standardised), angle_lo, angle_hi) in radians.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

#define HEAD 8
#define N_THETA (2 * 20 + 20 + 20 * 50 + 50 + 50 * 20 + 20 + 20 * 1 + 1)
#define N_PACKED (HEAD + N_THETA)

typedef struct {
    PyObject_HEAD
    double p[N_PACKED];
} PaperNet;

/* out = act(W^T in + bias), W stored (in, out), as axpy over the inputs: the outputs
 * are independent accumulators, so the inner loop vectorises and no sum waits on the
 * previous one; inlined with constant sizes, each layer is straight vector code. */
static inline __attribute__((always_inline)) const double *
dense(const double *restrict w, const double *restrict in, double *restrict out,
      const int n_in, const int n_out, const int relu) {
    const double *restrict bias = w + n_in * n_out;
    for (int o = 0; o < n_out; o++) out[o] = bias[o];
    for (int q = 0; q < n_in; q++) {
        const double x = in[q];
        const double *restrict row = w + q * n_out;
        for (int o = 0; o < n_out; o++) out[o] += row[o] * x;
    }
    if (relu)
        for (int o = 0; o < n_out; o++) out[o] = out[o] > 0.0 ? out[o] : 0.0;
    return bias + n_out;
}

/* AVX2/FMA clone where the CPU has them, the baseline elsewhere (chosen at load time). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=haswell", "default")))
#endif
static double forward(const double *p, double v, double t) {
    double x[2], h1[20], h2[50], h3[20], y[1];
    x[0] = (v - p[0]) / p[2];
    x[1] = (t - p[1]) / p[3];
    const double *w = p + HEAD;
    w = dense(w, x, h1, 2, 20, 1);
    w = dense(w, h1, h2, 20, 50, 1);
    w = dense(w, h2, h3, 50, 20, 1);
    dense(w, h3, y, 20, 1, 0);
    double angle = y[0] * p[5] + p[4];
    if (angle < p[6]) angle = p[6];
    if (angle > p[7]) angle = p[7];
    return angle;
}

static int PaperNet_init(PaperNet *self, PyObject *args, PyObject *kwds) {
    PyObject *obj;
    if (!PyArg_ParseTuple(args, "O", &obj)) return -1;
    Py_buffer view;
    if (PyObject_GetBuffer(obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    int ok = view.itemsize == sizeof(double) && view.format && strcmp(view.format, "d") == 0
             && view.len == (Py_ssize_t)sizeof(double) * N_PACKED;
    if (ok) memcpy(self->p, view.buf, sizeof(double) * N_PACKED);
    PyBuffer_Release(&view);
    if (!ok) {
        PyErr_Format(PyExc_ValueError, "PaperNet needs %d contiguous float64 numbers",
                     N_PACKED);
        return -1;
    }
    return 0;
}

static PyObject *PaperNet_angle(PaperNet *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "angle(apex_speed, target_speed) takes 2 floats");
        return NULL;
    }
    double v = PyFloat_AsDouble(args[0]);
    if (v == -1.0 && PyErr_Occurred()) return NULL;
    double t = PyFloat_AsDouble(args[1]);
    if (t == -1.0 && PyErr_Occurred()) return NULL;
    return PyFloat_FromDouble(forward(self->p, v, t));
}

static PyMethodDef PaperNet_methods[] = {
    {"angle", (PyCFunction)(void (*)(void))PaperNet_angle, METH_FASTCALL,
     "angle(apex_speed, target_speed) -> touchdown angle [rad]"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject PaperNetType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "slip_gym.agents._mlp.PaperNet",
    .tp_basicsize = sizeof(PaperNet),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "The 2-20-50-20-1 network for single queries (see the module docstring).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)PaperNet_init,
    .tp_methods = PaperNet_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "slip_gym.agents._mlp",
    "Single-query forward pass of the paper's network (C, METH_FASTCALL).", -1, NULL,
};

PyMODINIT_FUNC PyInit__mlp(void) {
    if (PyType_Ready(&PaperNetType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&PaperNetType);
    if (PyModule_AddObject(m, "PaperNet", (PyObject *)&PaperNetType) < 0) {
        Py_DECREF(&PaperNetType);
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddIntConstant(m, "N_PACKED", N_PACKED) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
