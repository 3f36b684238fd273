"""The compiled passes (agents/_mlp.c, controllers/_wbc.c): declared here, not in
pyproject.toml, because they use numpy's C API (the table agents' predict builds its
action with it, the QP's assembly reads its arrays), whose headers are found at build
time. Everything else about the distribution is in pyproject.toml."""

import numpy
from setuptools import Extension, setup

# The networks' inference pass and the table agents' lookups: one query from Python costs
# about a tenth of a numba dispatch (benchmarks/bench_mlp.py). -ffp-contract=off: every
# sum and product is rounded as written, as in the numba kernels the tables match bit for
# bit.
# The momentum QP's row assembly and the loop's per-tick passes (controllers/_wbc.c): the
# same flags, so each entry is rounded as the numpy and Python expressions it replaces.
setup(ext_modules=[
    Extension("slip_gym.agents._mlp", ["agents/_mlp.c"], include_dirs=[numpy.get_include()],
              extra_compile_args=["-O3", "-ffp-contract=off"]),
    Extension("slip_gym.controllers._wbc", ["controllers/_wbc.c"],
              include_dirs=[numpy.get_include()], extra_compile_args=["-O3", "-ffp-contract=off"]),
])
