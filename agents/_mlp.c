/* The inference pass of the agents' ReLU networks (agents/mlp.py), in float64.
 *
 * Mlp(sizes, packed): ``sizes`` (L+1,) int64 layer widths (d inputs, k outputs);
 * ``packed`` float64: [x_mean (d), x_std (d), y_mean (k), y_std (k), lo (k), hi (k),
 * then per layer the weights as (in, out) rows and the biases]. For an input x,
 *
 *     a_0 = (x - x_mean) / x_std,   a_l = relu(W_l^T a_(l-1) + b_l),
 *     y   = clip(y_std * (W_L^T a_(L-1) + b_L) + y_mean, lo, hi).
 *
 * net.one(x_1, ..., x_d) answers one query from Python floats (METH_FASTCALL: about
 * 0.05 us of call overhead, against about 0.5 us for a numba dispatch; see
 * benchmarks/bench_mlp.py): a float for one output, a tuple for several.
 * net.many(x, out) fills out (n, k) from x (n, d), both C-contiguous float64, with the
 * GIL released. Compiled with -ffp-contract=off, so each sum is rounded as written.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define MAX_LAYERS 16
#define MAX_WIDTH 4096

typedef struct {
    PyObject_HEAD
    int n_layers, d, k, width;
    int sizes[MAX_LAYERS + 1];
    double *p;      /* packed numbers */
    double *theta;  /* p + 6 heads */
    double *buf;    /* 2 * width scratch for one() (the GIL is held there) */
} Mlp;

/* out = act(W^T in + bias), W stored (in, out): the outputs are independent
 * accumulators, so the inner loop vectorises and no sum waits on the previous one. */
static inline const double *dense(const double *restrict w, const double *restrict in,
                                  double *restrict out, const int n_in, const int n_out,
                                  const int relu) {
    const double *restrict bias = w + (Py_ssize_t)n_in * n_out;
    for (int o = 0; o < n_out; o++) out[o] = bias[o];
    for (int q = 0; q < n_in; q++) {
        const double x = in[q];
        const double *restrict row = w + (Py_ssize_t)q * n_out;
        for (int o = 0; o < n_out; o++) out[o] += row[o] * x;
    }
    if (relu)
        for (int o = 0; o < n_out; o++) out[o] = out[o] > 0.0 ? out[o] : 0.0;
    return bias + n_out;
}

/* AVX2 clone where the CPU has it, the baseline elsewhere (chosen at load time). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=haswell", "default")))
#endif
static void forward(const Mlp *m, const double *x, double *a, double *b, double *y) {
    const int d = m->d, k = m->k;
    const double *x_mean = m->p, *x_std = m->p + d;
    const double *y_mean = m->p + 2 * d, *y_std = y_mean + k, *lo = y_std + k, *hi = lo + k;
    for (int j = 0; j < d; j++) a[j] = (x[j] - x_mean[j]) / x_std[j];
    const double *w = m->theta;
    for (int l = 0; l < m->n_layers; l++) {
        w = dense(w, a, b, m->sizes[l], m->sizes[l + 1], l < m->n_layers - 1);
        double *t = a;
        a = b;
        b = t;
    }
    for (int o = 0; o < k; o++) {
        double v = a[o] * y_std[o] + y_mean[o];
        if (v < lo[o]) v = lo[o];
        if (v > hi[o]) v = hi[o];
        y[o] = v;
    }
}

static int get_buffer(PyObject *obj, Py_buffer *view, const char *fmt, Py_ssize_t itemsize,
                      int writable, const char *what) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) return -1;
    const char *f = view->format ? view->format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    if (view->itemsize != itemsize || strchr(fmt, *f) == NULL || f[1] != '\0') {
        PyErr_Format(PyExc_TypeError, "Mlp: %s must be a contiguous %s array", what,
                     itemsize == 8 && strchr(fmt, 'd') ? "float64" : "int64");
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static int Mlp_init(Mlp *self, PyObject *args, PyObject *kwds) {
    PyObject *sizes_obj, *packed_obj;
    if (!PyArg_ParseTuple(args, "OO", &sizes_obj, &packed_obj)) return -1;
    Py_buffer sv, pv;
    if (get_buffer(sizes_obj, &sv, "qlL", 8, 0, "sizes") < 0) return -1;
    Py_ssize_t n_sizes = sv.len / 8;
    if (n_sizes < 2 || n_sizes > MAX_LAYERS + 1) {
        PyBuffer_Release(&sv);
        PyErr_Format(PyExc_ValueError, "Mlp: need 2 to %d layer widths, got %zd",
                     MAX_LAYERS + 1, n_sizes);
        return -1;
    }
    const int64_t *s = (const int64_t *)sv.buf;
    Py_ssize_t n_theta = 0;
    int width = 0;
    for (Py_ssize_t i = 0; i < n_sizes; i++) {
        if (s[i] < 1 || s[i] > MAX_WIDTH) {
            PyBuffer_Release(&sv);
            PyErr_Format(PyExc_ValueError, "Mlp: layer widths must be in [1, %d]", MAX_WIDTH);
            return -1;
        }
        self->sizes[i] = (int)s[i];
        if (s[i] > width) width = (int)s[i];
        if (i > 0) n_theta += s[i - 1] * s[i] + s[i];
    }
    PyBuffer_Release(&sv);
    self->n_layers = (int)n_sizes - 1;
    self->d = self->sizes[0];
    self->k = self->sizes[n_sizes - 1];
    self->width = width;
    Py_ssize_t n_packed = 2 * self->d + 4 * self->k + n_theta;
    if (get_buffer(packed_obj, &pv, "d", 8, 0, "packed") < 0) return -1;
    if (pv.len != (Py_ssize_t)sizeof(double) * n_packed) {
        PyErr_Format(PyExc_ValueError, "Mlp: packed must hold %zd float64 numbers for these "
                     "sizes, got %zd", n_packed, pv.len / (Py_ssize_t)sizeof(double));
        PyBuffer_Release(&pv);
        return -1;
    }
    PyMem_Free(self->p);
    PyMem_Free(self->buf);
    self->p = PyMem_Malloc(sizeof(double) * n_packed);
    self->buf = PyMem_Malloc(sizeof(double) * (2 * width + self->k));
    if (self->p == NULL || self->buf == NULL) {
        PyBuffer_Release(&pv);
        PyErr_NoMemory();
        return -1;
    }
    memcpy(self->p, pv.buf, sizeof(double) * n_packed);
    PyBuffer_Release(&pv);
    self->theta = self->p + 2 * self->d + 4 * self->k;
    return 0;
}

static void Mlp_dealloc(Mlp *self) {
    PyMem_Free(self->p);
    PyMem_Free(self->buf);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *Mlp_one(Mlp *self, PyObject *const *args, Py_ssize_t nargs) {
    if (self->p == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Mlp not initialised");
        return NULL;
    }
    if (nargs != self->d) {
        PyErr_Format(PyExc_TypeError, "one() takes %d floats, got %zd", self->d, nargs);
        return NULL;
    }
    double xs[64];
    if (self->d > 64) {
        PyErr_SetString(PyExc_ValueError, "one() serves networks of at most 64 inputs");
        return NULL;
    }
    for (Py_ssize_t j = 0; j < nargs; j++) {
        xs[j] = PyFloat_AsDouble(args[j]);
        if (xs[j] == -1.0 && PyErr_Occurred()) return NULL;
    }
    double *a = self->buf, *b = self->buf + self->width, *y = b + self->width;
    forward(self, xs, a, b, y);
    if (self->k == 1) return PyFloat_FromDouble(y[0]);
    PyObject *out = PyTuple_New(self->k);
    if (out == NULL) return NULL;
    for (int o = 0; o < self->k; o++) {
        PyObject *f = PyFloat_FromDouble(y[o]);
        if (f == NULL) {
            Py_DECREF(out);
            return NULL;
        }
        PyTuple_SET_ITEM(out, o, f);
    }
    return out;
}

static PyObject *Mlp_many(Mlp *self, PyObject *args) {
    PyObject *x_obj, *out_obj;
    if (!PyArg_ParseTuple(args, "OO", &x_obj, &out_obj)) return NULL;
    if (self->p == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Mlp not initialised");
        return NULL;
    }
    Py_buffer xv, ov;
    if (get_buffer(x_obj, &xv, "d", 8, 0, "x") < 0) return NULL;
    if (get_buffer(out_obj, &ov, "d", 8, 1, "out") < 0) {
        PyBuffer_Release(&xv);
        return NULL;
    }
    Py_ssize_t n = xv.len / (8 * self->d);
    if (xv.len != 8 * n * self->d || ov.len != 8 * n * self->k) {
        PyErr_Format(PyExc_ValueError, "many(): x must hold n x %d and out n x %d float64 "
                     "numbers", self->d, self->k);
        PyBuffer_Release(&xv);
        PyBuffer_Release(&ov);
        return NULL;
    }
    double *scratch = malloc(sizeof(double) * 2 * self->width);
    if (scratch == NULL) {
        PyBuffer_Release(&xv);
        PyBuffer_Release(&ov);
        return PyErr_NoMemory();
    }
    const double *x = xv.buf;
    double *y = ov.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++)
        forward(self, x + i * self->d, scratch, scratch + self->width, y + i * self->k);
    Py_END_ALLOW_THREADS
    free(scratch);
    PyBuffer_Release(&xv);
    PyBuffer_Release(&ov);
    Py_RETURN_NONE;
}

static PyMethodDef Mlp_methods[] = {
    {"one", (PyCFunction)(void (*)(void))Mlp_one, METH_FASTCALL,
     "one(x_1, ..., x_d) -> the output (a float, or a tuple of k floats)"},
    {"many", (PyCFunction)Mlp_many, METH_VARARGS,
     "many(x, out): out (n, k) = the network on x (n, d), both C-contiguous float64"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject MlpType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "slip_gym.agents._mlp.Mlp",
    .tp_basicsize = sizeof(Mlp),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A ReLU network in float64 (see the module docstring).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Mlp_init,
    .tp_dealloc = (destructor)Mlp_dealloc,
    .tp_methods = Mlp_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "slip_gym.agents._mlp",
    "The inference pass of the agents' ReLU networks (C).", -1, NULL,
};

PyMODINIT_FUNC PyInit__mlp(void) {
    if (PyType_Ready(&MlpType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&MlpType);
    if (PyModule_AddObject(m, "Mlp", (PyObject *)&MlpType) < 0) {
        Py_DECREF(&MlpType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
