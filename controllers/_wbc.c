/* The momentum-aware QP's rows (controllers/momentum_wbc.py, MomentumWbc.build), filled
 * in place from the tick's pinocchio quantities, and the closed loop's other per-tick
 * passes (controllers/g1_loop.py, running.py, slip_embedding.py).
 *
 * assemble(eq_A, eq_b, ineq_A, ineq_b, tau_A, tau_b, S, sb,
 *          M, h, J_l, J_r, bias_l, bias_r, T_l, T_r, v_l, v_r, e_l, e_r,
 *          foot_l_p, foot_l_v, foot_l_a, foot_r_p, foot_r_v, foot_r_a, force_l, force_r,
 *          A_G, dAv, last_cam, cam_ref, J_t, bias_t, Jt_qd, e_t, com, m_v_com,
 *          com_p, com_v, com_a,
 *          q, qd, posture, q_lower, q_upper, w_posture, w_trunk, w_cam, w_moment,
 *          v_index, q_index, contact_l, contact_r, joint_limits, params, limits) -> rows
 *
 * Every array is C-contiguous: float64, the two index arrays int64. The outputs are
 * the blocks MomentumWbc hands to placo.Problem, shaped for this tick's columns
 * n = nv + 6 (contacts): eq_A (6 + 6 contacts, n), ineq_A (9 contacts [+ 2 nj] + 2 nj,
 * n: the contacts' rows, the joint-limit rows, constant and left as they are, then the
 * torque limits |tau| <= limits as rows of ">= 0", written as placo.Problem.add_limit
 * writes them: -(T x + t - limits) >= 0, then T x + t + limits >= 0), tau_A (nj, n),
 * S (rows, n).
 * Entries this function does not write must be zero (the buffers are made with
 * zeros; S is cleared here, its rows moving with the tasks that are on).
 * The inputs are the pinocchio quantities (mass matrix, non-linear effects, sole
 * Jacobians and their bias accelerations dJ qd, placements, sole twists J qd,
 * orientation errors), the targets (foot_*_p, _v, _a: a sole's position, velocity and
 * acceleration, (3,) each; force_* a (3,) array or None; com_p, _v, _a likewise) and the
 * square roots of the task weights; m_v_com is the linear momentum A_G[:3] qd (the CoM
 * velocity times the mass, divided here), m_v_com and w_cam are None when their task is
 * off. params (float64):
 * foot_kp l/r, swing weights l (pos, rot), r (pos, rot), torque_cost, mu, half width,
 * half length, min_normal_force, force_weight, com_weight (0: no CoM task), com_kp,
 * mass, cam_gain, trunk_kp, posture_kp, qdd_safe. Returns the soft rows written.
 *
 * rotation_error(E): the orientation error of momentum_wbc.py (see below);
 * transform_error(R_ref, T): the same of R_ref R^T, R the rotation of a transform.
 *
 * solution: MomentumWbc.solve's split of the QP solution and its torques.
 *
 * placo_state: robots/g1.py's mujoco_to_placo_state, the loop's state conversion.
 *
 * lateral_reference, stance_sample: the stance's lateral reference and CoM reference of
 * running.py (the template's rows and the lateral reference interpolated), rounding for
 * rounding.
 *
 * swing_curve: the swing curve of slip_embedding.py, rounding for rounding.
 *
 * pelvis_tilt, any_below, peak_ratio, all_finite: the loop's per-tick checks (the fall
 * detector's tilt and heights, a tick's largest torque ratio, a finite QP solution), the
 * Python's float expressions and numpy's comparisons and divisions without its temporary
 * arrays (see below).
 *
 * Each entry is computed with the operations, and in the order, of the numpy or Python
 * expressions it replaces (one rounding per operation; compiled with
 * -ffp-contract=off, so no product is fused into a sum; Python's float powers through
 * libm's pow): the values equal the ones before bit for bit. The matrix-vector products
 * stay numpy's: computed in Python, or here by numpy's own PyArray_MatrixProduct2 (what
 * ndarray.dot calls) on the same views of the same operands, so the BLAS call is the
 * same (tests/test_wbc_compiled_tick.py checks each pass against the Python).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#define N_ARGS 57
#define N_PARAMS 19

/* The data of a C-contiguous array of ``type`` with ``size`` elements (any shape); with
 * rows >= 0 also its shape (rows, cols); NULL with an error naming ``name`` otherwise. */
static void *array_data(const char *fn, PyObject *obj, const char *name, int type,
                        Py_ssize_t size, Py_ssize_t rows, Py_ssize_t cols) {
    if (!PyArray_Check(obj)) {
        PyErr_Format(PyExc_TypeError, "%s: %s must be a numpy array", fn, name);
        return NULL;
    }
    PyArrayObject *a = (PyArrayObject *)obj;
    if (PyArray_TYPE(a) != type || !PyArray_IS_C_CONTIGUOUS(a)) {
        PyErr_Format(PyExc_ValueError, "%s: %s must be C-contiguous %s", fn, name,
                     type == NPY_DOUBLE ? "float64" : "int64");
        return NULL;
    }
    if (rows >= 0) {
        if (PyArray_NDIM(a) != 2 || PyArray_DIM(a, 0) != rows || PyArray_DIM(a, 1) != cols) {
            PyErr_Format(PyExc_ValueError, "%s: %s must have the shape (%zd, %zd)",
                         fn, name, rows, cols);
            return NULL;
        }
    } else if (size >= 0 && PyArray_SIZE(a) != size) {
        PyErr_Format(PyExc_ValueError, "%s: %s must have %zd elements, got %zd", fn, name,
                     size, (Py_ssize_t)PyArray_SIZE(a));
        return NULL;
    }
    return PyArray_DATA(a);
}

static Py_ssize_t rows_of(PyObject *obj) {
    return PyArray_Check(obj) && PyArray_NDIM((PyArrayObject *)obj) >= 1
               ? PyArray_DIM((PyArrayObject *)obj, 0) : -1;
}

static Py_ssize_t cols_of(PyObject *obj) {
    return PyArray_Check(obj) && PyArray_NDIM((PyArrayObject *)obj) == 2
               ? PyArray_DIM((PyArrayObject *)obj, 1) : -1;
}

#define GET(var, k, size)                                                  \
    double *var = array_data("assemble", args[k], #var, NPY_DOUBLE, size, -1, 0);      \
    if (var == NULL) return NULL;
#define GET2(var, k, rows, cols)                                           \
    double *var = array_data("assemble", args[k], #var, NPY_DOUBLE, -1, rows, cols);   \
    if (var == NULL) return NULL;
#define GET_OPT(var, k, size)                                              \
    double *var = NULL;                                                    \
    if (args[k] != Py_None) {                                              \
        var = array_data("assemble", args[k], #var, NPY_DOUBLE, size, -1, 0);          \
        if (var == NULL) return NULL;                                      \
    }

/* (x >= 0 or NaN) ? x : 0, numpy's maximum(x, 0.0) */
static inline double np_maximum0(double x) { return (x >= 0.0 || isnan(x)) ? x : 0.0; }

static PyObject *assemble(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != N_ARGS) {
        PyErr_Format(PyExc_TypeError, "assemble takes %d arguments, got %zd", N_ARGS, nargs);
        return NULL;
    }
    const Py_ssize_t nv = rows_of(args[8]), nj = rows_of(args[50]);
    if (nv < 6 || nj <= 0 || nj > nv) {
        PyErr_SetString(PyExc_ValueError, "assemble: M must be (nv, nv), v_index (nj,)");
        return NULL;
    }
    const int contact[2] = {PyObject_IsTrue(args[52]), PyObject_IsTrue(args[53])};
    const int joint_limits = PyObject_IsTrue(args[54]);
    if (contact[0] < 0 || contact[1] < 0 || joint_limits < 0) return NULL;
    const int nc = contact[0] + contact[1];
    const Py_ssize_t n = nv + 6 * nc;
    const Py_ssize_t n_eq = 6 + 6 * nc, n_ineq = 9 * nc + (joint_limits ? 2 * nj : 0) + 2 * nj;
    const Py_ssize_t n_soft = rows_of(args[6]);
    if (n_soft < nj + 2 * 6 + 3 + 3 + 3 + nj || cols_of(args[6]) != n) {
        PyErr_SetString(PyExc_ValueError, "assemble: S must have the tick's columns and room "
                                          "for every soft row");
        return NULL;
    }
    GET2(eq_A, 0, n_eq, n)
    GET(eq_b, 1, n_eq)
    GET2(ineq_A, 2, n_ineq, n)
    GET(ineq_b, 3, n_ineq)
    GET2(tau_A, 4, nj, n)
    GET(tau_b, 5, nj)
    GET2(S, 6, n_soft, n)
    GET(sb, 7, n_soft)
    GET2(M, 8, nv, nv)
    GET(h, 9, nv)
    GET2(J_l, 10, 6, nv)
    GET2(J_r, 11, 6, nv)
    GET(bias_l, 12, 6)
    GET(bias_r, 13, 6)
    GET2(T_l, 14, 4, 4)
    GET2(T_r, 15, 4, 4)
    GET(v_l, 16, 6)
    GET(v_r, 17, 6)
    GET(e_l, 18, 3)
    GET(e_r, 19, 3)
    GET(foot_l_p, 20, 3)
    GET(foot_l_v, 21, 3)
    GET(foot_l_a, 22, 3)
    GET(foot_r_p, 23, 3)
    GET(foot_r_v, 24, 3)
    GET(foot_r_a, 25, 3)
    GET_OPT(force_l, 26, 3)
    GET_OPT(force_r, 27, 3)
    GET2(A_G, 28, 6, nv)
    GET(dAv, 29, 6)
    GET(last_cam, 30, 3)
    GET(cam_ref, 31, 3)
    GET2(J_t, 32, 3, nv)
    GET(bias_t, 33, 3)
    GET(Jt_qd, 34, 3)
    GET(e_t, 35, 3)
    GET(com, 36, 3)
    GET_OPT(m_v_com, 37, 3)
    GET(com_p, 38, 3)
    GET(com_v, 39, 3)
    GET(com_a, 40, 3)
    GET(q, 41, -1)
    GET(qd, 42, nv)
    GET(posture, 43, nj)
    GET(q_lower, 44, nj)
    GET(q_upper, 45, nj)
    GET(w_posture, 46, nj)
    GET(w_trunk, 47, 3)
    GET_OPT(w_cam, 48, 3)
    GET(w_moment, 49, 3)
    int64_t *v_index = array_data("assemble", args[50], "v_index", NPY_INT64, nj, -1, 0);
    if (v_index == NULL) return NULL;
    int64_t *q_index = array_data("assemble", args[51], "q_index", NPY_INT64, nj, -1, 0);
    if (q_index == NULL) return NULL;
    GET(params, 55, N_PARAMS)
    GET(limits, 56, nj)
    const Py_ssize_t nq = PyArray_SIZE((PyArrayObject *)args[41]);
    for (Py_ssize_t i = 0; i < nj; i++) {
        if (v_index[i] < 0 || v_index[i] >= nv || q_index[i] < 0 || q_index[i] >= nq) {
            PyErr_SetString(PyExc_ValueError, "assemble: an index is out of range");
            return NULL;
        }
    }

    const double foot_kp[2] = {params[0], params[1]};
    const double swing_w[2][2] = {{params[2], params[3]}, {params[4], params[5]}};
    const double torque_cost = params[6], mu = params[7], half_w = params[8],
                 half_l = params[9], min_normal_force = params[10], force_weight = params[11],
                 com_weight = params[12], com_kp = params[13], mass = params[14],
                 cam_gain = params[15], trunk_kp = params[16], posture_kp = params[17],
                 qdd_safe = params[18];
    const double *J[2] = {J_l, J_r}, *bias[2] = {bias_l, bias_r}, *T[2] = {T_l, T_r};
    const double *v[2] = {v_l, v_r}, *e_rot[2] = {e_l, e_r};
    const double *foot_p[2] = {foot_l_p, foot_r_p}, *foot_v[2] = {foot_l_v, foot_r_v},
                 *foot_a[2] = {foot_l_a, foot_r_a};
    const double *force[2] = {force_l, force_r};

    /* dynamics: the first six rows of D = [M, -J_c^T] and of h; tau = D[v_index] x + h */
    int col[2] = {0, 0};
    for (int s = 0, k = 0; s < 2; s++)
        if (contact[s]) col[s] = (int)(nv + 6 * k++);
    for (Py_ssize_t r = 0; r < 6; r++) {
        double *row = eq_A + r * n;
        memcpy(row, M + r * nv, nv * sizeof(double));
        for (int s = 0; s < 2; s++)
            if (contact[s])
                for (int j = 0; j < 6; j++) row[col[s] + j] = -J[s][j * nv + r];
        eq_b[r] = h[r];
    }
    for (Py_ssize_t i = 0; i < nj; i++) {
        const int64_t r = v_index[i];
        double *row = tau_A + i * n;
        memcpy(row, M + r * nv, nv * sizeof(double));
        for (int s = 0; s < 2; s++)
            if (contact[s])
                for (int j = 0; j < 6; j++) row[col[s] + j] = -J[s][j * nv + r];
        tau_b[i] = h[r];
    }

    memset(S, 0, n_soft * n * sizeof(double));
    Py_ssize_t r = 0;
    if (torque_cost > 0.0) {
        const double w = sqrt(torque_cost);
        for (Py_ssize_t i = 0; i < nj; i++) {
            for (Py_ssize_t c = 0; c < n; c++) S[(r + i) * n + c] = w * tau_A[i * n + c];
            sb[r + i] = w * tau_b[i];
        }
        r += nj;
    }

    /* contacts and soles */
    Py_ssize_t r_eq = 6, r_ineq = 0;
    for (int s = 0; s < 2; s++) {
        const double *Js = J[s], *Ts = T[s], *vs = v[s], *es = e_rot[s];
        const double *p_ref = foot_p[s], *v_ref = foot_v[s], *a_ref = foot_a[s];
        const double kp = foot_kp[s], kd = 2.0 * sqrt(kp);
        if (contact[s]) {
            const int c0 = col[s];
            double target[6];
            for (int i = 0; i < 3; i++) {
                target[i] = kp * (p_ref[i] - Ts[i * 4 + 3]) - kd * vs[i];
                target[3 + i] = kp * es[i] - kd * vs[3 + i];
            }
            for (int i = 0; i < 6; i++) {
                memcpy(eq_A + (r_eq + i) * n, Js + i * nv, nv * sizeof(double));
                eq_b[r_eq + i] = bias[s][i] - target[i];
            }
            r_eq += 6;
            /* W (6 x 6, the contact's columns): the wrench in the sole's axes */
            double W[6][6] = {{0.0}};
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    W[i][j] = Ts[j * 4 + i];
                    W[3 + i][3 + j] = Ts[j * 4 + i];
                }
            for (int c = 0; c < 6; c++) {
                const double fz = W[2][c];
                const double rows9[9] = {
                    fz,
                    mu * fz - W[0][c], mu * fz + W[0][c], mu * fz - W[1][c], mu * fz + W[1][c],
                    half_w * fz - W[3][c], half_w * fz + W[3][c],
                    half_l * fz - W[4][c], half_l * fz + W[4][c]};
                for (int i = 0; i < 9; i++) ineq_A[(r_ineq + i) * n + c0 + c] = rows9[i];
            }
            for (int i = 0; i < 9; i++) ineq_b[r_ineq + i] = 0.0;
            ineq_b[r_ineq] = -min_normal_force;
            r_ineq += 9;
            for (int i = 0; i < 3; i++) {
                for (int c = 0; c < 6; c++) S[(r + i) * n + c0 + c] = w_moment[i] * W[3 + i][c];
                sb[r + i] = 0.0;
            }
            r += 3;
            if (force[s] != NULL && force_weight > 0.0) {
                const double w = sqrt(force_weight);
                for (int i = 0; i < 3; i++) {
                    for (int j = 0; j < 3; j++) S[(r + i) * n + c0 + j] = w * (i == j ? 1.0 : 0.0);
                    sb[r + i] = -w * force[s][i];
                }
                r += 3;
            }
        } else {
            const double w_pos = sqrt(swing_w[s][0]), w_rot = sqrt(swing_w[s][1]);
            for (int i = 0; i < 3; i++) {
                const double target_lin =
                    a_ref[i] + kp * (p_ref[i] - Ts[i * 4 + 3]) + kd * (v_ref[i] - vs[i]);
                const double target_ang = kp * es[i] - kd * vs[3 + i];
                for (Py_ssize_t c = 0; c < nv; c++) {
                    S[(r + i) * n + c] = w_pos * Js[i * nv + c];
                    S[(r + 3 + i) * n + c] = w_rot * Js[(3 + i) * nv + c];
                }
                sb[r + i] = w_pos * (bias[s][i] - target_lin);
                sb[r + 3 + i] = w_rot * (bias[s][3 + i] - target_ang);
            }
            r += 6;
        }
    }

    /* centre of mass (linear momentum) and centroidal angular momentum */
    if (m_v_com != NULL && com_weight > 0.0) {
        const double *p_ref = com_p, *v_ref = com_v, *a_ref = com_a;
        const double kd = 2.0 * sqrt(com_kp), w = sqrt(com_weight) / mass;
        for (int i = 0; i < 3; i++) {
            const double v_com = m_v_com[i] / mass;
            const double a_star = a_ref[i] + com_kp * (p_ref[i] - com[i]) + kd * (v_ref[i] - v_com);
            for (Py_ssize_t c = 0; c < nv; c++) S[(r + i) * n + c] = w * A_G[i * nv + c];
            sb[r + i] = w * (dAv[i] - mass * a_star);
        }
        r += 3;
    }
    if (w_cam != NULL) {
        for (int i = 0; i < 3; i++) {
            for (Py_ssize_t c = 0; c < nv; c++) S[(r + i) * n + c] = w_cam[i] * A_G[(3 + i) * nv + c];
            sb[r + i] = w_cam[i] * (dAv[3 + i] + cam_gain * (last_cam[i] - cam_ref[i]));
        }
        r += 3;
    }

    /* trunk orientation */
    {
        const double kd = 2.0 * sqrt(trunk_kp);
        for (int i = 0; i < 3; i++) {
            const double a_t = trunk_kp * e_t[i] - kd * Jt_qd[i];
            for (Py_ssize_t c = 0; c < nv; c++) S[(r + i) * n + c] = w_trunk[i] * J_t[i * nv + c];
            sb[r + i] = w_trunk[i] * (bias_t[i] - a_t);
        }
        r += 3;
    }

    /* posture, and the joint-limit safety bounds */
    {
        const double kd = 2.0 * sqrt(posture_kp), two_safe = 2.0 * qdd_safe;
        for (Py_ssize_t i = 0; i < nj; i++) {
            const double qj = q[q_index[i]], qdj = qd[v_index[i]];
            const double a_post = posture_kp * (posture[i] - qj) - kd * qdj;
            S[(r + i) * n + v_index[i]] = w_posture[i];
            sb[r + i] = -w_posture[i] * a_post;
            if (joint_limits) {
                const double up = sqrt(two_safe * np_maximum0(q_upper[i] - qj));
                const double down = sqrt(two_safe * np_maximum0(qj - q_lower[i]));
                ineq_b[r_ineq + i] = up - qdj;
                ineq_b[r_ineq + nj + i] = down + qdj;
            }
        }
        r += nj;
        if (joint_limits) r_ineq += 2 * nj;
    }

    /* torque limits: add_limit's [T; -T] x + [t; -t] <= [l; l] as placo makes it a row
     * of ">= 0": its expression times -1 (exact), [t; -t] + (-[l; l]) before that */
    for (Py_ssize_t i = 0; i < nj; i++) {
        const double *row = tau_A + i * n;
        double *up = ineq_A + (r_ineq + i) * n, *down = ineq_A + (r_ineq + nj + i) * n;
        for (Py_ssize_t c = 0; c < n; c++) {
            up[c] = -row[c];
            down[c] = -(-row[c]);
        }
        ineq_b[r_ineq + i] = -(tau_b[i] + (-limits[i]));
        ineq_b[r_ineq + nj + i] = -((-tau_b[i]) + (-limits[i]));
    }
    return PyLong_FromSsize_t(r);
}

/* A new (3,) float64 array holding a, b, c; NULL on failure. */
static PyObject *vector3(double a, double b, double c) {
    npy_intp dim = 3;
    PyObject *out = PyArray_SimpleNew(1, &dim, NPY_DOUBLE);
    if (out == NULL) return NULL;
    double *x = PyArray_DATA((PyArrayObject *)out);
    x[0] = a;
    x[1] = b;
    x[2] = c;
    return out;
}

/* The rotation vector of E (see rotation_error) as a new (3,) array; Py_None (a new
 * reference) within 1e-3 rad of a half turn. */
static PyObject *error_of(const double *E) {
    const double vee[3] = {E[7] - E[5], E[2] - E[6], E[3] - E[1]};
    double c = 0.5 * (E[0] + E[4] + E[8] - 1.0);
    if (-1.0 > c) c = -1.0; /* Python's max(c, -1.0), then min(c, 1.0) */
    if (1.0 < c) c = 1.0;
    const double theta = acos(c);
    double scale;
    if (theta < 1e-6)
        scale = 0.5;
    else if (theta > M_PI - 1e-3)
        Py_RETURN_NONE;
    else
        scale = theta / (2.0 * sin(theta));
    return vector3(scale * vee[0], scale * vee[1], scale * vee[2]);
}

/* rotation_error(E) -> (3,) or None: the rotation vector [rad] of E = R_ref R^T (a
 * C-contiguous float64 (3, 3)), theta / (2 sin theta) vee(E - E^T) with
 * cos theta = (tr E - 1) / 2 clipped to [-1, 1], 0.5 vee(E - E^T) below 1e-6 rad; None
 * within 1e-3 rad of a half turn, where the skew part vanishes (the caller takes
 * pinocchio's log3 there). As momentum_wbc.py's Python expressions, rounding for
 * rounding. */
static PyObject *rotation_error(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 1) {
        PyErr_SetString(PyExc_TypeError, "rotation_error takes one argument");
        return NULL;
    }
    const double *E = array_data("rotation_error", args[0], "E", NPY_DOUBLE, -1, 3, 3);
    if (E == NULL) return NULL;
    return error_of(E);
}

/* transform_error(R_ref, T) -> (3,) or None: rotation_error(R_ref.dot(R.T)) for R the
 * rotation block of the transform T (a float64 (4, 4) array, any strides). R^T is
 * copied into a C-contiguous array, as ndarray.dot copies the non-contiguous R.T view,
 * and the product is numpy's own (PyArray_MatrixProduct2, what ndarray.dot calls): the
 * same BLAS call on the same operands, the same E bit for bit. */
static PyObject *transform_error(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "transform_error takes two arguments");
        return NULL;
    }
    PyObject *T_obj = args[1];
    if (!PyArray_Check(T_obj) || PyArray_TYPE((PyArrayObject *)T_obj) != NPY_DOUBLE ||
        PyArray_NDIM((PyArrayObject *)T_obj) != 2 ||
        PyArray_DIM((PyArrayObject *)T_obj, 0) != 4 ||
        PyArray_DIM((PyArrayObject *)T_obj, 1) != 4) {
        PyErr_SetString(PyExc_ValueError, "transform_error: T must be a float64 (4, 4) array");
        return NULL;
    }
    PyArrayObject *T = (PyArrayObject *)T_obj;
    npy_intp dims[2] = {3, 3};
    PyObject *Rt = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    if (Rt == NULL) return NULL;
    double *rt = PyArray_DATA((PyArrayObject *)Rt);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) rt[3 * i + j] = *(double *)PyArray_GETPTR2(T, j, i);
    PyObject *E = PyArray_MatrixProduct2(args[0], Rt, NULL);
    Py_DECREF(Rt);
    if (E == NULL) return NULL;
    const double *e = array_data("transform_error", E, "R_ref.dot(R.T)", NPY_DOUBLE, -1, 3,
                                 3);
    PyObject *out = e == NULL ? NULL : error_of(e);
    Py_DECREF(E);
    return out;
}

/* any_below(values, index, bounds) -> bool: whether values.flat[index[i]] < bounds[i]
 * for any i (bounds a (len(index),) array, or one float for every i); values a
 * C-contiguous float64 array (any shape), index int64. The comparisons of numpy's
 * values.ravel().take(index) < bounds, without its arrays. */
static PyObject *any_below(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "any_below takes three arguments");
        return NULL;
    }
    const double *values = array_data("any_below", args[0], "values", NPY_DOUBLE, -1, -1, 0);
    if (values == NULL) return NULL;
    const int64_t *index = array_data("any_below", args[1], "index", NPY_INT64, -1, -1, 0);
    if (index == NULL) return NULL;
    const Py_ssize_t size = PyArray_SIZE((PyArrayObject *)args[0]);
    const Py_ssize_t k = PyArray_SIZE((PyArrayObject *)args[1]);
    const double *bounds = NULL;
    double bound = 0.0;
    if (PyArray_Check(args[2])) {
        bounds = array_data("any_below", args[2], "bounds", NPY_DOUBLE, k, -1, 0);
        if (bounds == NULL) return NULL;
    } else {
        bound = PyFloat_AsDouble(args[2]);
        if (bound == -1.0 && PyErr_Occurred()) return NULL;
    }
    for (Py_ssize_t i = 0; i < k; i++) {
        if (index[i] < 0 || index[i] >= size) {
            PyErr_Format(PyExc_IndexError, "any_below: index %lld out of range for %zd values",
                         (long long)index[i], size);
            return NULL;
        }
        if (values[index[i]] < (bounds != NULL ? bounds[i] : bound)) Py_RETURN_TRUE;
    }
    Py_RETURN_FALSE;
}

/* peak_ratio(tau, limits) -> float: max_i |tau_i| / limits_i, NaN where any ratio is
 * NaN: numpy's float((np.abs(tau) / limits).max()), without its arrays. */
static PyObject *peak_ratio(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "peak_ratio takes two arguments");
        return NULL;
    }
    const double *tau = array_data("peak_ratio", args[0], "tau", NPY_DOUBLE, -1, -1, 0);
    if (tau == NULL) return NULL;
    const Py_ssize_t k = PyArray_SIZE((PyArrayObject *)args[0]);
    if (k == 0) {
        PyErr_SetString(PyExc_ValueError, "peak_ratio: tau is empty");
        return NULL;
    }
    const double *limits = array_data("peak_ratio", args[1], "limits", NPY_DOUBLE, k, -1, 0);
    if (limits == NULL) return NULL;
    double peak = fabs(tau[0]) / limits[0];
    for (Py_ssize_t i = 1; i < k && !isnan(peak); i++) {
        const double r = fabs(tau[i]) / limits[i];
        if (r > peak || isnan(r)) peak = r;
    }
    return PyFloat_FromDouble(peak);
}

/* all_finite(x) -> bool: numpy's bool(np.isfinite(x).all()) for a C-contiguous float64
 * array, without its arrays. */
static PyObject *all_finite(PyObject *self, PyObject *arg) {
    (void)self;
    const double *x = array_data("all_finite", arg, "x", NPY_DOUBLE, -1, -1, 0);
    if (x == NULL) return NULL;
    const Py_ssize_t k = PyArray_SIZE((PyArrayObject *)arg);
    for (Py_ssize_t i = 0; i < k; i++)
        if (!isfinite(x[i])) Py_RETURN_FALSE;
    Py_RETURN_TRUE;
}

/* libm's pow, called as Python's float power calls it: through a pointer the compiler
 * cannot see through, so pow(x, 2.0) stays libm's (which may differ from x * x in the
 * last bit) */
static double (*volatile libm_pow)(double, double) = pow;

/* A new (4,) float64 array; NULL on failure. */
static PyObject *vector4(double a, double b, double c, double d) {
    npy_intp dim = 4;
    PyObject *out = PyArray_SimpleNew(1, &dim, NPY_DOUBLE);
    if (out == NULL) return NULL;
    double *x = PyArray_DATA((PyArrayObject *)out);
    x[0] = a;
    x[1] = b;
    x[2] = c;
    x[3] = d;
    return out;
}

static PyObject *tuple3(PyObject *a, PyObject *b, PyObject *c) {
    if (a == NULL || b == NULL || c == NULL) {
        Py_XDECREF(a);
        Py_XDECREF(b);
        Py_XDECREF(c);
        return NULL;
    }
    PyObject *out = PyTuple_New(3);
    if (out == NULL) {
        Py_DECREF(a);
        Py_DECREF(b);
        Py_DECREF(c);
        return NULL;
    }
    PyTuple_SET_ITEM(out, 0, a);
    PyTuple_SET_ITEM(out, 1, b);
    PyTuple_SET_ITEM(out, 2, c);
    return out;
}

/* swing_curve(basis, up, s, T) -> (p, v, a): slip_embedding.SwingTrajectory.sample at
 * s = t / T in [0, 1): the quintic Hermite basis weights h(s) and their derivatives in s
 * (three (4,) arrays, the powers s**k as Python's float power computes them: libm's pow,
 * each sum in the Python's order), their products with the basis rows [p0, v0 T, v1 T,
 * p1] ((4, 3), numpy's own PyArray_MatrixProduct2 as ndarray.dot calls it), and
 * p = h.basis + up c, v = dh.basis / T + up dc, a = ddh.basis / T^2 + up ddc with the
 * clearance bump c = 64 s^3 (1 - s)^3 and its derivatives in t, up the clearance vector
 * (3,): the Python's values bit for bit. */
static PyObject *swing_curve(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "swing_curve takes four arguments");
        return NULL;
    }
    PyObject *basis = args[0];
    if (array_data("swing_curve", basis, "basis", NPY_DOUBLE, -1, 4, 3) == NULL) return NULL;
    const double *up = array_data("swing_curve", args[1], "up", NPY_DOUBLE, 3, -1, 0);
    if (up == NULL) return NULL;
    const double s = PyFloat_AsDouble(args[2]);
    if (s == -1.0 && PyErr_Occurred()) return NULL;
    const double T = PyFloat_AsDouble(args[3]);
    if (T == -1.0 && PyErr_Occurred()) return NULL;
    const double s2 = libm_pow(s, 2.0), s3 = libm_pow(s, 3.0);
    const double s4 = libm_pow(s, 4.0), s5 = libm_pow(s, 5.0);
    PyObject *weights[3] = {
        vector4(1 - 10 * s3 + 15 * s4 - 6 * s5, s - 6 * s3 + 8 * s4 - 3 * s5,
                -4 * s3 + 7 * s4 - 3 * s5, 10 * s3 - 15 * s4 + 6 * s5),
        vector4(-30 * s2 + 60 * s3 - 30 * s4, 1 - 18 * s2 + 32 * s3 - 15 * s4,
                -12 * s2 + 28 * s3 - 15 * s4, 30 * s2 - 60 * s3 + 30 * s4),
        vector4(-60 * s + 180 * s2 - 120 * s3, -36 * s + 96 * s2 - 60 * s3,
                -24 * s + 84 * s2 - 60 * s3, 60 * s - 180 * s2 + 120 * s3)};
    PyObject *products[3] = {NULL, NULL, NULL};
    double hb[3][3];
    int ok = 1;
    for (int k = 0; k < 3 && ok; k++) {
        ok = weights[k] != NULL &&
             (products[k] = PyArray_MatrixProduct2(weights[k], basis, NULL)) != NULL;
        const double *x = ok ? array_data("swing_curve", products[k], "h.dot(basis)",
                                          NPY_DOUBLE, 3, -1, 0) : NULL;
        ok = x != NULL;
        if (ok) memcpy(hb[k], x, sizeof(hb[k]));
    }
    for (int k = 0; k < 3; k++) {
        Py_XDECREF(weights[k]);
        Py_XDECREF(products[k]);
    }
    if (!ok) return NULL;
    const double T2 = libm_pow(T, 2.0);
    const double u = 1 - s, u2 = libm_pow(u, 2.0), u3 = libm_pow(u, 3.0);
    const double c = 64 * s3 * u3;
    const double dc = 64 * (3 * s2 * u3 - 3 * s3 * u2) / T;
    const double ddc = 64 * (6 * s * u3 - 18 * s2 * u2 + 6 * s3 * u) / T2;
    return tuple3(
        vector3(hb[0][0] + up[0] * c, hb[0][1] + up[1] * c, hb[0][2] + up[2] * c),
        vector3(hb[1][0] / T + up[0] * dc, hb[1][1] / T + up[1] * dc,
                hb[1][2] / T + up[2] * dc),
        vector3(hb[2][0] / T2 + up[0] * ddc, hb[2][1] / T2 + up[1] * ddc,
                hb[2][2] / T2 + up[2] * ddc));
}

/* Python's bisect.bisect_right(a[:n], x) on doubles. */
static Py_ssize_t bisect_right(const double *a, Py_ssize_t n, double x) {
    Py_ssize_t lo = 0, hi = n;
    while (lo < hi) {
        const Py_ssize_t mid = (lo + hi) / 2;
        if (x < a[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    return lo;
}

/* stance_sample(times, rows, lateral, t) -> (p, v, a) or None: the CoM reference of
 * running.py's stance at t [s], three (3,) arrays: x and z (and their rates) from the
 * template's rows [position, velocity, acceleration] (n, 9) as
 * StanceReference.sample_values interpolates them, y from the lateral reference's rows
 * (n, 3) as running._sample_lateral does (np.interp's formula); None where t is not
 * within [times[0], times[-1]) (NaN included), which the Python handles. */
static PyObject *stance_sample(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "stance_sample takes four arguments");
        return NULL;
    }
    const double *times = array_data("stance_sample", args[0], "times", NPY_DOUBLE, -1, -1,
                                     0);
    if (times == NULL) return NULL;
    const Py_ssize_t n = PyArray_SIZE((PyArrayObject *)args[0]);
    const double *rows = array_data("stance_sample", args[1], "rows", NPY_DOUBLE, -1, n, 9);
    if (rows == NULL) return NULL;
    const double *lateral = array_data("stance_sample", args[2], "lateral", NPY_DOUBLE, -1,
                                       n, 3);
    if (lateral == NULL) return NULL;
    const double t = PyFloat_AsDouble(args[3]);
    if (t == -1.0 && PyErr_Occurred()) return NULL;
    if (n < 2 || !(times[0] <= t && t < times[n - 1])) Py_RETURN_NONE;
    /* sample_values: t = max(t, 0.0), one row of nine interpolated */
    const double ts = (0.0 > t) ? 0.0 : t;
    Py_ssize_t i = bisect_right(times, n, ts) - 1;
    if (i > n - 2) i = n - 2;
    if (i < 0) i = 0;
    const double w = (ts - times[i]) / (times[i + 1] - times[i]);
    const double u = 1.0 - w;
    const double *ra = rows + 9 * i, *rb = rows + 9 * (i + 1);
    double row[9];
    for (int k = 0; k < 9; k++) row[k] = u * ra[k] + w * rb[k];
    /* _sample_lateral: np.interp of each column, one search */
    double lat[3];
    const Py_ssize_t j = bisect_right(times, n, t) - 1;
    const double *y0 = lateral + 3 * j, *y1 = lateral + 3 * (j + 1);
    if (times[j] == t) {
        for (int k = 0; k < 3; k++) lat[k] = y0[k];
    } else {
        for (int k = 0; k < 3; k++) {
            const double slope = (y1[k] - y0[k]) / (times[j + 1] - times[j]);
            double value = slope * (t - times[j]) + y0[k];
            if (value != value) { /* NaN one way: np.interp tries the other */
                value = slope * (t - times[j + 1]) + y1[k];
                if (value != value && y0[k] == y1[k]) value = y0[k];
            }
            lat[k] = value;
        }
    }
    return tuple3(vector3(row[0], lat[0], row[2]), vector3(row[3], lat[1], row[5]),
                  vector3(row[6], lat[2], row[8]));
}

/* The double of a 0-d (or one-element) float64 array returned by numpy; -1 with an error
 * set otherwise (check PyErr_Occurred). */
static double scalar_of(PyObject *obj) {
    if (PyArray_Check(obj) && PyArray_TYPE((PyArrayObject *)obj) == NPY_DOUBLE &&
        PyArray_SIZE((PyArrayObject *)obj) == 1)
        return *(double *)PyArray_DATA((PyArrayObject *)obj);
    return PyFloat_AsDouble(obj);
}

/* placo_state(qpos, qvel, q_take, qd_take) -> (q, qd): robots/g1.py's
 * mujoco_to_placo_state where its index maps are gathers (StateMap.q_take, .qd_take):
 * q = qpos[q_take], qd = qvel[qd_take] with qd[0:3] = R^T qvel[0:3], R the base rotation
 * of MuJoCo's (w, x, y, z) quaternion qpos[3:7] normalised by sqrt(quat.dot(quat)). The
 * two products are numpy's own (PyArray_MatrixProduct2, what ndarray.dot calls) on the
 * same views of qpos, qvel and the rotation as the Python's, the rotation's entries the
 * Python's float expressions: the same q and qd bit for bit. */
static PyObject *placo_state(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "placo_state takes four arguments");
        return NULL;
    }
    const double *qpos = array_data("placo_state", args[0], "qpos", NPY_DOUBLE, -1, -1, 0);
    if (qpos == NULL) return NULL;
    const double *qvel = array_data("placo_state", args[1], "qvel", NPY_DOUBLE, -1, -1, 0);
    if (qvel == NULL) return NULL;
    const int64_t *q_take = array_data("placo_state", args[2], "q_take", NPY_INT64, -1, -1,
                                       0);
    if (q_take == NULL) return NULL;
    const int64_t *qd_take = array_data("placo_state", args[3], "qd_take", NPY_INT64, -1, -1,
                                        0);
    if (qd_take == NULL) return NULL;
    const Py_ssize_t nq_mj = PyArray_SIZE((PyArrayObject *)args[0]);
    const Py_ssize_t nv_mj = PyArray_SIZE((PyArrayObject *)args[1]);
    const Py_ssize_t nq = PyArray_SIZE((PyArrayObject *)args[2]);
    const Py_ssize_t nv = PyArray_SIZE((PyArrayObject *)args[3]);
    if (nq_mj < 7 || nv_mj < 6 || nv < 3 || PyArray_NDIM((PyArrayObject *)args[0]) != 1 ||
        PyArray_NDIM((PyArrayObject *)args[1]) != 1) {
        PyErr_SetString(PyExc_ValueError, "placo_state: qpos (>= 7,) and qvel (>= 6,) as 1-d "
                                          "arrays, qd_take of at least 3");
        return NULL;
    }
    for (Py_ssize_t i = 0; i < nq; i++)
        if (q_take[i] < 0 || q_take[i] >= nq_mj) {
            PyErr_SetString(PyExc_IndexError, "placo_state: q_take out of qpos's range");
            return NULL;
        }
    for (Py_ssize_t i = 0; i < nv; i++)
        if (qd_take[i] < 0 || qd_take[i] >= nv_mj) {
            PyErr_SetString(PyExc_IndexError, "placo_state: qd_take out of qvel's range");
            return NULL;
        }
    /* norm = sqrt(quat.dot(quat)), quat the view qpos[3:7] */
    PyObject *quat = PySequence_GetSlice(args[0], 3, 7);
    if (quat == NULL) return NULL;
    PyObject *dot = PyArray_MatrixProduct2(quat, quat, NULL);
    Py_DECREF(quat);
    if (dot == NULL) return NULL;
    const double norm2 = scalar_of(dot);
    Py_DECREF(dot);
    if (norm2 == -1.0 && PyErr_Occurred()) return NULL;
    const double norm = sqrt(norm2);
    const double w = qpos[3] / norm, x = qpos[4] / norm, y = qpos[5] / norm,
                 z = qpos[6] / norm;
    npy_intp dims[2] = {3, 3};
    PyObject *rotation = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    if (rotation == NULL) return NULL;
    double *R = PyArray_DATA((PyArrayObject *)rotation);
    R[0] = 1 - 2 * (y * y + z * z);
    R[1] = 2 * (x * y - w * z);
    R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z);
    R[4] = 1 - 2 * (x * x + z * z);
    R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y);
    R[7] = 2 * (y * z + w * x);
    R[8] = 1 - 2 * (x * x + y * y);
    PyObject *Rt = PyArray_Transpose((PyArrayObject *)rotation, NULL);
    Py_DECREF(rotation);
    if (Rt == NULL) return NULL;
    PyObject *v = PySequence_GetSlice(args[1], 0, 3);
    if (v == NULL) {
        Py_DECREF(Rt);
        return NULL;
    }
    PyObject *v_base = PyArray_MatrixProduct2(Rt, v, NULL);
    Py_DECREF(Rt);
    Py_DECREF(v);
    if (v_base == NULL) return NULL;
    const double *vb = array_data("placo_state", v_base, "R.T.dot(qvel[0:3])", NPY_DOUBLE, 3,
                                  -1, 0);
    if (vb == NULL) {
        Py_DECREF(v_base);
        return NULL;
    }
    npy_intp dq = nq, dv = nv;
    PyObject *q_obj = PyArray_SimpleNew(1, &dq, NPY_DOUBLE);
    PyObject *qd_obj = PyArray_SimpleNew(1, &dv, NPY_DOUBLE);
    if (q_obj == NULL || qd_obj == NULL) {
        Py_XDECREF(q_obj);
        Py_XDECREF(qd_obj);
        Py_DECREF(v_base);
        return NULL;
    }
    double *q = PyArray_DATA((PyArrayObject *)q_obj);
    double *qd = PyArray_DATA((PyArrayObject *)qd_obj);
    for (Py_ssize_t i = 0; i < nq; i++) q[i] = qpos[q_take[i]];
    for (Py_ssize_t i = 0; i < nv; i++) qd[i] = qvel[qd_take[i]];
    for (int i = 0; i < 3; i++) qd[i] = vb[i];
    Py_DECREF(v_base);
    PyObject *out = PyTuple_Pack(2, q_obj, qd_obj);
    Py_DECREF(q_obj);
    Py_DECREF(qd_obj);
    return out;
}

/* A new (k,) float64 array copying x[0:k]; zeros where x is NULL. */
static PyObject *vector_copy(const double *x, Py_ssize_t k) {
    npy_intp dim = k;
    PyObject *out = PyArray_ZEROS(1, &dim, NPY_DOUBLE, 0);
    if (out == NULL || x == NULL) return out;
    memcpy(PyArray_DATA((PyArrayObject *)out), x, (size_t)k * sizeof(double));
    return out;
}

/* solution(sol, tau_A, tau_b, nv, contact_l, contact_r) -> (qdd, w_l, w_r, tau, tau_copy):
 * MomentumWbc.solve's split of the QP solution x = [qdd, w_c...]: copies of qdd and of
 * each contact sole's wrench (zeros for a sole that is not one), the torques
 * tau = tau_A.dot(sol) + tau_b (numpy's own product, PyArray_MatrixProduct2, then the
 * elementwise sum: bit for bit the numpy expression) and a copy of them. */
static PyObject *solution(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "solution takes six arguments");
        return NULL;
    }
    const double *sol = array_data("solution", args[0], "sol", NPY_DOUBLE, -1, -1, 0);
    if (sol == NULL) return NULL;
    const Py_ssize_t n = PyArray_SIZE((PyArrayObject *)args[0]);
    const Py_ssize_t nj = rows_of(args[2]);
    const double *tau_b = array_data("solution", args[2], "tau_b", NPY_DOUBLE, -1, -1, 0);
    if (tau_b == NULL) return NULL;
    const Py_ssize_t nv = PyLong_AsSsize_t(args[3]);
    if (nv == -1 && PyErr_Occurred()) return NULL;
    const int contact[2] = {PyObject_IsTrue(args[4]), PyObject_IsTrue(args[5])};
    if (contact[0] < 0 || contact[1] < 0) return NULL;
    if (nv < 0 || n != nv + 6 * (contact[0] + contact[1])) {
        PyErr_Format(PyExc_ValueError, "solution: sol must have nv + 6 contacts = %zd entries, "
                     "got %zd", nv + 6 * (contact[0] + contact[1]), n);
        return NULL;
    }
    PyObject *product = PyArray_MatrixProduct2(args[1], args[0], NULL);
    if (product == NULL) return NULL;
    const double *tA = array_data("solution", product, "tau_A.dot(sol)", NPY_DOUBLE, nj, -1,
                                  0);
    if (tA == NULL) {
        Py_DECREF(product);
        return NULL;
    }
    PyObject *tau = vector_copy(NULL, nj), *tau_copy = vector_copy(NULL, nj);
    PyObject *qdd = vector_copy(sol, nv);
    const double *w_l = contact[0] ? sol + nv : NULL;
    const double *w_r = contact[1] ? sol + nv + 6 * contact[0] : NULL;
    PyObject *wl = vector_copy(w_l, 6), *wr = vector_copy(w_r, 6);
    if (tau != NULL && tau_copy != NULL) {
        double *t = PyArray_DATA((PyArrayObject *)tau);
        double *tc = PyArray_DATA((PyArrayObject *)tau_copy);
        for (Py_ssize_t i = 0; i < nj; i++) tc[i] = t[i] = tA[i] + tau_b[i];
    }
    Py_DECREF(product);
    if (tau == NULL || tau_copy == NULL || qdd == NULL || wl == NULL || wr == NULL) {
        Py_XDECREF(tau);
        Py_XDECREF(tau_copy);
        Py_XDECREF(qdd);
        Py_XDECREF(wl);
        Py_XDECREF(wr);
        return NULL;
    }
    PyObject *out = PyTuple_Pack(5, qdd, wl, wr, tau, tau_copy);
    Py_DECREF(qdd);
    Py_DECREF(wl);
    Py_DECREF(wr);
    Py_DECREF(tau);
    Py_DECREF(tau_copy);
    return out;
}

/* pelvis_tilt(quat_wxyz) -> float: robots/g1.py's pelvis_tilt on MuJoCo's (w, x, y, z)
 * free-joint quaternion (a float64 array of four), the same float expressions:
 * acos(clip(1 - 2 (x^2 + y^2) / |q|^2, -1, 1)). */
static PyObject *pelvis_tilt(PyObject *self, PyObject *arg) {
    (void)self;
    const double *quat = array_data("pelvis_tilt", arg, "quat_wxyz", NPY_DOUBLE, 4, -1, 0);
    if (quat == NULL) return NULL;
    const double w = quat[0], x = quat[1], y = quat[2], z = quat[3];
    const double norm2 = w * w + x * x + y * y + z * z;
    double cos_tilt = 1.0 - 2.0 * (x * x + y * y) / norm2;
    /* Python's min(1.0, max(-1.0, cos_tilt)) */
    double clipped = (cos_tilt > -1.0) ? cos_tilt : -1.0;
    clipped = (clipped < 1.0) ? clipped : 1.0;
    return PyFloat_FromDouble(acos(clipped));
}

/* lateral_reference(t, z, az, y0, vy0, y_sole, gravity) -> (n, 3): running.py's
 * _lateral_reference on the template's times t, heights z and vertical accelerations az
 * ((n,) each): [y, vy, ay] per sample, ay = (az + g)(y - y_sole) / max(z, 0.1), then
 * vy += ay h, y += vy h (h the next time step), the Python's float expressions. */
static PyObject *lateral_reference(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError, "lateral_reference takes seven arguments");
        return NULL;
    }
    const double *t = array_data("lateral_reference", args[0], "t", NPY_DOUBLE, -1, -1, 0);
    if (t == NULL) return NULL;
    const Py_ssize_t n = PyArray_SIZE((PyArrayObject *)args[0]);
    const double *z = array_data("lateral_reference", args[1], "z", NPY_DOUBLE, n, -1, 0);
    if (z == NULL) return NULL;
    const double *az = array_data("lateral_reference", args[2], "az", NPY_DOUBLE, n, -1, 0);
    if (az == NULL) return NULL;
    double value[4];
    for (int k = 0; k < 4; k++) {
        value[k] = PyFloat_AsDouble(args[3 + k]);
        if (value[k] == -1.0 && PyErr_Occurred()) return NULL;
    }
    double y = value[0], vy = value[1];
    const double y_sole = value[2], gravity = value[3];
    npy_intp dims[2] = {n, 3};
    PyObject *out = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    if (out == NULL) return NULL;
    double *o = PyArray_DATA((PyArrayObject *)out);
    for (Py_ssize_t i = 0; i < n; i++) {
        const double ay = (az[i] + gravity) * (y - y_sole) / ((0.1 > z[i]) ? 0.1 : z[i]);
        o[3 * i] = y;
        o[3 * i + 1] = vy;
        o[3 * i + 2] = ay;
        if (i + 1 < n) {
            const double h = t[i + 1] - t[i];
            vy += ay * h;
            y += vy * h;
        }
    }
    return out;
}

static PyMethodDef methods[] = {
    {"assemble", (PyCFunction)(void (*)(void))assemble, METH_FASTCALL,
     "Fill one tick's QP rows in place (see the module's C source); returns the soft rows."},
    {"rotation_error", (PyCFunction)(void (*)(void))rotation_error, METH_FASTCALL,
     "The rotation vector of E = R_ref R^T (3, 3), or None near a half turn."},
    {"transform_error", (PyCFunction)(void (*)(void))transform_error, METH_FASTCALL,
     "rotation_error(R_ref.dot(R.T)) for R the rotation block of a (4, 4) transform."},
    {"pelvis_tilt", pelvis_tilt, METH_O,
     "The pelvis tilt [rad] of MuJoCo's (w, x, y, z) quaternion (g1.pelvis_tilt)."},
    {"any_below", (PyCFunction)(void (*)(void))any_below, METH_FASTCALL,
     "Whether values.flat[index] < bounds anywhere (bounds an array or a float)."},
    {"peak_ratio", (PyCFunction)(void (*)(void))peak_ratio, METH_FASTCALL,
     "max |tau| / limits (NaN where a ratio is NaN)."},
    {"all_finite", all_finite, METH_O, "Whether every entry of a float64 array is finite."},
    {"solution", (PyCFunction)(void (*)(void))solution, METH_FASTCALL,
     "The QP solution split into qdd, the soles' wrenches and the torques (and a copy)."},
    {"placo_state", (PyCFunction)(void (*)(void))placo_state, METH_FASTCALL,
     "MuJoCo's (qpos, qvel) as pinocchio's (q, qd) through gathers (g1.StateMap)."},
    {"lateral_reference", (PyCFunction)(void (*)(void))lateral_reference, METH_FASTCALL,
     "The stance's lateral reference [y, vy, ay] per template sample, (n, 3)."},
    {"stance_sample", (PyCFunction)(void (*)(void))stance_sample, METH_FASTCALL,
     "The stance's CoM reference (p, v, a) at t, or None outside the template's times."},
    {"swing_curve", (PyCFunction)(void (*)(void))swing_curve, METH_FASTCALL,
     "The swing curve's (p, v, a) at s from its basis rows, clearance vector and T."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_wbc",
    "The momentum-aware QP's row assembly and the closed loop's per-tick passes "
    "(controllers/_wbc.c).", -1, methods,
};

PyMODINIT_FUNC PyInit__wbc(void) {
    import_array();
    return PyModule_Create(&module);
}
