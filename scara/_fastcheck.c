/* The input check of Robot's fast paths, compiled: scara._fastcheck.float64_vectors.
 *
 * float64_vectors(n, *arrays) -> bool
 *
 * True when every array is a numpy.ndarray (exactly, not a subclass) of native-endian
 * float64 with shape (n,) and every value finite; False otherwise, never an exception
 * for an array argument (a non-integer n raises TypeError). The Python function
 * scara.checks._float64_vectors_py states the same rule and the test suite pins the
 * two to each other; this one costs about one C call (~30 ns) where the Python one
 * costs ~0.15 us, as much as a third of the Pinocchio call it guards.
 *
 * It only reads the arrays, holds no state and calls nothing that could release the
 * GIL, so it is safe in any thread (and declares so to a free-threaded CPython).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <string.h>

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

/* One argument: 1 when it passes, 0 when not. */
static int
float64_vector(PyObject *obj, npy_intp n)
{
    if (!PyArray_CheckExact(obj)) {
        return 0;
    }
    PyArrayObject *a = (PyArrayObject *)obj;
    if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(a) || PyArray_NDIM(a) != 1
        || PyArray_DIM(a, 0) != n) {
        return 0;
    }
    const char *p = PyArray_BYTES(a);
    const npy_intp stride = PyArray_STRIDE(a, 0); /* any stride: views and reversed ones */
    for (npy_intp i = 0; i < n; i++, p += stride) {
        double x;
        memcpy(&x, p, sizeof x); /* an unaligned array is read correctly too */
        if (!isfinite(x)) {
            return 0;
        }
    }
    return 1;
}

static PyObject *
float64_vectors(PyObject *Py_UNUSED(module), PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs < 1 || !PyLong_Check(args[0])) {
        PyErr_SetString(PyExc_TypeError, "float64_vectors(n, *arrays): n must be an int");
        return NULL;
    }
    const Py_ssize_t n = PyLong_AsSsize_t(args[0]);
    if (n == -1 && PyErr_Occurred()) {
        return NULL;
    }
    for (Py_ssize_t k = 1; k < nargs; k++) {
        if (!float64_vector(args[k], (npy_intp)n)) {
            Py_RETURN_FALSE;
        }
    }
    Py_RETURN_TRUE;
}

static PyMethodDef methods[] = {
    {"float64_vectors", (PyCFunction)(void (*)(void))float64_vectors, METH_FASTCALL,
     "float64_vectors(n, *arrays) -> bool\n\n"
     "True when every array is a numpy.ndarray (not a subclass) of native-endian float64\n"
     "with shape (n,) and finite values; False otherwise."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "scara._fastcheck",
    .m_doc = "The compiled input check of scara.model.Robot's fast paths.",
    .m_size = 0,
    .m_methods = methods,
};

PyMODINIT_FUNC
PyInit__fastcheck(void)
{
    import_array();
    PyObject *m = PyModule_Create(&module);
#ifdef Py_GIL_DISABLED
    if (m != NULL) {
        PyUnstable_Module_SetGIL(m, Py_MOD_GIL_NOT_USED);
    }
#endif
    return m;
}
